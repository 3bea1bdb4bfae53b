//! The texture stage (eq. 4): the shirt moved onto the cow keeps its print (SPEC section 5 figures
//! before and after), a brushed region keeps its shape better than the rest, a garment that did not
//! move keeps its UVs, and bad input is refused with a message.

use garment_solver::import::read_mesh;
use garment_solver::job::{Job, WeightDab};
use garment_solver::mesh::Mesh;
use garment_solver::procedural_texture::{built_in, logo_ink};
use garment_solver::texture::{vertex_weights, SeamMode, TextureMode, TextureOptions, TextureSolver};
use garment_solver::texture_metrics::{texture_figures, TextureInput};
use glam::{DVec2, DVec3};
use wasm_bindgen_test::wasm_bindgen_test;

const SHIRT: &[u8] = include_bytes!("../../../public/assets/garments/shirt.obj");
const BODY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_base.obj");
const COW: &[u8] = include_bytes!("../../../public/assets/quadrupeds/spot/spot.obj");
const PRESET: &str = include_str!("../../../public/presets/shirt-human-to-cow.job.json");

fn shirt() -> Mesh {
    read_mesh("shirt.obj", SHIRT, &|_| None).expect("shirt")
}

/// A dab on the shirt's chest (front-most vertex near the sternum), in source garment coordinates.
fn chest_dab(shirt: &Mesh, weight: f64) -> WeightDab {
    let chest = shirt.positions.iter().copied().filter(|p| p.x.abs() < 0.3 && (p.y - 4.6).abs() < 0.3).fold(DVec3::new(0.0, 0.0, -9.0), |a, p| if p.z > a.z { p } else { a });
    WeightDab { garment: 0, center: chest.to_array(), radius: 0.6, weight }
}

fn max_distance(a: &[DVec2], b: &[DVec2]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p.distance(*q)).fold(0.0, f64::max)
}

#[wasm_bindgen_test(unsupported = test)]
fn a_garment_that_did_not_move_keeps_its_uvs() {
    let shirt = shirt();
    let dab = chest_dab(&shirt, 10.0);
    for mode in [TextureMode::KeepWorldSize, TextureMode::ScaleWithGarment] {
        for dabs in [vec![], vec![(0, &dab)]] {
            let weights = vertex_weights(&shirt.positions, "shirt", &dabs).expect("weights");
            let options = TextureOptions { mode, ..Default::default() };
            let solution = TextureSolver::new(&shirt, &shirt.positions, &weights, &options).expect("prepare").solve(None).expect("solve");
            assert!(max_distance(&solution.uvs, &shirt.uvs) < 1e-6, "{mode:?}, {} dabs: moved {:e}", dabs.len(), max_distance(&solution.uvs, &shirt.uvs));
            assert!(solution.converged);
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn scaling_the_garment_scales_the_print_in_keep_world_size_and_not_in_scale_with_garment() {
    let shirt = shirt();
    let (lo, hi) = shirt.bounding_box();
    let center = (lo + hi) * 0.5;
    let grown: Vec<DVec3> = shirt.positions.iter().map(|p| center + (*p - center) * 2.0).collect();
    let weights = vec![1.0; shirt.positions.len()];
    let keep = TextureSolver::new(&shirt, &grown, &weights, &TextureOptions::default()).expect("prepare").solve(None).expect("solve");
    let scale =
        TextureSolver::new(&shirt, &grown, &weights, &TextureOptions { mode: TextureMode::ScaleWithGarment, ..Default::default() }).expect("prepare").solve(None).expect("solve");
    assert!(max_distance(&scale.uvs, &shirt.uvs) < 1e-6, "scale with garment keeps the UVs of a uniformly scaled garment");
    for t in &shirt.triangle_uvs {
        let (e_keep, e_src) = (keep.uvs[t[1] as usize] - keep.uvs[t[0] as usize], shirt.uvs[t[1] as usize] - shirt.uvs[t[0] as usize]);
        assert!((e_keep - 2.0 * e_src).length() < 1e-6, "keep world size doubles every UV edge: {e_keep} vs {e_src}");
    }
}

fn preset_with_dab(weight: Option<f64>) -> (Job, Mesh, Mesh, Vec<Mesh>) {
    let mut job = Job::parse(PRESET, "shirt-human-to-cow.job.json").expect("preset");
    let shirt = shirt();
    job.texture_weights = weight.map(|w| vec![chest_dab(&shirt, w)]).unwrap_or_default();
    let body = read_mesh("makehuman_base.obj", BODY, &|_| None).expect("body");
    let cow = read_mesh("spot.obj", COW, &|_| None).expect("cow");
    (job, body, cow, vec![shirt])
}

#[wasm_bindgen_test(unsupported = test)]
fn the_shirt_on_the_cow_keeps_its_print() {
    let (job, body, cow, garments) = preset_with_dab(Some(10.0));
    let t0 = std::cell::Cell::new(0.0);
    let clock = || {
        t0.set(t0.get() + 1.0);
        t0.get()
    };
    let result = garment_solver::transfer::run_transfer(&job, &body, &cow, &garments, &clock, &mut |_| {}).expect("transfer");
    let m = &result.report["metrics"][0];
    let (before, after) = (&m["texture_before"], &m["texture_after"]);
    let figure = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k} missing: {m}"));
    let excess = |v: &serde_json::Value| figure(v, "texture_anisotropy") - 1.0;
    assert!(excess(after) <= 0.5 * excess(before), "anisotropy {} -> {}", figure(before, "texture_anisotropy"), figure(after, "texture_anisotropy"));
    // the issue asks for half; measured 13 Dec (session 4): 0.346 -> 0.119
    assert!(
        figure(after, "texture_scale_spread") <= 0.5 * figure(before, "texture_scale_spread"),
        "scale spread {} -> {}",
        figure(before, "texture_scale_spread"),
        figure(after, "texture_scale_spread")
    );
    assert_eq!(m["uv_flips"], 0);
    // the brushed region: closer to the source's look than before and than the garment as a whole
    let (weighted_before, weighted_after) = (figure(before, "texture_anisotropy_weighted"), figure(after, "texture_anisotropy_weighted"));
    assert!(weighted_after - 1.0 <= 0.25 * (weighted_before - 1.0), "weighted region {weighted_before} -> {weighted_after}");
    assert!(weighted_after < figure(after, "texture_anisotropy"));
    assert!(m["texture_solve"]["converged"].as_bool().unwrap_or(false), "{}", m["texture_solve"]);
    assert_eq!(result.garment_uvs[0].len(), garments[0].uvs.len());
}

#[wasm_bindgen_test(unsupported = test)]
fn a_new_dab_resolves_from_a_warm_start_with_the_same_figures() {
    let shirt = shirt();
    // a smooth bend of the shirt as the "transferred" garment
    let bent: Vec<DVec3> = shirt.positions.iter().map(|p| DVec3::new(p.x * (1.0 + 0.1 * p.y), p.y, p.z * (1.0 - 0.05 * p.y))).collect();
    let dab = chest_dab(&shirt, 10.0);
    let plain = vec![1.0; shirt.positions.len()];
    let weighted = vertex_weights(&shirt.positions, "shirt", &[(0, &dab)]).expect("weights");
    let mut solver = TextureSolver::new(&shirt, &bent, &plain, &TextureOptions::default()).expect("prepare");
    let first = solver.solve(None).expect("first");
    solver.set_weights(&weighted).expect("refactor");
    let warm = solver.solve(Some(&first.uvs)).expect("warm");
    let cold = TextureSolver::new(&shirt, &bent, &weighted, &TextureOptions::default()).expect("prepare").solve(None).expect("cold");
    let figures = |uvs: &[DVec2]| {
        texture_figures(&TextureInput {
            source_positions: &shirt.positions,
            source_uvs: &shirt.uvs,
            positions: &bent,
            uvs,
            triangles: &shirt.triangles,
            triangle_uvs: &shirt.triangle_uvs,
            weighted: Some(solver.heavy_triangles()),
        })
        .expect("figures")
    };
    let (w, c) = (figures(&warm.uvs), figures(&cold.uvs));
    // not identical: a warm start ends elsewhere than the cold start (the guarded iteration stops
    // where the flip guard halts it; see texture.rs)
    assert!((w.texture_anisotropy - c.texture_anisotropy).abs() < 1e-2, "{w:?} vs {c:?}");
    assert_eq!(w.uv_flips, 0);
}

#[wasm_bindgen_test(unsupported = test)]
fn bad_input_is_refused_with_a_message() {
    let shirt = shirt();
    let message = |dab: WeightDab| vertex_weights(&shirt.positions, "shirt", &[(3, &dab)]).expect_err("refused").to_string();
    let good = chest_dab(&shirt, 10.0);
    assert!(message(WeightDab { weight: f64::NAN, ..good.clone() }).contains("texture weight 3: the weight"));
    assert!(message(WeightDab { radius: -1.0, ..good.clone() }).contains("radius must be positive"));
    let far = message(WeightDab { center: [100.0, 0.0, 0.0], ..good.clone() });
    assert!(far.contains("reaches nothing") && far.contains("shirt"), "{far}");
    let mut bare = shirt.clone();
    bare.uvs.clear();
    bare.uv_vertex.clear();
    bare.triangle_uvs.clear();
    let error = TextureSolver::new(&bare, &bare.positions, &vec![1.0; bare.positions.len()], &TextureOptions::default()).expect_err("no UVs").to_string();
    assert!(error.contains("no texture coordinates"), "{error}");
    let error = TextureSolver::new(&shirt, &shirt.positions, &vec![f64::NAN; shirt.positions.len()], &TextureOptions::default()).expect_err("NaN").to_string();
    assert!(error.contains("texture weight NaN"), "{error}");
}

#[wasm_bindgen_test(unsupported = test)]
fn the_built_in_textures_are_pngs_and_the_logo_is_asymmetric() {
    let shirt = shirt();
    for name in ["checker", "stripes", "logo"] {
        let image = built_in(name, &shirt, None, 64).expect(name);
        let png = image.png().expect("png");
        assert!(png.starts_with(&[0x89, b'P', b'N', b'G']));
    }
    assert!(built_in("plaid", &shirt, None, 64).is_none());
    let grid: Vec<DVec2> = (0..40).flat_map(|i| (0..40).map(move |j| DVec2::new((i as f64 + 0.5) / 40.0, (j as f64 + 0.5) / 40.0))).collect();
    let differs = |map: &dyn Fn(DVec2) -> DVec2| grid.iter().filter(|p| logo_ink(**p) != logo_ink(map(**p))).count();
    assert!(differs(&|p| DVec2::new(1.0 - p.x, p.y)) > 100, "mirror left-right shows");
    assert!(differs(&|p| DVec2::new(p.x, 1.0 - p.y)) > 100, "mirror up-down shows");
    assert!(differs(&|p| DVec2::new(p.y, p.x)) > 100, "transpose shows");
}

fn bent(shirt: &Mesh) -> Vec<DVec3> {
    shirt.positions.iter().map(|p| DVec3::new(p.x * (1.0 + 0.1 * p.y), p.y, p.z * (1.0 - 0.05 * p.y))).collect()
}

#[wasm_bindgen_test(unsupported = test)]
fn both_sides_of_a_seam_keep_one_texel_density() {
    let shirt = shirt();
    let positions = bent(&shirt);
    let weights = vec![1.0; shirt.positions.len()];
    let figures = |seams: SeamMode| {
        let options = TextureOptions { seams, ..Default::default() };
        let solution = TextureSolver::new(&shirt, &positions, &weights, &options).expect("prepare").solve(None).expect("solve");
        let input = TextureInput {
            source_positions: &shirt.positions,
            source_uvs: &shirt.uvs,
            positions: &positions,
            uvs: &solution.uvs,
            triangles: &shirt.triangles,
            triangle_uvs: &shirt.triangle_uvs,
            weighted: None,
        };
        (texture_figures(&TextureInput { uvs: &shirt.uvs, ..input }).expect("before"), texture_figures(&input).expect("after"))
    };
    let (source, keep) = figures(SeamMode::Keep);
    assert!(source.seam_density_mismatch > 0.1, "the shirt's own unwrap has seams of unequal density: {source:?}");
    // keep: both sides change their density alike (the undeformed garment keeps its UVs)
    assert!(keep.seam_density_change < 0.1 && keep.seam_density_change_mean < 0.03, "{keep:?}");
    assert!(keep.seam_density_mismatch < source.seam_density_mismatch + 0.05, "{keep:?}");
    // match: both sides take one density, well below the source's mismatch
    let (_, matched) = figures(SeamMode::Match);
    assert!(matched.seam_density_mismatch < 0.5 * source.seam_density_mismatch, "{:?} vs source {:?}", matched, source);
    assert_eq!(matched.uv_flips, 0);
}
