//! The texture editor's re-solves (the app's live brushing, `api::TextureEditor`): dab after dab on
//! the shirt moved onto the cow, every re-solve converges without a flip and gives the UVs that a
//! fresh solve with the same dabs gives (the 13 Dec failure: warm re-solves stalled, their guard
//! stiffness grew until the matrix was not positive definite after 12 to 14 dabs).

use garment_solver::job::WeightDab;
use garment_solver::mesh::Mesh;
use garment_solver::texture::{vertex_weights, TextureSolver};
use garment_solver::texture_metrics::{texture_figures, TextureInput};
use glam::DVec3;
use wasm_bindgen_test::wasm_bindgen_test;

#[path = "support/shirt_on_the_cow.rs"]
mod shirt_on_the_cow;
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
fn dab_after_dab_every_resolve_converges_and_matches_a_fresh_solve() {
    let (job, shirt, positions) = shirt_on_the_cow();
    let positions = &positions;
    let dabs = stroke(&shirt, 24);
    // the editor: one solver, new weights after each dab, a solve as `TextureEditor::solve` runs it
    let mut editor = TextureSolver::new(&shirt, positions, &vec![1.0; shirt.positions.len()], &job.options.texture).expect("prepare");
    editor.solve(None).expect("first solve");
    for n in 1..=dabs.len() {
        let refs: Vec<(usize, &WeightDab)> = dabs[..n].iter().enumerate().collect();
        let weights = vertex_weights(&shirt.positions, "shirt", &refs).expect("weights");
        editor.set_weights(&weights).expect("refactor");
        let solution = editor.solve(None).unwrap_or_else(|e| panic!("{n} dabs: {e}"));
        assert!(solution.converged, "{n} dabs: {} iterations, final change {:e}", solution.iterations, solution.final_change);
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
        // A fresh solver with these weights (its own symbolic analysis): the same UVs up to the
        // rounding of the factorisations (the start and the guard's state are the same), 1e-9 of
        // the UV chart, far below a texel of a 4096 px texture (2.4e-4).
        if n % 6 == 0 || n == dabs.len() {
            let fresh = TextureSolver::new(&shirt, positions, &weights, &job.options.texture).expect("prepare").solve(None).expect("fresh");
            let chart = shirt.uvs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), uv| (lo.min(uv.x.min(uv.y)), hi.max(uv.x.max(uv.y))));
            let scale = (chart.1 - chart.0) * editor.growth();
            let worst = solution.uvs.iter().zip(&fresh.uvs).map(|(a, b)| a.distance(*b)).fold(0.0, f64::max) / scale;
            assert!(worst < 1e-9, "{n} dabs: the editor's UVs differ from a fresh solve's by {worst:e} of the chart");
            let before = texture_figures(&TextureInput { uvs: &shirt.uvs, ..input }).expect("before");
            let (b, a) = (before.texture_anisotropy_weighted.expect("brushed"), figures.texture_anisotropy_weighted.expect("brushed"));
            assert!(a - 1.0 < 0.5 * (b - 1.0), "{n} dabs: the brushed region's anisotropy {b} -> {a}");
        }
    }
}
