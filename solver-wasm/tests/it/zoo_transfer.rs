//! The generality issue (16): the whole pipeline on characters it has never seen — every case of the
//! procedural zoo (`support/zoo.rs`: nine breeds from dachshund to giraffe, standing, walking,
//! sitting, crouching, grazing, head turned, closed and open, in other units and orientations) with
//! the shirt from the demo human, layered shirt and trousers on some of them, and every shipped
//! preset with its marker targets moved at random by up to 2% of the target's diagonal.
//!
//! Each case's figures are printed as one row of a table (run with `--nocapture` to see it), and
//! every case is checked on its own, never on a mean. The SPEC bounds the product meets on every
//! case are asserted as the issue states them: penetration, finite figures, layers not crossed.
//! `flipped_under_garments`, `garment_turned`, the worst hem and the edge stretch are not yet at the
//! issue's bounds on every zoo case (the issue stays open; its note gives the table); for those this
//! file asserts the worst measured today plus a margin, so that a change that makes any case worse
//! fails here. Native only (plain `#[test]`): about a hundred transfers.

use crate::support::zoo;

use garment_solver::bvh::Bvh;
use garment_solver::import::read_mesh;
use garment_solver::job::Job;
use garment_solver::mesh::Mesh;
use garment_solver::transfer::run_transfer;
use glam::DVec3;
use serde_json::Value;

const BODY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_base.obj");
const SHIRT: &[u8] = include_bytes!("../../../public/assets/garments/shirt.obj");
const PANTS: &[u8] = include_bytes!("../../../public/assets/garments/pants.obj");
const COW_JOB: &str = include_str!("../../../public/presets/shirt-human-to-cow.job.json");

/// The regression gates (worst case measured on this build, rounded up; see the module notes) and
/// the issue's own bounds.
struct Bounds {
    flipped_under_garments: f64,
    garment_turned: f64,
    hem: f64,
    stretch_spread: f64,
}

/// The bounds, met on every case by the figures that are asserted as such.
const PENETRATION_RATE: f64 = 0.005;
const MAX_PENETRATION: f64 = 0.002;

fn mesh(name: &str, bytes: &[u8]) -> Mesh {
    read_mesh(name, bytes, &|_| None).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// One row: the case's name and its figures, worst over its garments.
#[derive(Debug, Clone)]
struct Row {
    name: String,
    flipped_under: f64,
    turned: f64,
    hem: f64,
    stretch: f64,
    stretch_spread: f64,
    penetration_rate: f64,
    max_penetration: f64,
    layers_crossed: f64,
    inside_inner: u64,
}

fn run(name: &str, job: &Value, source: &Mesh, target: &Mesh, garments: &[Mesh]) -> Row {
    let job = Job::parse(&job.to_string(), name).unwrap_or_else(|e| panic!("{name}: {e}"));
    let result = run_transfer(&job, source, target, garments, &|| 0.0, &mut |_| {}).unwrap_or_else(|e| panic!("{name}: {e}"));
    let report = &result.report;
    let metrics = report["metrics"].as_array().expect("metrics");
    let worst = |key: &str| metrics.iter().map(|m| m[key].as_f64().unwrap_or_else(|| panic!("{name}: {key} missing"))).fold(0.0, f64::max);
    let hem = metrics.iter().flat_map(|m| m["hem_planarity"].as_array().expect("hems").iter().map(|h| h.as_f64().expect("hem"))).fold(0.0, f64::max);
    let spread = metrics.iter().map(|m| m["edge_stretch"].as_f64().unwrap() / m["edge_stretch_median"].as_f64().unwrap()).fold(0.0, f64::max);
    Row {
        name: name.to_owned(),
        flipped_under: report["correspondence"]["flipped_under_garments"].as_f64().expect("flipped_under_garments"),
        turned: worst("garment_turned"),
        hem,
        stretch: worst("edge_stretch"),
        stretch_spread: spread,
        penetration_rate: worst("penetration_rate"),
        max_penetration: worst("max_penetration"),
        layers_crossed: worst("layers_crossed"),
        inside_inner: metrics.iter().map(|m| m["vertices_inside_inner_garments"].as_u64().unwrap_or(0)).sum(),
    }
}

/// Prints the table and checks every row; returns the failures, one line each.
fn check(rows: &[Row], bounds: &Bounds) -> Vec<String> {
    println!("{:<34} {:>8} {:>8} {:>6} {:>7} {:>7} {:>8} {:>9} {:>7}", "case", "flip_und", "turned", "hem", "stretch", "p95/med", "pen", "max_pen/D", "crossed");
    let mut failures = Vec::new();
    for r in rows {
        println!(
            "{:<34} {:>7.2}% {:>7.2}% {:>6.2} {:>7.2} {:>7.2} {:>7.2}% {:>9.5} {:>6.2}%",
            r.name,
            100.0 * r.flipped_under,
            100.0 * r.turned,
            r.hem,
            r.stretch,
            r.stretch_spread,
            100.0 * r.penetration_rate,
            r.max_penetration,
            100.0 * r.layers_crossed
        );
        let mut fail = |what: String| failures.push(format!("{}: {what}", r.name));
        if r.penetration_rate > PENETRATION_RATE {
            fail(format!("penetration_rate {:.4} > {PENETRATION_RATE}", r.penetration_rate));
        }
        if r.max_penetration > MAX_PENETRATION {
            fail(format!("max_penetration {:.5} D > {MAX_PENETRATION} D", r.max_penetration));
        }
        if r.layers_crossed > 0.0 || r.inside_inner > 0 {
            fail(format!("layers crossed: {:.2}% of the vertices over an inner garment end under it, {} inside it", 100.0 * r.layers_crossed, r.inside_inner));
        }
        if r.flipped_under > bounds.flipped_under_garments {
            fail(format!("flipped_under_garments {:.4} > {}", r.flipped_under, bounds.flipped_under_garments));
        }
        if r.turned > bounds.garment_turned {
            fail(format!("garment_turned {:.4} > {}", r.turned, bounds.garment_turned));
        }
        if r.hem > bounds.hem {
            fail(format!("worst hem {:.2} > {}", r.hem, bounds.hem));
        }
        if r.stretch_spread > bounds.stretch_spread {
            fail(format!("edge stretch p95/median {:.2} > {}", r.stretch_spread, bounds.stretch_spread));
        }
    }
    let share = |f: &dyn Fn(&Row) -> bool| rows.iter().filter(|r| f(r)).count();
    println!(
        "{} cases; within the issue's bounds: flipped_under_garments <= 1%: {}, garment_turned <= 1%: {}, worst hem <= 1.5: {}, p95/median <= 2: {}",
        rows.len(),
        share(&|r| r.flipped_under <= 0.01),
        share(&|r| r.turned <= 0.01),
        share(&|r| r.hem <= 1.5),
        share(&|r| r.stretch_spread <= 2.0)
    );
    failures
}

/// The demo human's job (shirt to the cow) as the zoo's template, its meshes given in memory.
fn human_job() -> Value {
    serde_json::from_str(COW_JOB).expect("the preset is JSON")
}

#[test]
fn every_zoo_character_takes_the_shirt() {
    let (source, shirt) = (mesh("makehuman_base.obj", BODY), mesh("shirt.obj", SHIRT));
    let template = human_job();
    let rows: Vec<Row> = zoo::cases()
        .iter()
        .map(|case| {
            let job = zoo::job_json(case, &template, None);
            run(&case.name, &job, &source, &case.mesh, std::slice::from_ref(&shirt))
        })
        .collect();
    assert!(rows.len() >= 20, "the zoo has {} cases", rows.len());
    let failures = check(&rows, &ZOO_BOUNDS);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn layered_shirt_and_trousers_stay_in_order_on_zoo_characters() {
    let (source, shirt, pants) = (mesh("makehuman_base.obj", BODY), mesh("shirt.obj", SHIRT), mesh("pants.obj", PANTS));
    let mut template = human_job();
    // inner first (SPEC section 2): the trousers, then the shirt over them
    template["garments"] = serde_json::json!([{ "uri": "pants.obj" }, { "uri": "shirt.obj" }]);
    let cases = zoo::cases();
    let picked: Vec<_> = cases.iter().filter(|c| ["dog_rest", "cow_walk", "lion_sit", "horse_rest"].contains(&c.name.as_str())).collect();
    assert_eq!(picked.len(), 4, "the layered cases are in the zoo");
    let rows: Vec<Row> =
        picked.iter().map(|case| run(&format!("{} (layered)", case.name), &zoo::job_json(case, &template, None), &source, &case.mesh, &[pants.clone(), shirt.clone()])).collect();
    let failures = check(&rows, &LAYERED_BOUNDS);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Moves every marker target of `job` on `target` by a random vector of length up to `fraction` of
/// the target's diagonal and snaps it back onto the surface (a deterministic generator per `seed`).
fn perturbed(job: &Value, target: &Mesh, fraction: f64, seed: u64) -> Value {
    let bvh = Bvh::new(target);
    let reach = fraction * target.diagonal();
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut job = job.clone();
    for m in job["markers"].as_array_mut().expect("markers") {
        let t = m["target"].as_array().expect("target").iter().map(|x| x.as_f64().expect("number")).collect::<Vec<_>>();
        let offset = loop {
            let d = DVec3::new(2.0 * uniform() - 1.0, 2.0 * uniform() - 1.0, 2.0 * uniform() - 1.0);
            if d.length_squared() <= 1.0 {
                break d * reach;
            }
        };
        let moved = bvh.closest_point(DVec3::new(t[0], t[1], t[2]) + offset).expect("a target with triangles").position;
        m["target"] = serde_json::json!([moved.x, moved.y, moved.z]);
    }
    job
}

#[test]
fn every_preset_with_its_markers_moved_by_up_to_two_percent() {
    let presets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../public/presets");
    let mut names: Vec<_> = std::fs::read_dir(&presets).expect("presets").filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.to_string_lossy().ends_with(".job.json")).collect();
    names.sort();
    assert!(names.len() >= 5, "{} presets", names.len());
    let mut rows = Vec::new();
    for path in &names {
        let text = std::fs::read_to_string(path).expect("preset");
        let job: Value = serde_json::from_str(&text).expect("preset JSON");
        let load = |uri: &Value| {
            let file = presets.join(uri.as_str().expect("uri"));
            let bytes = std::fs::read(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            mesh(&file.file_name().unwrap().to_string_lossy(), &bytes)
        };
        let (source, target) = (load(&job["source_body"]["uri"]), load(&job["target_body"]["uri"]));
        let garments: Vec<Mesh> = job["garments"].as_array().expect("garments").iter().map(|g| load(&g["uri"])).collect();
        let stem = path.file_name().unwrap().to_string_lossy().replace(".job.json", "");
        for seed in [1, 2] {
            rows.push(run(&format!("{stem} (seed {seed})"), &perturbed(&job, &target, 0.02, seed), &source, &target, &garments));
        }
    }
    let failures = check(&rows, &PRESET_BOUNDS);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// Regression gates: the worst case measured on this build (native, 19 Dec 2026), rounded up, where
// the bound is not met on every case; the issue's own bound where it is.
/// Zoo, the shirt alone (worst: flipped under 5.3% horse_grazing_open, turned 4.3% giraffe_grazing,
/// hem 3.25 cow_walk, p95/median 3.7 cow_grazing).
const ZOO_BOUNDS: Bounds = Bounds { flipped_under_garments: 0.06, garment_turned: 0.05, hem: 3.5, stretch_spread: 4.0 };
/// Zoo, trousers and shirt (worst: flipped under 4.1% and the shirt turned 11.8% on lion_sit, hem
/// 3.15 cow_walk, p95/median 3.1 horse_rest).
const LAYERED_BOUNDS: Bounds = Bounds { flipped_under_garments: 0.05, garment_turned: 0.13, hem: 3.5, stretch_spread: 3.5 };
/// Presets with moved markers (worst: flipped under 2.1% and turned 1.6% on the fox, seed 2); the
/// hems and the stretch's spread are within the 1.5 and 2 on every one.
const PRESET_BOUNDS: Bounds = Bounds { flipped_under_garments: 0.025, garment_turned: 0.02, hem: 1.5, stretch_spread: 2.0 };

/// The crease repair (`correspondence::crease_repair`, off by default) on two zoo cases where it finds
/// patches to keep: it keeps some, and the body comes out with fewer triangles flipped than without it.
#[test]
fn the_crease_repair_when_on_leaves_fewer_body_triangles_flipped() {
    let (source, shirt) = (mesh("makehuman_base.obj", BODY), mesh("shirt.obj", SHIRT));
    let template = human_job();
    let cases = zoo::cases();
    for name in ["dog_crouch", "cat_crouch_open"] {
        let case = cases.iter().find(|c| c.name == name).expect("the case is in the zoo");
        let figures = |rings: Value| {
            let mut job = zoo::job_json(case, &template, None);
            job["options"]["correspondence"]["crease_repair_rings"] = rings;
            let job = Job::parse(&job.to_string(), name).unwrap_or_else(|e| panic!("{name}: {e}"));
            let result = run_transfer(&job, &source, &case.mesh, std::slice::from_ref(&shirt), &|| 0.0, &mut |_| {}).unwrap_or_else(|e| panic!("{name}: {e}"));
            let report = result.report;
            (
                report["correspondence"]["flipped_triangles"].as_f64().expect("flipped"),
                report["solver"]["correspondence_folds"]["crease_repair"]["repaired"].as_u64().expect("repaired"),
            )
        };
        let (off, none) = figures(serde_json::json!([]));
        let (on, repaired) = figures(serde_json::json!([2, 4]));
        assert_eq!(none, 0, "{name}: off by default and when empty");
        assert!(repaired >= 1, "{name}: no patch kept");
        assert!(on < off, "{name}: {on} of the body flipped with the repair, {off} without");
    }
}

/// The untangling on the target's surface (`correspondence::surface_untangle`, off by default) on two
/// zoo cases: it leaves fewer of the body's triangles flipped than without it, fewer under the shirt,
/// and says so in the solver section; a bad setting is refused by name.
#[test]
fn the_surface_untangling_when_on_leaves_fewer_body_triangles_flipped() {
    let (source, shirt) = (mesh("makehuman_base.obj", BODY), mesh("shirt.obj", SHIRT));
    let template = human_job();
    let cases = zoo::cases();
    for name in ["dog_sit", "greyhound_rest"] {
        let case = cases.iter().find(|c| c.name == name).expect("the case is in the zoo");
        let figures = |rings: u64| {
            let mut job = zoo::job_json(case, &template, None);
            job["options"]["correspondence"]["surface_untangle_rings"] = rings.into();
            let job = Job::parse(&job.to_string(), name).unwrap_or_else(|e| panic!("{name}: {e}"));
            let result = run_transfer(&job, &source, &case.mesh, std::slice::from_ref(&shirt), &|| 0.0, &mut |_| {}).unwrap_or_else(|e| panic!("{name}: {e}"));
            let report = result.report;
            let pass = &report["solver"]["correspondence_folds"]["surface_untangling"];
            (
                report["correspondence"]["flipped_triangles"].as_f64().expect("flipped"),
                report["correspondence"]["flipped_under_garments"].as_f64().expect("flipped under"),
                pass["flipped_before"].as_u64().expect("before"),
                pass["flipped_after"].as_u64().expect("after"),
            )
        };
        let (off, off_under, none_before, _) = figures(0);
        let (on, on_under, before, after) = figures(2);
        println!("{name}: flipped {off:.4} -> {on:.4}, under the shirt {off_under:.4} -> {on_under:.4}, pass {before} -> {after}");
        assert_eq!(none_before, 0, "{name}: off by default, nothing counted");
        assert!(after < before, "{name}: the pass kept nothing ({before} -> {after})");
        assert!(on < off && on_under < off_under, "{name}: {on} of the body flipped ({on_under} under the shirt) with the pass, {off} ({off_under}) without");
    }
    let mut job = human_job();
    job["options"] = serde_json::json!({ "correspondence": { "surface_untangle_max_slide": -1.0 } });
    let error = Job::parse(&job.to_string(), "bad").expect_err("a negative slide bound is refused").to_string();
    assert!(error.contains("options.correspondence.surface_untangle_max_slide"), "{error}");
}
