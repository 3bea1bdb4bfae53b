//! Shape transfer (eq. 2), fitting (eq. 3) and the garment's quality figures, on the shirt and the
//! base body and on nested cylinders: the identity and affine maps transfer exactly, the same body gives
//! the shirt back with its few penetrating vertices pushed out, a scaled body with a matching scale field
//! scales the shirt, an outer garment stays outside the inner one, and rotating, scaling and moving
//! every input does the same to the output.

use garment_solver::bvh::Bvh;
use garment_solver::fitting::{garment_clearances, CollisionSurface, FittedGarment, Fitting, FittingOptions};
use garment_solver::garment_metrics::{body_cosines, garment_metrics, GarmentMetrics, MetricsInput};
use garment_solver::import::read_mesh;
use garment_solver::mesh::Mesh;
use garment_solver::shape_transfer::{BodyBinding, BodyGradients, ShapeTransfer, ShapeTransferOptions};
use glam::{DMat3, DQuat, DVec3};
use wasm_bindgen_test::wasm_bindgen_test;

const SHIRT: &[u8] = include_bytes!("../../../public/assets/garments/shirt.obj");
const BODY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_base.obj");

fn load() -> (Mesh, Mesh) {
    let body = read_mesh("makehuman_base.obj", BODY, &|_| None).expect("body");
    let shirt = read_mesh("shirt.obj", SHIRT, &|_| None).expect("shirt");
    (body, shirt)
}

fn with_positions(mesh: &Mesh, positions: Vec<DVec3>) -> Mesh {
    let mut out = mesh.clone();
    out.positions = positions;
    out
}

fn max_distance(a: &[DVec3], b: &[DVec3]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p.distance(*q)).fold(0.0, f64::max)
}

fn center(mesh: &Mesh) -> DVec3 {
    let (lo, hi) = mesh.bounding_box();
    (lo + hi) * 0.5
}

/// Everything one garment run produces.
struct Run {
    transferred: Vec<DVec3>,
    fitted: FittedGarment,
    metrics: GarmentMetrics,
    source_signed: Vec<f64>,
}

/// Shape transfer + fitting of `garment` from `source_body` to `deformed` (the source body in the
/// target's shape, used as the target body too), with body scale field `s`.
fn run(source_body: &Mesh, garment: &Mesh, deformed: &[DVec3], s: &[f64], options: &ShapeTransferOptions) -> Run {
    let bvh = Bvh::new(source_body);
    let binding = BodyBinding::new(&garment.positions, &garment.triangles, source_body, &bvh).expect("binding");
    let transfer = ShapeTransfer::new(&garment.positions, &garment.triangles, options).expect("shape transfer");
    let transferred = transfer.transfer(&binding, deformed).expect("transfer").positions;
    let scale = binding.vertex_field(s).expect("scale");
    let source_surface = CollisionSurface::new(&source_body.positions, &source_body.triangles).expect("source surface");
    let eps = garment_clearances(&garment.positions, &garment.triangles, &source_surface).expect("eps");
    let clearances: Vec<f64> = scale.iter().zip(&eps).map(|(s, e)| s * e).collect();
    let target = with_positions(source_body, deformed.to_vec());
    let surface = CollisionSurface::new(&target.positions, &target.triangles).expect("surface");
    let mut fitting = Fitting::new(&garment.positions, &garment.triangles, &FittingOptions::default()).expect("fitting");
    let fitted = fitting.fit(&transferred, &clearances, &surface).expect("fit");
    let input = MetricsInput {
        result: &fitted.positions,
        source: &garment.positions,
        triangles: &garment.triangles,
        scale: &scale,
        source_distances: &binding.signed_distances,
        source_cosines: &body_cosines(&garment.positions, &garment.triangles, source_body, &bvh),
    };
    let metrics = garment_metrics(&input, &target, &Bvh::new(&target)).expect("metrics");
    Run { transferred, fitted, metrics, source_signed: binding.signed_distances }
}

/// #V: whether a vertex starts inside the body (signed distance < 0) or is a neighbour of one: the
/// vertices that the push-out moves on purpose.
fn near_inside(garment: &Mesh, signed: &[f64]) -> Vec<bool> {
    let topology = garment_solver::topology::Topology::new(garment);
    (0..garment.vertex_count() as u32).map(|v| signed[v as usize] < 0.0 || topology.one_ring(v).iter().any(|&u| signed[u as usize] < 0.0)).collect()
}

fn shear() -> (DMat3, DVec3) {
    (DMat3::from_cols(DVec3::new(1.15, 0.1, -0.05), DVec3::new(0.2, 0.9, 0.1), DVec3::new(-0.1, 0.05, 1.3)), DVec3::new(0.7, -1.2, 2.0))
}

#[wasm_bindgen_test(unsupported = test)]
fn identity_gives_the_garment_back() {
    let (body, shirt) = load();
    let d = body.diagonal();
    let bvh = Bvh::new(&body);
    let binding = BodyBinding::new(&shirt.positions, &shirt.triangles, &body, &bvh).unwrap();
    for gradients in [BodyGradients::VertexBlend, BodyGradients::Face] {
        let options = ShapeTransferOptions { gradients, ..Default::default() };
        let transfer = ShapeTransfer::new(&shirt.positions, &shirt.triangles, &options).unwrap();
        let out = transfer.transfer(&binding, &body.positions).unwrap();
        let error = max_distance(&out.positions, &shirt.positions) / d;
        assert!(error < 1e-9, "{gradients:?}: identity moved the shirt by {error:e} D");
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn affine_deformation_transfers_exactly() {
    let (body, shirt) = load();
    let (a, t) = shear();
    let deformed: Vec<DVec3> = body.positions.iter().map(|p| a * *p + t).collect();
    let expected: Vec<DVec3> = shirt.positions.iter().map(|p| a * *p + t).collect();
    let d = with_positions(&body, deformed.clone()).diagonal();
    let bvh = Bvh::new(&body);
    let binding = BodyBinding::new(&shirt.positions, &shirt.triangles, &body, &bvh).unwrap();
    let exact = ShapeTransferOptions { normal_tolerance: 0.5, ..Default::default() };
    let transfer = ShapeTransfer::new(&shirt.positions, &shirt.triangles, &exact).unwrap();
    let out = transfer.transfer(&binding, &deformed).unwrap();
    let error = max_distance(&out.positions, &expected) / d;
    let default_out = ShapeTransfer::new(&shirt.positions, &shirt.triangles, &ShapeTransferOptions::default()).unwrap().transfer(&binding, &deformed).unwrap();
    let default_error = max_distance(&default_out.positions, &expected) / d;
    let face = ShapeTransferOptions { gradients: BodyGradients::Face, ..Default::default() };
    let face_out = ShapeTransfer::new(&shirt.positions, &shirt.triangles, &face).unwrap().transfer(&binding, &deformed).unwrap();
    let face_error = max_distance(&face_out.positions, &expected) / d;
    println!("affine: vertex blend with ring-fit normals {error:e} D, default (SP04 normals) {default_error:e} D, face {face_error:e} D");
    assert!(error < 1e-6, "affine map transferred with error {error:e} D");
    // A similarity is exact for the defaults and the paper's face gradients too.
    let (rotation, scale) = (DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7), 1.7);
    let similar: Vec<DVec3> = body.positions.iter().map(|p| rotation * *p * scale + t).collect();
    let expected: Vec<DVec3> = shirt.positions.iter().map(|p| rotation * *p * scale + t).collect();
    for options in [face, ShapeTransferOptions::default()] {
        let transfer = ShapeTransfer::new(&shirt.positions, &shirt.triangles, &options).unwrap();
        let error = max_distance(&transfer.transfer(&binding, &similar).unwrap().positions, &expected) / (body.diagonal() * scale);
        assert!(error < 1e-6, "similarity with {options:?}: {error:e} D");
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn same_body_gives_the_shirt_back_with_penetrations_pushed_out() {
    let (body, shirt) = load();
    let d = body.diagonal();
    let s = vec![1.0; body.vertex_count()];
    let r = run(&body, &shirt, &body.positions, &s, &ShapeTransferOptions::default());
    assert!(max_distance(&r.transferred, &shirt.positions) / d < 1e-9);
    let inside: Vec<usize> = (0..shirt.vertex_count()).filter(|&i| r.source_signed[i] < 0.0).collect();
    let deepest = inside.iter().map(|&i| -r.source_signed[i]).fold(0.0, f64::max);
    let moved: Vec<f64> = (0..shirt.vertex_count()).map(|i| r.fitted.positions[i].distance(shirt.positions[i]) / d).collect();
    let near = near_inside(&shirt, &r.source_signed);
    let moved_outside = (0..shirt.vertex_count()).filter(|&i| !near[i]).map(|i| moved[i]).fold(0.0, f64::max);
    let moved_max = moved.iter().copied().fold(0.0, f64::max);
    println!(
        "same body: {} of {} shirt vertices start inside (deepest {:.2e} D); max move {moved_max:.2e} D, of the vertices \
         off the inside ones' one-rings {moved_outside:.2e} D; {:?}; pushed {} projected {}",
        inside.len(),
        shirt.vertex_count(),
        deepest / d,
        r.metrics,
        r.fitted.pushed_out,
        r.fitted.projected
    );
    let worst = (0..shirt.vertex_count()).filter(|&i| !near[i]).max_by(|&a, &b| moved[a].total_cmp(&moved[b])).unwrap();
    let nearest_inside = inside.iter().map(|&i| shirt.positions[i].distance(shirt.positions[worst]) / d).fold(f64::INFINITY, f64::min);
    println!(
        "worst outside vertex {worst}: eps {:.3e} D, moved {:.3e} D, nearest inside vertex {nearest_inside:.3e} D away, hem? {}",
        r.source_signed[worst] / d,
        moved[worst],
        garment_solver::topology::Topology::new(&shirt).boundary_loops.iter().any(|l| l.contains(&(worst as u32)))
    );
    assert!(!inside.is_empty() && inside.len() * 20 < shirt.vertex_count(), "{} inside", inside.len());
    // The stiff hem term (lambda2 = 10) carries the push-out of the inside vertices along an opening
    // a little beyond their one-rings: about 1e-3 D (2 mm on this body).
    assert!(moved_outside < 2e-3, "outside vertices moved by {moved_outside:e} D");
    assert!(moved_max < deepest / d + 2e-3, "max move {moved_max:e} D");
    assert_eq!(r.metrics.penetration_rate, 0.0);
    assert!(r.metrics.max_penetration < 1e-6, "{:?}", r.metrics);
    assert!(r.metrics.hem_planarity.iter().all(|h| (h - 1.0).abs() < 0.1), "{:?}", r.metrics.hem_planarity);
    assert!(r.metrics.clearance_error < 1e-4, "{:?}", r.metrics);
    assert!((r.metrics.edge_stretch - 1.0).abs() < 0.05, "{:?}", r.metrics);
}

#[wasm_bindgen_test(unsupported = test)]
fn scaled_body_and_scale_field_scale_the_shirt() {
    let (body, shirt) = load();
    let c = center(&body);
    let deformed: Vec<DVec3> = body.positions.iter().map(|p| c + (*p - c) * 1.3).collect();
    let expected: Vec<DVec3> = shirt.positions.iter().map(|p| c + (*p - c) * 1.3).collect();
    let d = body.diagonal() * 1.3;
    let s = vec![1.3; body.vertex_count()];
    let r = run(&body, &shirt, &deformed, &s, &ShapeTransferOptions::default());
    let transfer_error = max_distance(&r.transferred, &expected) / d;
    let near = near_inside(&shirt, &r.source_signed);
    let outside: Vec<usize> = (0..shirt.vertex_count()).filter(|&i| !near[i]).collect();
    let fit_error = outside.iter().map(|&i| r.fitted.positions[i].distance(expected[i])).fold(0.0, f64::max) / d;
    println!("scaled by 1.3: transfer {transfer_error:.2e} D, fitted (outside vertices) {fit_error:.2e} D; {:?}", r.metrics);
    assert!(transfer_error < 1e-6, "{transfer_error:e}");
    assert!(fit_error < 2e-3, "{fit_error:e}");
    assert_eq!(r.metrics.penetration_rate, 0.0);
    assert!(r.metrics.hem_planarity.iter().all(|h| (h - 1.0).abs() < 0.1), "{:?}", r.metrics.hem_planarity);
    assert!((r.metrics.edge_stretch - 1.0).abs() < 0.05, "{:?}", r.metrics);
}

/// Bends the body's upper part by up to `degrees` about the z axis through its centre.
fn bend(body: &Mesh, degrees: f64) -> Vec<DVec3> {
    let (lo, hi) = body.bounding_box();
    let c = center(body);
    body.positions
        .iter()
        .map(|p| {
            let t = ((p.y - c.y) / (hi.y - lo.y) * 2.0).clamp(0.0, 1.0);
            let rotation = DQuat::from_rotation_z((degrees * t * t).to_radians());
            c + rotation * (*p - c)
        })
        .collect()
}

#[wasm_bindgen_test(unsupported = test)]
fn bent_body_fits_without_penetration_and_vertex_blend_reduces_creases() {
    let (body, shirt) = load();
    let deformed = bend(&body, 40.0);
    let s = vec![1.0; body.vertex_count()];
    let topology = garment_solver::topology::Topology::new(&shirt);
    let dihedral = |positions: &[DVec3], f: usize, g: usize| {
        let normal = |f: usize| {
            let [a, b, c] = shirt.triangles[f].map(|v| positions[v as usize]);
            (b - a).cross(c - a).normalize_or_zero()
        };
        normal(f).dot(normal(g)).clamp(-1.0, 1.0).acos()
    };
    let mut crease = Vec::new();
    for (gradients, normal_tolerance) in [(BodyGradients::Face, 0.5), (BodyGradients::VertexBlend, 0.5), (BodyGradients::VertexBlend, 0.0)] {
        let r = run(&body, &shirt, &deformed, &s, &ShapeTransferOptions { gradients, normal_tolerance, ..Default::default() });
        let (mut sum, mut count) = (0.0, 0);
        for faces in topology.edge_faces.iter().filter(|f| f.len() == 2) {
            let (f, g) = (faces[0] as usize, faces[1] as usize);
            sum += (dihedral(&r.transferred, f, g) - dihedral(&shirt.positions, f, g)).powi(2);
            count += 1;
        }
        let rms = (sum / count as f64).sqrt().to_degrees();
        println!("bent 40 deg, {gradients:?} (normal tolerance {normal_tolerance}): RMS dihedral change {rms:.3} deg; {:?}", r.metrics);
        assert_eq!(r.metrics.penetration_rate, 0.0, "{gradients:?}");
        assert!(r.metrics.hem_planarity.iter().all(|h| *h < 1.5), "{:?}", r.metrics.hem_planarity);
        crease.push(rms);
    }
    assert!(crease[2] < 0.95 * crease[0], "vertex blend {} vs face {}", crease[2], crease[0]);
}

/// An open tube of `radius` along +Y from `y0` to `y1`: `rings` x `segments`, normals outward.
fn tube(radius: f64, y0: f64, y1: f64, rings: usize, segments: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut positions = Vec::new();
    for r in 0..rings {
        for s in 0..segments {
            let angle = std::f64::consts::TAU * s as f64 / segments as f64;
            positions.push(DVec3::new(radius * angle.cos(), y0 + (y1 - y0) * r as f64 / (rings - 1) as f64, radius * angle.sin()));
        }
    }
    let index = |r: usize, s: usize| (r * segments + s % segments) as u32;
    let mut triangles = Vec::new();
    for r in 0..rings - 1 {
        for s in 0..segments {
            triangles.push([index(r, s), index(r + 1, s), index(r, s + 1)]);
            triangles.push([index(r, s + 1), index(r + 1, s), index(r + 1, s + 1)]);
        }
    }
    (positions, triangles)
}

#[wasm_bindgen_test(unsupported = test)]
fn outer_garment_stays_outside_the_inner_one() {
    let (body_positions, body_triangles) = tube(1.0, 0.0, 6.0, 49, 48);
    let mut source_body = read_mesh("shirt.obj", SHIRT, &|_| None).unwrap();
    source_body.positions = body_positions.clone();
    source_body.triangles = body_triangles.clone();
    let (inner, inner_triangles) = tube(1.1, 2.0, 4.0, 17, 48);
    let (outer, outer_triangles) = tube(1.2, 1.8, 4.2, 19, 48);
    let deformed: Vec<DVec3> = body_positions.iter().map(|p| DVec3::new(1.5 * p.x, p.y, 1.5 * p.z)).collect();
    let bvh = Bvh::new(&source_body);
    let options = ShapeTransferOptions::default();

    // Inner garment, with a generous scale field (clearance 0.1 -> 0.3).
    let inner_binding = BodyBinding::new(&inner, &inner_triangles, &source_body, &bvh).unwrap();
    let inner_hat = ShapeTransfer::new(&inner, &inner_triangles, &options).unwrap().transfer(&inner_binding, &deformed).unwrap().positions;
    let inner_clearance: Vec<f64> = inner_binding.signed_distances.iter().map(|e| 3.0 * e).collect();
    let target_body = CollisionSurface::new(&deformed, &body_triangles).unwrap();
    let mut fitting = Fitting::new(&inner, &inner_triangles, &FittingOptions::default()).unwrap();
    let inner_fit = fitting.fit(&inner_hat, &inner_clearance, &target_body).unwrap().positions;

    // Outer garment, s = 1, clearances measured to the source body and inner garment.
    let outer_binding = BodyBinding::new(&outer, &outer_triangles, &source_body, &bvh).unwrap();
    let outer_hat = ShapeTransfer::new(&outer, &outer_triangles, &options).unwrap().transfer(&outer_binding, &deformed).unwrap().positions;
    let source_layers = CollisionSurface::with_layers((&body_positions, &body_triangles), &[(&inner, &inner_triangles)]).unwrap();
    let outer_clearance = garment_clearances(&outer, &outer_triangles, &source_layers).unwrap();
    for (p, e) in outer.iter().zip(&outer_clearance) {
        if p.y > 2.0 && p.y < 4.0 {
            assert!((e - 0.1).abs() < 1e-9, "outer source clearance {e} at {p}");
        }
    }
    let target_layers = CollisionSurface::with_layers((&deformed, &body_triangles), &[(&inner_fit, &inner_triangles)]).unwrap();
    let mut fitting = Fitting::new(&outer, &outer_triangles, &FittingOptions::default()).unwrap();
    let outer_fit = fitting.fit(&outer_hat, &outer_clearance, &target_layers).unwrap().positions;

    let radius = |p: &DVec3| (p.x * p.x + p.z * p.z).sqrt();
    let inner_max = inner_fit.iter().map(radius).fold(0.0, f64::max);
    let inner_min = inner_fit.iter().map(radius).fold(f64::INFINITY, f64::min);
    let outer_min = outer_fit.iter().filter(|p| p.y > 2.0 && p.y < 4.0).map(radius).fold(f64::INFINITY, f64::min);
    // Away from the inner garment's hems (where the outer one drapes over them) the clearance is kept.
    let outer_mid = outer_fit.iter().filter(|p| p.y > 2.5 && p.y < 3.5).map(radius).fold(f64::INFINITY, f64::min);
    // Fitted against the body alone, the outer garment would end inside the inner one.
    let body_only: Vec<f64> = outer_binding.signed_distances.clone();
    let alone = Fitting::new(&outer, &outer_triangles, &FittingOptions::default()).unwrap().fit(&outer_hat, &body_only, &target_body).unwrap();
    let alone_min = alone.positions.iter().filter(|p| p.y > 2.0 && p.y < 4.0).map(radius).fold(f64::INFINITY, f64::min);
    println!("layers: inner radius {inner_min:.4}..{inner_max:.4}, outer min {outer_min:.4}, mid {outer_mid:.4} (body only: {alone_min:.4})");
    assert!(alone_min < inner_min, "the case must need the layering");
    assert!(outer_min > inner_max, "outer {outer_min} inside inner {inner_max}");
    assert!((inner_min - 1.8).abs() < 0.02 && (outer_mid - inner_max - 0.1).abs() < 0.02, "{inner_min} {outer_mid}");
}

#[wasm_bindgen_test(unsupported = test)]
fn rotating_scaling_and_moving_every_input_does_the_same_to_the_output() {
    let (body, shirt) = load();
    let deformed = bend(&body, 30.0);
    let (lo, hi) = body.bounding_box();
    let s: Vec<f64> = body.positions.iter().map(|p| 1.0 + 0.3 * (p.y - lo.y) / (hi.y - lo.y)).collect();
    let base = run(&body, &shirt, &deformed, &s, &ShapeTransferOptions::default());
    let rotation = DQuat::from_axis_angle(DVec3::new(0.3, -1.0, 0.5).normalize(), 2.1);
    let map = |p: &DVec3| rotation * *p * 100.0 + DVec3::new(250.0, -40.0, 1300.0);
    let moved_body = with_positions(&body, body.positions.iter().map(map).collect());
    let moved_shirt = with_positions(&shirt, shirt.positions.iter().map(map).collect());
    let moved_deformed: Vec<DVec3> = deformed.iter().map(map).collect();
    let moved = run(&moved_body, &moved_shirt, &moved_deformed, &s, &ShapeTransferOptions::default());
    let d = moved.metrics.diagonal;
    let expected: Vec<DVec3> = base.fitted.positions.iter().map(map).collect();
    let error = max_distance(&moved.fitted.positions, &expected) / d;
    let transfer_error = max_distance(&moved.transferred, &base.transferred.iter().map(map).collect::<Vec<_>>()) / d;
    println!("similarity invariance: transfer {transfer_error:.2e} D, fitted {error:.2e} D");
    assert!(transfer_error < 1e-5 && error < 1e-4, "{transfer_error:e} {error:e}");
    assert!((moved.metrics.clearance_error * d - base.metrics.clearance_error * base.metrics.diagonal * 100.0).abs() < 1e-4 * d);
}

#[wasm_bindgen_test(unsupported = test)]
fn options_have_documented_defaults() {
    let fitting: FittingOptions = serde_json::from_str("{}").unwrap();
    assert_eq!(fitting, FittingOptions::default());
    assert_eq!((fitting.iterations, fitting.damping, fitting.hem_weight, fitting.smoothness), (5, 0.05, 10.0, 1.0));
    assert_eq!((fitting.min_clearance, fitting.push_out_rounds, fitting.push_out_weight), (1e-3, 3, 100.0));
    let transfer: ShapeTransferOptions = serde_json::from_str("{}").unwrap();
    assert_eq!(transfer, ShapeTransferOptions::default());
    assert_eq!((transfer.gradients, transfer.anchor_weight, transfer.normal_tolerance), (BodyGradients::VertexBlend, 1e-3, 0.0));
    assert!(Fitting::new(&[DVec3::ZERO], &[], &FittingOptions { damping: 0.0, ..Default::default() }).is_err());
    let bad = [DVec3::ZERO, DVec3::X, DVec3::new(f64::NAN, 0.0, 0.0)];
    assert!(ShapeTransfer::new(&bad, &[[0, 1, 2]], &ShapeTransferOptions::default()).is_err());
}

#[wasm_bindgen_test(unsupported = test)]
fn the_shirt_on_a_bent_body_fits_outside_it_in_a_few_solves() {
    let (body, shirt) = load();
    let deformed = bend(&body, 30.0);
    let s = vec![1.1; body.vertex_count()];
    let clock = web_time();
    let start = clock();
    let bvh = Bvh::new(&body);
    let binding = BodyBinding::new(&shirt.positions, &shirt.triangles, &body, &bvh).unwrap();
    let transfer = ShapeTransfer::new(&shirt.positions, &shirt.triangles, &ShapeTransferOptions::default()).unwrap();
    let transferred = transfer.transfer(&binding, &deformed).unwrap().positions;
    let after_transfer = clock();
    let scale = binding.vertex_field(&s).unwrap();
    let source_surface = CollisionSurface::new(&body.positions, &body.triangles).unwrap();
    let eps = garment_clearances(&shirt.positions, &shirt.triangles, &source_surface).unwrap();
    let clearances: Vec<f64> = scale.iter().zip(&eps).map(|(s, e)| s * e).collect();
    let surface = CollisionSurface::new(&deformed, &body.triangles).unwrap();
    let mut fitting = Fitting::new(&shirt.positions, &shirt.triangles, &FittingOptions::default()).unwrap();
    let fitted = fitting.fit(&transferred, &clearances, &surface).unwrap();
    let end = clock();
    println!(
        "timings (shirt {} vertices on a {}-vertex body): shape transfer {:.1} ms (with BVH and binding), fitting {:.1} ms \
         (with the target's collision surface), total {:.1} ms; {} solves, PCG iterations {:?}",
        shirt.vertex_count(),
        body.vertex_count(),
        (after_transfer - start) * 1e3,
        (end - after_transfer) * 1e3,
        (end - start) * 1e3,
        fitted.solves,
        fitted.pcg_iterations
    );
    // what the timing run checks (issue 19: it asserted only finiteness): the fit's solves ran and
    // converged in few iterations, and the shirt ends outside the bent body (SPEC section 5's bound)
    assert!(fitted.positions.iter().all(|p| p.is_finite()));
    assert!(
        fitted.solves >= 1 && !fitted.pcg_iterations.is_empty() && fitted.pcg_iterations.iter().all(|&i| i > 0 && i < 1000),
        "{} solves, {:?}",
        fitted.solves,
        fitted.pcg_iterations
    );
    let diagonal = deformed_diagonal(&deformed);
    let inside = surface.signed_distances(&fitted.positions).iter().filter(|&&d| d < -0.001 * diagonal).count();
    assert!(inside as f64 <= 0.005 * fitted.positions.len() as f64, "{inside} of {} shirt vertices inside the bent body", fitted.positions.len());
}

fn deformed_diagonal(positions: &[DVec3]) -> f64 {
    let lo = positions.iter().fold(DVec3::INFINITY, |a, b| a.min(*b));
    let hi = positions.iter().fold(DVec3::NEG_INFINITY, |a, b| a.max(*b));
    (hi - lo).length()
}

/// Seconds since an arbitrary origin (wall clock natively; 0 on wasm, where the figures are not read).
fn web_time() -> impl Fn() -> f64 {
    #[cfg(not(target_arch = "wasm32"))]
    {
        let origin = std::time::Instant::now();
        move || origin.elapsed().as_secs_f64()
    }
    #[cfg(target_arch = "wasm32")]
    {
        || 0.0
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn the_penetrating_vertices_are_the_ones_the_penetration_rate_counts() {
    // The shirt as it is, on the body grown by 10% about its centre: much of it ends inside.
    let (body, shirt) = load();
    let centre = body.positions.iter().sum::<DVec3>() / body.vertex_count() as f64;
    let grown = Mesh { positions: body.positions.iter().map(|&p| centre + 1.1 * (p - centre)).collect(), ..body.clone() };
    let bvh = Bvh::new(&body);
    let n = shirt.vertex_count();
    let input = MetricsInput {
        result: &shirt.positions,
        source: &shirt.positions,
        triangles: &shirt.triangles,
        scale: &vec![1.0; n],
        source_distances: &vec![0.0; n],
        source_cosines: &body_cosines(&shirt.positions, &shirt.triangles, &body, &bvh),
    };
    let metrics = garment_metrics(&input, &grown, &Bvh::new(&grown)).expect("metrics");
    let listed = &metrics.penetrating_vertices;
    println!("{} of {n} shirt vertices inside the grown body, rate {}", listed.len(), metrics.penetration_rate);
    assert!(listed.len() > n / 10, "the grown body should swallow much of the shirt: {}", listed.len());
    assert_eq!(listed.len() as f64 / n as f64, metrics.penetration_rate);
    assert!(listed.windows(2).all(|w| w[0] < w[1]) && listed.iter().all(|&v| (v as usize) < n));
    // each listed vertex is inside the grown body: nearer its centre than the body's surface there
    let surface = CollisionSurface::new(&grown.positions, &grown.triangles).expect("surface");
    let signed = surface.signed_distances(&shirt.positions);
    assert!(listed.iter().all(|&v| signed[v as usize] < 0.0), "a listed vertex is outside");
}
