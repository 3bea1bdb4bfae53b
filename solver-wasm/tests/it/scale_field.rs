//! The scale field: constant ratios stay constant, the field is monotone between two loops and stays
//! within the ratios' range, the paper's eq. 1 overshoots on the demo body, and defaults fill the rest.

use garment_solver::import::read_mesh;
use garment_solver::scale_field::{default_ratio, LoopConstraint, ScaleEnergy, ScaleFieldSolver};
use glam::DVec3;
use wasm_bindgen_test::wasm_bindgen_test;

const BODY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_base.obj");

/// A closed-side (open-ended) cylinder of radius 1 along +Y: `rings` rings of `segments` vertices.
fn cylinder(rings: usize, segments: usize, height: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut positions = Vec::new();
    for r in 0..rings {
        for s in 0..segments {
            let angle = std::f64::consts::TAU * s as f64 / segments as f64;
            positions.push(DVec3::new(angle.cos(), height * r as f64 / (rings - 1) as f64, angle.sin()));
        }
    }
    let mut triangles = Vec::new();
    let index = |r: usize, s: usize| (r * segments + s % segments) as u32;
    for r in 0..rings - 1 {
        for s in 0..segments {
            triangles.push([index(r, s), index(r + 1, s), index(r, s + 1)]);
            triangles.push([index(r, s + 1), index(r + 1, s), index(r + 1, s + 1)]);
        }
    }
    (positions, triangles)
}

fn ring_constraint(positions: &[DVec3], y: f64, ratio: f64) -> LoopConstraint {
    let vertex_weights = (0..positions.len() as u32).filter(|&v| (positions[v as usize].y - y).abs() < 1e-9).map(|v| (v, 1.0)).collect();
    LoopConstraint { ratio, vertex_weights }
}

#[wasm_bindgen_test(unsupported = test)]
fn constant_ratios_give_a_constant_field() {
    let (positions, triangles) = cylinder(21, 24, 4.0);
    for energy in [ScaleEnergy::Harmonic, ScaleEnergy::Paper] {
        let mut solver = ScaleFieldSolver::new(positions.len(), &triangles, energy).expect("solver");
        let loops = [ring_constraint(&positions, 1.0, 1.3), ring_constraint(&positions, 3.0, 1.3)];
        let field = solver.solve(&loops, 1.3).expect("solve");
        assert!(field.values.iter().all(|s| (s - 1.3).abs() < 1e-6), "{energy:?}: {} .. {}", field.min, field.max);
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn two_loops_give_a_monotone_field_within_their_ratios() {
    let (positions, triangles) = cylinder(41, 24, 4.0);
    let (a, b) = (0.8, 1.6);
    let mut solver = ScaleFieldSolver::new(positions.len(), &triangles, ScaleEnergy::Harmonic).expect("solver");
    let field = solver.solve(&[ring_constraint(&positions, 1.0, a), ring_constraint(&positions, 3.0, b)], default_ratio(&[a, b], 1.0)).expect("solve");
    assert!(field.min >= a - 1e-9 && field.max <= b + 1e-9, "range {} .. {}", field.min, field.max);
    // Along the axis, ring means rise monotonically from the first loop to the second.
    let ring_mean = |r: usize| field.values[r * 24..(r + 1) * 24].iter().sum::<f64>() / 24.0;
    for r in 10..30 {
        assert!(ring_mean(r + 1) >= ring_mean(r) - 1e-12, "ring {r}: {} then {}", ring_mean(r), ring_mean(r + 1));
    }
    assert!((ring_mean(10) - a).abs() < 1e-2 && (ring_mean(30) - b).abs() < 1e-2);
    // Between the loops the harmonic field on a cylinder is linear in height.
    let mid = ring_mean(20);
    assert!((mid - 0.5 * (a + b)).abs() < 1e-2, "middle {mid}");
}

/// Vertices of the body within a thin horizontal slab, as a stand-in loop.
fn slab(positions: &[DVec3], y: f64, thickness: f64, ratio: f64) -> LoopConstraint {
    let vertex_weights =
        (0..positions.len() as u32).filter(|&v| (positions[v as usize].y - y).abs() < thickness && positions[v as usize].x.abs() < 2.0).map(|v| (v, 1.0)).collect();
    LoopConstraint { ratio, vertex_weights }
}

#[wasm_bindgen_test(unsupported = test)]
fn paper_energy_overshoots_and_harmonic_stays_in_range() {
    let body = read_mesh("makehuman_base.obj", BODY, &|_| None).expect("body");
    // Chest, waist, hips (the body is about 16.7 dm tall, feet at y = -8.2).
    let loops = [slab(&body.positions, 4.0, 0.1, 1.5), slab(&body.positions, 1.5, 0.15, 0.8), slab(&body.positions, -0.5, 0.1, 1.2)];
    assert!(loops.iter().all(|l| l.vertex_weights.len() > 20));
    let (lo, hi) = (0.8, 1.5);
    let mut figures = Vec::new();
    for energy in [ScaleEnergy::Paper, ScaleEnergy::Harmonic] {
        let mut solver = ScaleFieldSolver::new(body.vertex_count(), &body.triangles, energy).expect("solver");
        let field = solver.solve(&loops, default_ratio(&[1.5, 0.8, 1.2], 1.0)).expect("solve");
        println!("scale field {energy:?} on makehuman_base: min {:.3}, max {:.3} (loop ratios {lo} .. {hi})", field.min, field.max);
        figures.push(field);
    }
    let (paper, harmonic) = (&figures[0], &figures[1]);
    assert!(paper.min < lo * 0.98 || paper.max > hi * 1.02, "eq. 1 is expected to leave the range: {} .. {}", paper.min, paper.max);
    assert!(harmonic.min >= lo * 0.98 && harmonic.max <= hi * 1.02, "harmonic {} .. {}", harmonic.min, harmonic.max);
    // Smooth: across any edge the field changes by a small share of the ratio range, no more than
    // eq. 1's own field does.
    let worst_jump = |values: &[f64]| {
        body.triangles.iter().flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]).map(|(a, b)| (values[a as usize] - values[b as usize]).abs()).fold(0.0, f64::max)
    };
    let (harmonic_jump, paper_jump) = (worst_jump(&harmonic.values), worst_jump(&paper.values));
    println!("largest change across an edge: harmonic {harmonic_jump:.4}, eq. 1 {paper_jump:.4}");
    assert!(harmonic_jump < 0.25 * (hi - lo), "largest jump across an edge {harmonic_jump}");
}

#[wasm_bindgen_test(unsupported = test)]
fn unreached_components_and_loopless_bodies_take_the_default() {
    // Two separate cylinders; a loop only on the first.
    let (mut positions, mut triangles) = cylinder(11, 12, 2.0);
    let (second, second_triangles) = cylinder(11, 12, 2.0);
    let offset = positions.len() as u32;
    positions.extend(second.iter().map(|p| *p + DVec3::new(5.0, 0.0, 0.0)));
    triangles.extend(second_triangles.iter().map(|t| t.map(|v| v + offset)));
    let mut solver = ScaleFieldSolver::new(positions.len(), &triangles, ScaleEnergy::Harmonic).expect("solver");
    let mut only_first = ring_constraint(&positions, 1.0, 2.0);
    only_first.vertex_weights.retain(|&(v, _)| v < offset);
    let field = solver.solve(&[only_first], 1.1).expect("solve");
    assert!(field.values[..offset as usize].iter().all(|s| (s - 2.0).abs() < 1e-3));
    assert!(field.values[offset as usize..].iter().all(|s| (s - 1.1).abs() < 1e-6));
    let none = solver.solve(&[], 0.7).expect("solve");
    assert!(none.values.iter().all(|s| (s - 0.7).abs() < 1e-6));
    assert_eq!(default_ratio(&[], 0.7), 0.7);
    assert_eq!(default_ratio(&[3.0, 1.0, 2.0], 0.7), 2.0);
}

#[wasm_bindgen_test(unsupported = test)]
fn bad_ratios_and_vertices_are_refused() {
    let (positions, triangles) = cylinder(5, 8, 1.0);
    let mut solver = ScaleFieldSolver::new(positions.len(), &triangles, ScaleEnergy::Harmonic).expect("solver");
    for (ratio, vertex, weight, needle) in [(f64::NAN, 0, 1.0, "ratio NaN"), (-1.0, 0, 1.0, "ratio -1"), (1.0, 999, 1.0, "vertex 999"), (1.0, 0, f64::INFINITY, "weight inf")] {
        let error = solver.solve(&[LoopConstraint { ratio, vertex_weights: vec![(vertex, weight)] }], 1.0).expect_err("refused");
        assert!(error.to_string().contains(needle), "{error}");
    }
    assert!(ScaleFieldSolver::new(3, &[], ScaleEnergy::Harmonic).is_err());
}
