//! The garment's crumples untangled over the body (`garment_untangle`): a patch over a sphere with a
//! Z-fold in it (a band laid back over its neighbour, its triangles turned over against the body)
//! comes out with at most a tenth of them turned, its rim where it was, every vertex outside the
//! body; and the option on the cow preset turns fewer of the shirt's triangles, with the same hems.

use crate::support::meshes::sphere_obj;

use garment_solver::correspondence::surface_untangle::Surface;
use garment_solver::fitting::CollisionSurface;
use garment_solver::garment_metrics::{body_cosines, turned_triangles};
use garment_solver::garment_untangle::untangle_garment;
use garment_solver::import::read_mesh;
use garment_solver::mesh::Mesh;
use glam::DVec3;
use wasm_bindgen_test::wasm_bindgen_test;

const RADIUS: f64 = 1.0;
const HEIGHT: f64 = 0.05;
const CELLS: usize = 24;
/// The patch spans [-SPAN, SPAN]^2 in the tangent coordinates of the sphere's top.
const SPAN: f64 = 0.5;

/// The ball, its triangles facing outwards (a positive enclosed volume).
fn body() -> Mesh {
    let mut ball = read_mesh("ball.obj", sphere_obj(&|d| d * RADIUS, 48, 64, (0.0, 1.0), false).as_bytes(), &|_| None).expect("ball");
    let volume: f64 = ball.triangles.iter().map(|t| t.map(|v| ball.positions[v as usize])).map(|[a, b, c]| a.dot(b.cross(c))).sum();
    if volume < 0.0 {
        for t in &mut ball.triangles {
            t.swap(1, 2);
        }
    }
    ball
}

/// The grid's vertices over the sphere's top at `HEIGHT`, row by row, the column coordinate `u`
/// passed through `fold(u, v)`.
fn patch_positions(fold: &dyn Fn(f64, f64) -> f64) -> Vec<DVec3> {
    let mut positions = Vec::new();
    for i in 0..=CELLS {
        for j in 0..=CELLS {
            let (u, v) = (-SPAN + 2.0 * SPAN * i as f64 / CELLS as f64, -SPAN + 2.0 * SPAN * j as f64 / CELLS as f64);
            positions.push(DVec3::new(fold(u, v), 1.0, v).normalize() * (RADIUS + HEIGHT));
        }
    }
    positions
}

/// A Z-fold of depth 0.08 across the middle of the patch, fading to nothing 0.3 from the middle (the
/// rim is 0.5 from it).
fn z_fold(u: f64, v: f64) -> f64 {
    let a = 0.08 * (1.0 - (v / 0.3).powi(2)).max(0.0);
    if u <= 0.0 {
        u
    } else if u <= a {
        -u
    } else {
        u - 2.0 * a
    }
}

/// The smooth grid patch (the source garment).
fn patch() -> Mesh {
    let mut text = String::new();
    for p in patch_positions(&|u, _| u) {
        text.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
    }
    let at = |i: usize, j: usize| 1 + i * (CELLS + 1) + j;
    for i in 0..CELLS {
        for j in 0..CELLS {
            // counter-clockwise seen from above (+y)
            text.push_str(&format!("f {} {} {}\nf {} {} {}\n", at(i, j), at(i, j + 1), at(i + 1, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1)));
        }
    }
    read_mesh("patch.obj", text.as_bytes(), &|_| None).expect("patch")
}

#[wasm_bindgen_test(unsupported = test)]
fn a_z_fold_over_a_sphere_comes_out_untangled_with_its_rim_held() {
    let body = body();
    let source = patch();
    // Z-fold: columns in (0, a] run backwards, the rest of the row shifted back by 2a to meet them;
    // `a` fades out towards the rim (the rim is held, so a fold through it could not be undone)
    let folded = Mesh { positions: patch_positions(&z_fold), ..source.clone() };
    let bvh = garment_solver::bvh::Bvh::new(&body);
    let normals = body.vertex_normals();
    let source_cosines = body_cosines(&source.positions, &source.triangles, &body, &bvh);
    assert!(source_cosines.iter().all(|&c| c > 0.9), "the source patch faces the body's outside");
    let turned = |p: &[DVec3]| turned_triangles(&source_cosines, p, &source.triangles, (&body, &bvh)).iter().filter(|&&t| t).count();
    let before = turned(&folded.positions);
    assert!(before >= CELLS, "the fold turns a band of triangles over: {before}");

    let surface = CollisionSurface::new(&body.positions, &body.triangles).expect("surface");
    let min_height = 1e-3 * surface.extent();
    let mut positions = folded.positions.clone();
    let report = untangle_garment(&mut positions, &source, &source_cosines, &Surface { mesh: &body, bvh: &bvh, vertex_normals: &normals }, &surface, 2, min_height);
    let after = turned(&positions);
    println!("# Z-fold over a sphere: {before} -> {after} triangles turned, {} vertices moved", report.moved);
    assert!(report.kept, "{report:?}");
    assert_eq!(report.turned_before, before);
    assert_eq!(report.turned_after, after);
    assert!(after * 10 <= before, "a tenth or more still turned: {report:?}");

    // the rim (the garment's opening) exactly where it was; every vertex outside the ball
    let topology = garment_solver::topology::Topology::new(&source);
    for &v in topology.boundary_loops.iter().flatten() {
        assert_eq!(positions[v as usize], folded.positions[v as usize], "rim vertex {v} moved");
    }
    let lowest = positions.iter().map(|p| p.length() - RADIUS).fold(f64::INFINITY, f64::min);
    assert!(lowest > 0.5 * min_height, "a vertex {lowest} over the ball");
    // only the fold and its rings moved
    assert!(report.moved < positions.len() / 3, "{} of {} vertices moved", report.moved, positions.len());

    // Nothing turned: nothing to do, nothing moved
    let mut smooth = source.positions.clone();
    let report = untangle_garment(&mut smooth, &source, &source_cosines, &Surface { mesh: &body, bvh: &bvh, vertex_normals: &normals }, &surface, 2, min_height);
    assert!(!report.kept && report.moved == 0 && report.turned_before == 0, "{report:?}");
    assert_eq!(smooth, source.positions);
}

/// The option on the cow preset: fewer of the shirt's triangles turned over, the openings exactly as
/// flat as without it (held), nothing inside the cow, and what it did in the garment's metrics entry.
#[wasm_bindgen_test(unsupported = test)]
fn on_the_cow_preset_the_option_turns_fewer_triangles_and_keeps_the_hems() {
    const SHIRT: &[u8] = include_bytes!("../../../public/assets/garments/shirt.obj");
    const BODY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_base.obj");
    const COW: &[u8] = include_bytes!("../../../public/assets/quadrupeds/spot/spot.obj");
    const PRESET: &str = include_str!("../../../public/presets/shirt-human-to-cow.job.json");
    let shirt = read_mesh("shirt.obj", SHIRT, &|_| None).expect("shirt");
    let body = read_mesh("makehuman_base.obj", BODY, &|_| None).expect("body");
    let cow = read_mesh("spot.obj", COW, &|_| None).expect("cow");
    let run = |rings: usize| {
        let mut job = garment_solver::job::Job::parse(PRESET, "shirt-human-to-cow.job.json").expect("preset");
        job.options.fitting.untangle_rings = rings;
        let result = garment_solver::transfer::run_transfer(&job, &body, &cow, std::slice::from_ref(&shirt), &|| 0.0, &mut |_| {}).expect("transfer");
        result.report["metrics"][0].clone()
    };
    let (off, on) = (run(0), run(2));
    let figure = |m: &serde_json::Value, key: &str| m[key].as_f64().unwrap_or_else(|| panic!("{key} in {m}"));
    println!(
        "# cow preset, shirt turned {:.2}% -> {:.2}% with the untangling ({})",
        100.0 * figure(&off, "garment_turned"),
        100.0 * figure(&on, "garment_turned"),
        on["untangling"]
    );
    assert!(off.get("untangling").is_none(), "off by default: {off}");
    assert_eq!(on["untangling"]["kept"], true, "{}", on["untangling"]);
    assert!(figure(&on, "garment_turned") < 0.8 * figure(&off, "garment_turned"), "turned {} with it, {} without", figure(&on, "garment_turned"), figure(&off, "garment_turned"));
    assert_eq!(on["hem_planarity"], off["hem_planarity"], "the openings are held");
    assert_eq!(figure(&on, "max_penetration"), 0.0);
}
