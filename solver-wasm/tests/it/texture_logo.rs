//! The logo dab on the shirt's chest (shirt human to cow): inside the brushed region the print keeps
//! its look (SPEC 5 `texture_anisotropy` over the region), and the built-in logo's outline, carried
//! onto the garment's surface through the UVs, keeps its shape up to rotation and scale.

use garment_solver::job::WeightDab;
use garment_solver::mesh::Mesh;
use garment_solver::procedural_texture::{logo_ink, logo_placement};
use garment_solver::texture::{uv_edges, vertex_weights, TextureSolver};
use garment_solver::texture_metrics::{texture_figures, TextureInput};
use glam::{DMat3, DVec2, DVec3};
use wasm_bindgen_test::wasm_bindgen_test;

use crate::support::shirt_on_the_cow;
use shirt_on_the_cow::shirt_on_the_cow;

/// The chest dab of `tests/texture.rs`: on the front-most vertex near the sternum.
fn chest_dab(shirt: &Mesh, weight: f64) -> WeightDab {
    let chest = shirt.positions.iter().copied().filter(|p| p.x.abs() < 0.3 && (p.y - 4.6).abs() < 0.3).fold(DVec3::new(0.0, 0.0, -9.0), |a, p| if p.z > a.z { p } else { a });
    WeightDab { garment: 0, center: chest.to_array(), radius: 0.6, weight }
}

/// Points of the logo's outline (ink samples with a blank neighbour) in its own unit square.
fn logo_outline(samples: usize) -> Vec<DVec2> {
    let at = |i: usize, j: usize| DVec2::new((i as f64 + 0.5) / samples as f64, (j as f64 + 0.5) / samples as f64);
    let mut outline = Vec::new();
    for i in 1..samples - 1 {
        for j in 1..samples - 1 {
            if logo_ink(at(i, j)) && [(i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)].iter().any(|&(a, b)| !logo_ink(at(a, b))) {
                outline.push(at(i, j));
            }
        }
    }
    outline
}

/// Where the texture point `uv` lies on the surface `positions` under the UVs `uvs`: the point of
/// the triangle whose UV triangle contains it, by barycentric coordinates (`None` outside the chart).
fn surface_point(shirt: &Mesh, uvs: &[DVec2], positions: &[DVec3], uv: DVec2) -> Option<DVec3> {
    shirt.triangles.iter().zip(&shirt.triangle_uvs).find_map(|(t, w)| {
        let e = uv_edges(uvs, w);
        let det = e.determinant();
        if det == 0.0 {
            return None;
        }
        let b = e.inverse() * (uv - uvs[w[0] as usize]);
        let inside = b.x >= -1e-12 && b.y >= -1e-12 && b.x + b.y <= 1.0 + 1e-12;
        inside.then(|| {
            let [p, q, r] = t.map(|v| positions[v as usize]);
            p + (q - p) * b.x + (r - p) * b.y
        })
    })
}

/// RMS distance between `a` and the best similarity transform (rotation, uniform scale,
/// translation; Umeyama's least squares) of `b` onto it, over the RMS radius of `a`.
fn similarity_residual(a: &[DVec3], b: &[DVec3]) -> f64 {
    let n = a.len() as f64;
    let (ca, cb) = (a.iter().copied().sum::<DVec3>() / n, b.iter().copied().sum::<DVec3>() / n);
    let mut cov = DMat3::ZERO;
    let mut var_b = 0.0;
    for (p, q) in a.iter().zip(b) {
        let (x, y) = (*p - ca, *q - cb);
        cov += DMat3::from_cols(x * y.x, x * y.y, x * y.z);
        var_b += y.length_squared();
    }
    // rotation from the polar decomposition of the covariance (Newton iteration on the 3x3), which
    // stays a proper rotation for point sets that are not mirrored
    let mut r = cov * (1.0 / cov.determinant().abs().cbrt().max(1e-300));
    for _ in 0..50 {
        r = (r + r.inverse().transpose()) * 0.5;
    }
    let scale = a.iter().zip(b).map(|(p, q)| (*p - ca).dot(r * (*q - cb))).sum::<f64>() / var_b;
    let residual = a.iter().zip(b).map(|(p, q)| (*p - ca - r * (*q - cb) * scale).length_squared()).sum::<f64>() / n;
    let radius = a.iter().map(|p| (*p - ca).length_squared()).sum::<f64>() / n;
    (residual / radius).sqrt()
}

#[wasm_bindgen_test(unsupported = test)]
fn the_logo_keeps_its_shape_under_a_chest_dab() {
    let (mut job, shirt, positions) = shirt_on_the_cow();
    // the logo grows with the garment, so it stays on the brushed chest (keeping its world size, it
    // would cover the cow's whole front: the shirt on the cow is 0.24 times the human's in length)
    job.options.texture.mode = garment_solver::texture::TextureMode::ScaleWithGarment;
    let dab = chest_dab(&shirt, 10.0);
    let center = DVec3::from_array(dab.center);
    let solve = |dabs: &[(usize, &WeightDab)]| {
        let weights = vertex_weights(&shirt.positions, "shirt", dabs).expect("weights");
        let mut solver = TextureSolver::new(&shirt, &positions, &weights, &job.options.texture).expect("prepare");
        let solution = solver.solve(None).expect("solve");
        (solution, solver.heavy_triangles().to_vec())
    };
    let (with_dab, heavy) = solve(&[(0, &dab)]);
    let (without_dab, _) = solve(&[]);
    assert!(with_dab.converged);
    let input = TextureInput {
        source_positions: &shirt.positions,
        source_uvs: &shirt.uvs,
        positions: &positions,
        uvs: &with_dab.uvs,
        triangles: &shirt.triangles,
        triangle_uvs: &shirt.triangle_uvs,
        weighted: Some(&heavy),
    };
    let after = texture_figures(&input).expect("after");
    let before = texture_figures(&TextureInput { uvs: &shirt.uvs, ..input }).expect("before");
    let plain = texture_figures(&TextureInput { uvs: &without_dab.uvs, ..input }).expect("no dab");
    let weighted = |f: &garment_solver::texture_metrics::TextureFigures| f.texture_anisotropy_weighted.expect("brushed");
    println!("weighted anisotropy: source UVs {:.4}, solved without the dab {:.4}, with it {:.4}; flips {}", weighted(&before), weighted(&plain), weighted(&after), after.uv_flips);

    // the logo's outline on the garment: on the source shirt through the source UVs (as designed),
    // and on the shirt on the cow through the source UVs, the UVs solved without and with the dab
    let (logo_center, extent) = logo_placement(&shirt, Some(&dab));
    let mut designed = Vec::new();
    let mut carried: [Vec<DVec3>; 3] = Default::default();
    for p in logo_outline(120) {
        let uv = logo_center + (p - DVec2::splat(0.5)) * extent;
        let Some(on_source) = surface_point(&shirt, &shirt.uvs, &shirt.positions, uv) else { continue };

        if on_source.distance(center) > dab.radius {
            continue; // outside the brushed region
        }
        let points = [&shirt.uvs, &without_dab.uvs, &with_dab.uvs].map(|uvs| surface_point(&shirt, uvs, &positions, uv));
        if let [Some(a), Some(b), Some(c)] = points {
            designed.push(on_source);
            carried[0].push(a);
            carried[1].push(b);
            carried[2].push(c);
        }
    }
    let residuals = carried.each_ref().map(|c| similarity_residual(&designed, c));
    println!("outline points {}: similarity residuals source UVs {:.4}, no dab {:.4}, dab {:.4}", designed.len(), residuals[0], residuals[1], residuals[2]);
    assert!(designed.len() > 100, "{} outline points inside the dab", designed.len());
    // Measured 13 Dec (session 4): 0.30 through the source UVs, 0.134 solved without the dab, 0.114
    // with it (the earlier solver: 0.39 without the dab, 0.10 with it); session 5: 0.29, 0.162, 0.112. What is left with the dab is
    // mostly the surface: the human's chest and the cow's bend differently, and a similarity in 3D
    // cannot take one curved outline onto the other.
    assert!(residuals[2] < 0.15, "with the dab the outline keeps its shape: residual {:.3}", residuals[2]);
    assert!(residuals[1] > 1.1 * residuals[2], "without the dab the outline is worse: {:.3} vs {:.3}", residuals[1], residuals[2]);
    assert!(residuals[0] > 2.0 * residuals[2], "the source UVs on the cow are clearly worse: {:.3} vs {:.3}", residuals[0], residuals[2]);
    // the brushed region's SPEC 5 anisotropy: the issue asks <= 1.05; measured 13 Dec (session 5)
    // 1.047 with the edge weight `min(a, b) sqrt(a b)` (1.051 with the product of the two vertex
    // weights; 1.20 solved without the dab, 2.54 through the source UVs)
    assert_eq!(after.uv_flips, 0);
    assert!(weighted(&after) <= 1.05, "weighted anisotropy {:.4}", weighted(&after));
    assert!(weighted(&after) - 1.0 < 0.5 * (weighted(&plain) - 1.0), "{:.4} vs {:.4} without the dab", weighted(&after), weighted(&plain));
}
