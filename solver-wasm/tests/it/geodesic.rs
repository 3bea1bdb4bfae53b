//! Loops on the surface: exact geodesic lengths at any resolution, the tape measure, bad loops.
//! The same cases run natively (`cargo test`) and in wasm (`wasm-pack test --node`).

use std::f64::consts::PI;

use garment_solver::bvh::Bvh;
use garment_solver::geodesic::{geodesic_loop, snap_points, LoopMeasure, LoopPath, SurfaceLoop};
use garment_solver::geodesic_path::GeodesicSolver;
use garment_solver::girth::measure_loop;
use garment_solver::import::read_mesh;
use garment_solver::mesh::{Mesh, SurfacePoint};
use garment_solver::topology::Topology;
use glam::{DVec2, DVec3};
use wasm_bindgen_test::wasm_bindgen_test;

const BODY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_base.obj");
const PROXY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_proxy1591.obj");

/// xorshift64*: a fixed, dependency-free sequence in [0, 1).
struct Random(u64);
impl Random {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn mesh_of(name: &str, positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Mesh {
    Mesh {
        name: name.to_owned(),
        file_vertex_to_vertex: (0..positions.len() as u32).collect(),
        positions,
        triangles,
        uvs: Vec::new(),
        uv_vertex: Vec::new(),
        triangle_uvs: Vec::new(),
        texture: None,
        material_name: None,
        warnings: Vec::new(),
    }
}

fn load(name: &str, bytes: &[u8]) -> Mesh {
    match read_mesh(name, bytes, &|_| None) {
        Ok(mesh) => mesh,
        Err(e) => panic!("{name} failed to load: {e}"),
    }
}

/// An open tube around the y axis whose cross-section is `profile(angle)` (a point of the xz plane),
/// `around` x `rows` quads with vertex angles and heights jittered by up to `jitter` of a step
/// (vertices stay on the surface) and a random diagonal in each quad.
fn extrusion(profile: &dyn Fn(f64) -> DVec2, height: f64, around: usize, rows: usize, jitter: f64, seed: u64) -> Mesh {
    let mut random = Random(seed);
    let mut positions = Vec::new();
    for i in 0..=rows {
        for j in 0..around {
            let angle = 2.0 * PI * (j as f64 + jitter * (random.next() - 0.5)) / around as f64;
            let y = if i == 0 || i == rows { i as f64 } else { i as f64 + jitter * (random.next() - 0.5) };
            let p = profile(angle);
            positions.push(DVec3::new(p.x, height * y / rows as f64, p.y));
        }
    }
    let index = |i: usize, j: usize| (i * around + j % around) as u32;
    let mut triangles = Vec::new();
    for i in 0..rows {
        for j in 0..around {
            let (a, b, c, d) = (index(i, j), index(i, j + 1), index(i + 1, j + 1), index(i + 1, j));
            if random.next() < 0.5 {
                triangles.extend([[a, c, b], [a, d, c]]);
            } else {
                triangles.extend([[a, d, b], [b, d, c]]);
            }
        }
    }
    mesh_of("tube", positions, triangles)
}

fn cylinder(radius: f64, around: usize, rows: usize, seed: u64) -> Mesh {
    extrusion(&|t| DVec2::new(radius * t.cos(), radius * t.sin()), 2.0 * radius, around, rows, 0.6, seed)
}

/// A subdivided icosahedron projected onto the sphere of `radius`.
fn icosphere(radius: f64, levels: usize) -> Mesh {
    let g = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<DVec3> = [
        (-1.0, g, 0.0),
        (1.0, g, 0.0),
        (-1.0, -g, 0.0),
        (1.0, -g, 0.0),
        (0.0, -1.0, g),
        (0.0, 1.0, g),
        (0.0, -1.0, -g),
        (0.0, 1.0, -g),
        (g, 0.0, -1.0),
        (g, 0.0, 1.0),
        (-g, 0.0, -1.0),
        (-g, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize() * radius)
    .collect();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        (positions, triangles) = subdivide(&positions, &triangles);
        positions.iter_mut().for_each(|p| *p = p.normalize() * radius);
    }
    mesh_of("icosphere", positions, triangles)
}

/// 1-to-4 midpoint subdivision (the surface stays the same, only the triangulation changes).
fn subdivide(positions: &[DVec3], triangles: &[[u32; 3]]) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut positions = positions.to_vec();
    let mut midpoints = std::collections::HashMap::new();
    let mut out = Vec::with_capacity(4 * triangles.len());
    for &[a, b, c] in triangles {
        let mut mid = |p: u32, q: u32| {
            *midpoints.entry((p.min(q), p.max(q))).or_insert_with(|| {
                positions.push(0.5 * (positions[p as usize] + positions[q as usize]));
                positions.len() as u32 - 1
            })
        };
        let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
        out.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    (positions, out)
}

fn snap(mesh: &Mesh, positions: &[DVec3]) -> Vec<SurfacePoint> {
    snap_points(mesh, &Bvh::new(mesh), positions, "test").unwrap_or_else(|e| panic!("snap failed: {e}"))
}

fn geodesic(mesh: &Mesh, points: &[SurfacePoint]) -> SurfaceLoop {
    geodesic_loop(mesh, &Topology::new(mesh), "test", points).unwrap_or_else(|e| panic!("geodesic loop failed: {e}"))
}

/// Length of the edge-graph (Dijkstra) loop through the same points.
fn dijkstra_length(mesh: &Mesh, points: &[SurfacePoint]) -> f64 {
    let solver = GeodesicSolver::new(mesh, &Topology::new(mesh));
    (0..points.len()).map(|i| solver.edge_path(&points[i], &points[(i + 1) % points.len()], None).expect("connected").1).sum()
}

/// Every piece of the path lies in its face, and the pieces join up into one closed polyline.
fn assert_closed_on_surface(mesh: &Mesh, surface_loop: &SurfaceLoop) {
    let pieces = &surface_loop.pieces;
    assert!(!pieces.is_empty());
    let scale = mesh.diagonal();
    for (k, piece) in pieces.iter().enumerate() {
        for w in piece.from.iter().chain(&piece.to) {
            assert!((-1e-9..=1.0 + 1e-9).contains(w), "piece {k} leaves its face: {piece:?}");
        }
        let end = SurfacePoint { face: piece.face, barycentric: piece.to }.position(mesh);
        let next = pieces[(k + 1) % pieces.len()];
        let start = SurfacePoint { face: next.face, barycentric: next.from }.position(mesh);
        assert!((end - start).length() < 1e-9 * scale, "gap after piece {k}: {}", (end - start).length());
    }
    assert!((surface_loop.path_length() - surface_loop.length).abs() < 1e-9 * surface_loop.length);
    assert_eq!(surface_loop.path.len(), pieces.len());
}

#[wasm_bindgen_test(unsupported = test)]
fn cylinder_loop_is_two_pi_r_at_every_resolution() {
    let radius = 1.5;
    for (around, rows, seed) in [(32, 12, 1), (64, 24, 2), (128, 48, 3)] {
        let mesh = cylinder(radius, around, rows, seed);
        // Four points around at mid-height, not at vertices.
        let positions: Vec<DVec3> = (0..4)
            .map(|k| {
                let t = 0.3 + k as f64 * PI / 2.0 + 0.1 * (k % 2) as f64;
                DVec3::new(radius * t.cos(), radius, radius * t.sin())
            })
            .collect();
        let points = snap(&mesh, &positions);
        let result = geodesic(&mesh, &points);
        assert_closed_on_surface(&mesh, &result);
        let exact = 2.0 * PI * radius;
        let error = result.length / exact - 1.0;
        let dijkstra_error = dijkstra_length(&mesh, &points) / exact - 1.0;
        println!("cylinder {around} x {rows}: geodesic {:+.3} %, edge-graph Dijkstra {:+.3} %", 100.0 * error, 100.0 * dijkstra_error);
        assert!(error.abs() < 0.005, "{around} around: length {} vs 2 pi r = {exact}", result.length);
        assert!(dijkstra_error > error, "the edge path cannot be shorter than the geodesic");
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn great_circle_on_a_sphere_is_two_pi_r() {
    let radius = 2.0;
    let mesh = icosphere(radius, 4);
    let normal = DVec3::new(1.0, 2.0, 3.0).normalize();
    let u = normal.any_orthonormal_vector();
    let w = normal.cross(u);
    let positions: Vec<DVec3> = (0..3).map(|k| radius * (u * (2.0 * PI * k as f64 / 3.0).cos() + w * (2.0 * PI * k as f64 / 3.0).sin())).collect();
    let points = snap(&mesh, &positions);
    let result = geodesic(&mesh, &points);
    assert_closed_on_surface(&mesh, &result);
    let exact = 2.0 * PI * radius;
    let error = result.length / exact - 1.0;
    println!(
        "icosphere ({} faces): geodesic {:+.3} %, edge-graph Dijkstra {:+.3} %",
        mesh.triangle_count(),
        100.0 * error,
        100.0 * (dijkstra_length(&mesh, &points) / exact - 1.0)
    );
    assert!(error.abs() < 0.005, "length {} vs 2 pi R = {exact}", result.length);
}

/// Points around the waist of a body: where the horizontal plane at `height` cuts the torso's edges,
/// the extremes in x and z (the plane also cuts the hands, which are farther out).
fn waist_points(mesh: &Mesh, height: f64) -> Vec<DVec3> {
    let topology = Topology::new(mesh);
    let cuts: Vec<DVec3> = topology
        .edges
        .iter()
        .filter_map(|&[a, b]| {
            let (p, q) = (mesh.positions[a as usize], mesh.positions[b as usize]);
            ((p.y - height) * (q.y - height) < 0.0).then(|| p.lerp(q, (height - p.y) / (q.y - p.y)))
        })
        .filter(|p| p.x.abs() < 2.5)
        .collect();
    let extreme = |key: &dyn Fn(&DVec3) -> f64| *cuts.iter().max_by(|a, b| key(a).total_cmp(&key(b))).expect("the plane cuts the torso");
    vec![extreme(&|p| p.z), extreme(&|p| p.x), extreme(&|p| -p.z), extreme(&|p| -p.x)]
}

#[wasm_bindgen_test(unsupported = test)]
fn waist_measures_the_same_at_every_resolution() {
    let body = load("makehuman_base.obj", BODY);
    let positions = waist_points(&body, 2.4);
    let points = snap(&body, &positions);
    let base = geodesic(&body, &points);
    assert_closed_on_surface(&body, &base);

    let (sub_positions, sub_triangles) = subdivide(&body.positions, &body.triangles);
    let fine = mesh_of("makehuman_base subdivided", sub_positions, sub_triangles);
    let fine_loop = geodesic(&fine, &snap(&fine, &positions));
    let proxy = load("makehuman_proxy1591.obj", PROXY);
    let proxy_loop = geodesic(&proxy, &snap(&proxy, &positions));
    let relative = |x: f64| 100.0 * (x / base.length - 1.0);
    println!(
        "waist: base {:.4} ({} faces), subdivided {:+.4} %, proxy1591 {:+.3} %; edge-graph Dijkstra: base {:+.3} %, subdivided {:+.3} %, proxy {:+.3} %",
        base.length,
        body.triangle_count(),
        relative(fine_loop.length),
        relative(proxy_loop.length),
        relative(dijkstra_length(&body, &points)),
        relative(dijkstra_length(&fine, &snap(&fine, &positions))),
        relative(dijkstra_length(&proxy, &snap(&proxy, &positions))),
    );
    assert!(relative(fine_loop.length).abs() < 1.0);
    assert!(relative(proxy_loop.length).abs() < 1.0);
    // A waist of a 16.6-unit-tall body is a few units round.
    assert!(base.length > 5.0 && base.length < 12.0, "waist {}", base.length);
}

#[wasm_bindgen_test(unsupported = test)]
fn moving_a_point_re_solves_like_a_fresh_loop() {
    let body = load("makehuman_base.obj", BODY);
    let solver = GeodesicSolver::new(&body, &Topology::new(&body));
    let positions = waist_points(&body, 2.4);
    let points = snap(&body, &positions);
    let mut edited = LoopPath::new(&solver, "waist", &points).expect("a valid loop");
    let lower = waist_points(&body, 2.2);
    let moved = snap(&body, &lower[1..2])[0];
    // Moved again and again to the same place: the same loop every time. (How long a loop and a move
    // take is a figure of `npm run bench`, section 2 (loops, one point moved), not a test's bound.)
    for _ in 0..20 {
        edited.move_point(&solver, 1, moved).expect("a valid move");
    }
    let mut fresh_points = points.clone();
    fresh_points[1] = moved;
    let fresh = LoopPath::new(&solver, "waist", &fresh_points).expect("a valid loop");
    assert!((edited.length() - fresh.length()).abs() < 1e-9 * fresh.length());
    assert_eq!(edited.to_surface_loop().pieces, fresh.to_surface_loop().pieces);
    // Moving a point somewhere else changes the length.
    assert!((fresh.length() - LoopPath::new(&solver, "waist", &points).expect("valid").length()).abs() > 1e-6);
}

#[wasm_bindgen_test(unsupported = test)]
fn scaling_the_mesh_scales_the_length() {
    let mesh = icosphere(1.0, 3);
    let positions = [DVec3::new(1.0, 0.2, 0.1), DVec3::new(-0.3, 1.0, 0.2), DVec3::new(-0.2, -0.4, 1.0), DVec3::new(0.1, -1.0, -0.3)];
    let points = snap(&mesh, &positions);
    let unit = geodesic(&mesh, &points);
    for k in [0.01, 2.5, 1000.0] {
        let scaled = mesh_of("scaled", mesh.positions.iter().map(|p| *p * k).collect(), mesh.triangles.clone());
        let result = geodesic(&scaled, &points);
        assert!((result.length / (k * unit.length) - 1.0).abs() < 1e-9, "k = {k}: {} vs {}", result.length, k * unit.length);
        let tape = measure_loop(&mesh, &Topology::new(&mesh), "test", &points, LoopMeasure::Tape).expect("tape");
        let tape_scaled = measure_loop(&scaled, &Topology::new(&scaled), "test", &points, LoopMeasure::Tape).expect("tape");
        assert!((tape_scaled.length / (k * tape.length) - 1.0).abs() < 1e-9);
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn crossed_faces_carry_the_whole_length() {
    let mesh = cylinder(1.0, 48, 16, 7);
    let points = snap(&mesh, &[DVec3::new(1.0, 1.0, 0.0), DVec3::new(-0.5, 1.1, 0.87), DVec3::new(-0.5, 0.9, -0.87)]);
    let result = geodesic(&mesh, &points);
    let faces = result.crossed_faces();
    let total: f64 = faces.iter().map(|f| f.length).sum();
    assert!((total - result.length).abs() < 1e-9 * result.length);
    let mut seen = std::collections::HashSet::new();
    for f in &faces {
        assert!(seen.insert(f.face), "face {} listed twice", f.face);
        assert!((f.weights.iter().sum::<f64>() - 1.0).abs() < 1e-9 && f.weights.iter().all(|w| *w >= -1e-12));
    }
    // A loop round a 48-sided tube crosses at least one face per side.
    assert!(faces.len() >= 48);
}

/// Perimeter of the convex hull by gift wrapping (independent of the solver's monotone chain).
fn gift_wrap_perimeter(points: &[DVec2]) -> f64 {
    let start = (0..points.len()).min_by(|&a, &b| points[a].x.total_cmp(&points[b].x)).expect("points");
    let (mut at, mut perimeter) = (start, 0.0);
    loop {
        let mut next = (at + 1) % points.len();
        for (k, p) in points.iter().enumerate() {
            let turn = (points[next] - points[at]).perp_dot(*p - points[at]);
            if turn < 0.0 || (turn == 0.0 && (*p - points[at]).length() > (points[next] - points[at]).length()) {
                next = k;
            }
        }
        perimeter += (points[next] - points[at]).length();
        at = next;
        if at == start {
            return perimeter;
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn tape_on_a_cylinder_is_two_pi_r() {
    let radius = 0.8;
    let around = 96;
    let mesh = cylinder(radius, around, 20, 11);
    let points = snap(&mesh, &[DVec3::new(radius, 0.8, 0.0), DVec3::new(0.0, 0.8, radius), DVec3::new(-radius, 0.8, 0.0)]);
    let tape = measure_loop(&mesh, &Topology::new(&mesh), "bust", &points, LoopMeasure::Tape).expect("tape");
    assert_eq!(tape.measure, LoopMeasure::Tape);
    // The section is a polygon inscribed in the circle: short of 2 pi r by the chord error, at most
    // about pi^2 / (6 n^2) for n sides (jittered sides: allow twice that).
    let exact = 2.0 * PI * radius;
    let error = 1.0 - tape.length / exact;
    println!("tape on a {around}-sided cylinder: {:+.4} %", -100.0 * error);
    assert!(error >= -1e-9 && error < 2.0 * PI * PI / (6.0 * (around * around) as f64), "tape {} vs {exact}", tape.length);
    // The section of a jittered tube is all but convex: the tape follows it within a hair.
    assert!(tape.length <= tape.path_length() + 1e-12 && tape.path_length() - tape.length < 1e-3 * exact);
}

#[wasm_bindgen_test(unsupported = test)]
fn tape_bridges_the_hollows_of_a_peanut() {
    let profile = |t: f64| DVec2::new(t.cos(), t.sin()) * (1.0 + 0.6 * (2.0 * t).cos());
    let around = 120;
    // No jitter in height, so that the section at mid-height runs through a row of vertices.
    let mesh = extrusion(&profile, 1.0, around, 10, 0.0, 5);
    let row: Vec<DVec3> = mesh.positions.iter().copied().filter(|p| (p.y - 0.5).abs() < 1e-12).collect();
    assert_eq!(row.len(), around);
    let points = snap(&mesh, &[row[0], row[around / 4], row[around / 2], row[3 * around / 4]]);
    let tape = measure_loop(&mesh, &Topology::new(&mesh), "hips", &points, LoopMeasure::Tape).expect("tape");
    let section: Vec<DVec2> = row.iter().map(|p| DVec2::new(p.x, p.z)).collect();
    let section_perimeter: f64 = (0..around).map(|k| (section[(k + 1) % around] - section[k]).length()).sum();
    let hull = gift_wrap_perimeter(&section);
    println!("peanut: tape {:.5}, hull {hull:.5}, section {section_perimeter:.5}", tape.length);
    assert!((tape.length - hull).abs() < 1e-9 * hull, "tape {} vs hull {hull}", tape.length);
    assert!(tape.length < 0.97 * section_perimeter);
    assert!((tape.path_length() - section_perimeter).abs() < 1e-9 * section_perimeter);
    // The geodesic through the same points follows the hollows: longer than the tape.
    let geodesic_length = geodesic(&mesh, &points).length;
    assert!(geodesic_length > tape.length);
}

#[wasm_bindgen_test(unsupported = test)]
fn tape_keeps_the_section_nearest_the_points() {
    // Two tubes side by side in one mesh, the plane through points on one also cuts the other.
    let near = cylinder(1.0, 48, 8, 3);
    let mut positions = near.positions.clone();
    let offset = positions.len() as u32;
    positions.extend(cylinder(0.5, 48, 8, 4).positions.iter().map(|p| *p + DVec3::new(4.0, 0.0, 0.0)));
    let mut triangles = near.triangles.clone();
    triangles.extend(cylinder(0.5, 48, 8, 4).triangles.iter().map(|t| t.map(|v| v + offset)));
    let mesh = mesh_of("two tubes", positions, triangles);
    let points = snap(&mesh, &[DVec3::new(1.0, 1.0, 0.0), DVec3::new(0.0, 1.0, 1.0), DVec3::new(-1.0, 1.0, 0.0)]);
    let tape = measure_loop(&mesh, &Topology::new(&mesh), "thigh", &points, LoopMeasure::Tape).expect("tape");
    assert!((tape.length / (2.0 * PI) - 1.0).abs() < 0.005, "tape {}", tape.length);
}

fn input_error(result: garment_solver::Result<SurfaceLoop>) -> String {
    match result {
        Ok(l) => panic!("should have been refused, got a loop of length {} through {:?}", l.length, l.points),
        Err(e) => {
            assert!(e.is_input(), "expected an input error, got {e}");
            e.to_string()
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn bad_loops_are_refused_with_their_name_and_point() {
    let mesh = cylinder(1.0, 32, 8, 9);
    let topology = Topology::new(&mesh);
    let bvh = Bvh::new(&mesh);
    let on = |p: DVec3| snap(&mesh, &[p])[0];
    let a = on(DVec3::new(1.0, 1.0, 0.0));
    let b = on(DVec3::new(-1.0, 1.0, 0.0));

    let message = input_error(geodesic_loop(&mesh, &topology, "waist", &[a]));
    assert!(message.contains("waist") && message.contains("2 distinct"), "{message}");
    let message = input_error(geodesic_loop(&mesh, &topology, "waist", &[a, a, a]));
    assert!(message.contains("waist") && message.contains("2 distinct"), "{message}");
    let message = input_error(geodesic_loop(&mesh, &topology, "waist", &[]));
    assert!(message.contains("waist"), "{message}");

    // Points a hair apart: distinct, but the loop through them has no length.
    let (mut near_a, mut nearer_a) = (a, a);
    near_a.barycentric[0] += 1e-14;
    near_a.barycentric[1] -= 1e-14;
    nearer_a.barycentric[2] += 1e-14;
    nearer_a.barycentric[1] -= 1e-14;
    let message = input_error(geodesic_loop(&mesh, &topology, "waist", &[a, near_a, nearer_a]));
    assert!(message.contains("waist") && message.contains("zero length"), "{message}");

    // A point on another connected part.
    let mut positions = mesh.positions.clone();
    let offset = positions.len() as u32;
    positions.extend(mesh.positions.iter().map(|p| *p + DVec3::new(5.0, 0.0, 0.0)));
    let mut triangles = mesh.triangles.clone();
    triangles.extend(mesh.triangles.iter().map(|t| t.map(|v| v + offset)));
    let two = mesh_of("two tubes", positions, triangles);
    let other = SurfacePoint { face: mesh.triangle_count() as u32 + a.face, barycentric: a.barycentric };
    let message = input_error(geodesic_loop(&two, &Topology::new(&two), "hips", &[a, b, other]));
    assert!(message.contains("hips") && message.contains("point 2") && message.contains("connected"), "{message}");

    // A face out of range, and weights that are not barycentric.
    let message = input_error(geodesic_loop(&mesh, &topology, "neck", &[a, b, SurfacePoint { face: 1_000_000, barycentric: [1.0, 0.0, 0.0] }]));
    assert!(message.contains("neck") && message.contains("point 2") && message.contains("1000000"), "{message}");
    let message = input_error(geodesic_loop(&mesh, &topology, "neck", &[a, SurfacePoint { face: 0, barycentric: [0.5, f64::NAN, 0.5] }]));
    assert!(message.contains("neck") && message.contains("point 1"), "{message}");

    // A position off the mesh (more than 5 % of the diagonal away), and a non-finite one.
    let message = input_error(snap_points(&mesh, &bvh, &[DVec3::new(1.0, 1.0, 0.0), DVec3::new(0.0, 1.0, 30.0)], "knee").map(|_| unreachable_loop()));
    assert!(message.contains("knee") && message.contains("point 1") && message.contains("not on"), "{message}");
    let message = input_error(snap_points(&mesh, &bvh, &[DVec3::new(f64::NAN, 1.0, 0.0)], "knee").map(|_| unreachable_loop()));
    assert!(message.contains("knee") && message.contains("point 0"), "{message}");
    // A point just off the surface (within the limit) snaps onto it.
    assert!(snap_points(&mesh, &bvh, &[DVec3::new(1.05, 1.0, 0.0)], "knee").is_ok());

    // The tape measure needs a plane: three points on one line have none.
    let line = [[1.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.0, 1.0, 0.0]].map(|w| SurfacePoint { face: 40, barycentric: w });
    let message = input_error(measure_loop(&mesh, &topology, "sleeve", &line, LoopMeasure::Tape));
    assert!(message.contains("sleeve") && message.contains("line"), "{message}");

    // Moving a point of an edited loop onto another part is refused and leaves the loop as it was.
    let solver = GeodesicSolver::new(&two, &Topology::new(&two));
    let c = on(DVec3::new(0.0, 1.0, 1.0));
    let mut edited = LoopPath::new(&solver, "hips", &[a, b, c]).expect("valid");
    let before = edited.length();
    assert!(edited.move_point(&solver, 1, other).is_err());
    assert_eq!(edited.length(), before);
}

fn unreachable_loop() -> SurfaceLoop {
    panic!("snap_points should have failed")
}

#[wasm_bindgen_test(unsupported = test)]
fn two_point_loop_goes_round_both_sides() {
    let radius = 1.0;
    let mesh = cylinder(radius, 64, 16, 21);
    let points = snap(&mesh, &[DVec3::new(radius, 1.0, 0.0), DVec3::new(-radius, 1.0, 0.1)]);
    let result = geodesic(&mesh, &points);
    assert_closed_on_surface(&mesh, &result);
    assert!((result.length / (2.0 * PI * radius) - 1.0).abs() < 0.005, "length {}", result.length);
}

#[wasm_bindgen_test(unsupported = test)]
fn points_on_vertices_and_edges() {
    let radius = 1.0;
    let mesh = cylinder(radius, 64, 16, 31);
    let topology = Topology::new(&mesh);
    // Points exactly at vertices of the middle row, and one on an edge between two of them.
    let vertex_point = |v: u32| {
        let f = mesh.triangles.iter().position(|t| t.contains(&v)).expect("used vertex");
        let k = mesh.triangles[f].iter().position(|&x| x == v).expect("corner");
        let mut w = [0.0; 3];
        w[k] = 1.0;
        SurfacePoint { face: f as u32, barycentric: w }
    };
    let row = 8 * 64;
    let edge_point = {
        let f = mesh.triangles.iter().position(|t| t.contains(&(row as u32 + 40)) && t.contains(&(row as u32 + 41))).expect("edge");
        let t = mesh.triangles[f];
        SurfacePoint {
            face: f as u32,
            barycentric: t.map(|v| {
                if v == row as u32 + 40 {
                    0.3
                } else if v == row as u32 + 41 {
                    0.7
                } else {
                    0.0
                }
            }),
        }
    };
    let points = [vertex_point(row as u32), vertex_point(row as u32 + 20), edge_point];
    let result = geodesic_loop(&mesh, &topology, "cuff", &points).expect("valid");
    assert_closed_on_surface(&mesh, &result);
    assert!((result.length / (2.0 * PI * radius) - 1.0).abs() < 0.005, "length {}", result.length);
    // The path passes through the points themselves.
    for p in &points {
        let at = p.position(&mesh);
        let nearest = result.path.iter().map(|q| (q.position(&mesh) - at).length()).fold(f64::INFINITY, f64::min);
        assert!(nearest < 1e-9, "the loop misses a point by {nearest}");
    }
}
