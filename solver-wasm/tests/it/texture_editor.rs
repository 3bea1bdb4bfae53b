//! The texture editor's re-solves (the app's live brushing, `api::TextureEditor`): dab after dab on
//! the shirt moved onto the cow, each re-solve starts from the previous UVs (warm), converges
//! without a flip, in fewer iterations than fresh solves take, to UVs that keep the figures (the 13 Dec failure: warm re-solves stalled without applying the dab, the guard's
//! stiffness grew until the matrix was not positive definite after 12 to 14 dabs).

use garment_solver::job::WeightDab;
use garment_solver::mesh::Mesh;
use garment_solver::texture::{vertex_weights, TextureSolver};
use garment_solver::texture_metrics::{texture_figures, TextureInput};
use glam::DVec3;
use wasm_bindgen_test::wasm_bindgen_test;

use crate::support::shirt_on_the_cow;
use shirt_on_the_cow::shirt_on_the_cow;

/// `count` dabs of weight 8 along a stroke over the shirt: from the left sleeve over the shoulders
/// to the right sleeve (source garment coordinates, on garment vertices), as a user brushes.
fn stroke(shirt: &Mesh, count: usize) -> Vec<WeightDab> {
    let top = shirt.positions.iter().copied().fold(f64::NEG_INFINITY, |m, p| m.max(p.y));
    let shoulders: Vec<DVec3> = shirt.positions.iter().copied().filter(|p| p.y > top - 0.4).collect();
    let (lo, hi) = shoulders.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.x), hi.max(p.x)));
    (0..count)
        .map(|k| {
            let x = lo + (hi - lo) * k as f64 / (count - 1) as f64;
            let nearest = shoulders.iter().copied().min_by(|a, b| (a.x - x).abs().total_cmp(&(b.x - x).abs())).expect("shoulder vertex");
            WeightDab { garment: 0, center: nearest.to_array(), radius: 0.4, weight: 8.0 }
        })
        .collect()
}

#[wasm_bindgen_test(unsupported = test)]
fn dab_after_dab_every_warm_resolve_converges_and_keeps_the_figures() {
    let (job, shirt, positions) = shirt_on_the_cow();
    let positions = &positions;
    let dabs = stroke(&shirt, 24);
    // the editor: one solver, new weights after each dab, a solve as `TextureEditor::solve` runs it
    // (warm, from the previous UVs)
    let mut editor = TextureSolver::new(&shirt, positions, &vec![1.0; shirt.positions.len()], &job.options.texture).expect("prepare");
    let mut uvs = editor.solve(None).expect("first solve").uvs;
    let (mut warm_iterations, mut fresh_iterations) = (0, 0);
    for n in 1..=dabs.len() {
        let refs: Vec<(usize, &WeightDab)> = dabs[..n].iter().enumerate().collect();
        let weights = vertex_weights(&shirt.positions, "shirt", &refs).expect("weights");
        editor.set_weights(&weights).expect("refactor");

        let solution = editor.solve(Some(&uvs)).unwrap_or_else(|e| panic!("{n} dabs: {e}"));
        assert!(solution.converged, "{n} dabs: {} iterations, final change {:e}, energy change {:e}", solution.iterations, solution.final_change, solution.energy_change);
        uvs = solution.uvs.clone();
        let input = TextureInput {
            source_positions: &shirt.positions,
            source_uvs: &shirt.uvs,
            positions,
            uvs: &solution.uvs,
            triangles: &shirt.triangles,
            triangle_uvs: &shirt.triangle_uvs,
            weighted: Some(editor.heavy_triangles()),
        };
        let figures = texture_figures(&input).expect("figures");
        assert_eq!(figures.uv_flips, 0, "{n} dabs");
        // The editor's UVs keep what the issue asks of the whole garment and of the brushed region.
        // A fresh solver with these weights, from the cold start, ends elsewhere (the energy's
        // valley is flat and the stop is on its decrease): measured 13 Dec, anisotropy 1.436 warm
        // vs 1.422 fresh after 6 dabs, 1.405 vs 1.64-1.70 after 18 (the fresh solve, from the source
        // UVs, stops before the shoulders' heavy springs have settled).
        if n % 6 == 0 || n == 1 {
            let fresh = TextureSolver::new(&shirt, positions, &weights, &job.options.texture).expect("prepare").solve(None).expect("fresh");
            warm_iterations += solution.iterations;
            fresh_iterations += fresh.iterations;
            let cold = texture_figures(&TextureInput { uvs: &fresh.uvs, ..input }).expect("fresh figures");
            let before = texture_figures(&TextureInput { uvs: &shirt.uvs, ..input }).expect("before");
            println!(
                "{n} dabs: anisotropy {:.3} warm, {:.3} fresh, {:.3} before; spread {:.3} warm, {:.3} fresh, {:.3} before",
                figures.texture_anisotropy,
                cold.texture_anisotropy,
                before.texture_anisotropy,
                figures.texture_scale_spread,
                cold.texture_scale_spread,
                before.texture_scale_spread
            );
            assert!(
                figures.texture_anisotropy - 1.0 <= 0.5 * (before.texture_anisotropy - 1.0),
                "{n} dabs: anisotropy {} -> {}",
                before.texture_anisotropy,
                figures.texture_anisotropy
            );
            assert!(figures.texture_scale_spread <= 0.5 * before.texture_scale_spread, "{n} dabs: spread {} -> {}", before.texture_scale_spread, figures.texture_scale_spread);
            let (b, a) = (before.texture_anisotropy_weighted.expect("brushed"), figures.texture_anisotropy_weighted.expect("brushed"));
            assert!(a - 1.0 < 0.5 * (b - 1.0), "{n} dabs: the brushed region's anisotropy {b} -> {a}");
        }
    }
    // the warm start saves iterations
    assert!(warm_iterations < fresh_iterations, "warm re-solves took {warm_iterations} iterations, fresh solves {fresh_iterations}");
}
