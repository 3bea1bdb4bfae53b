//! The correspondence is computed once per (source body, target body, markers, options): a second
//! job on the same pair reuses it and gives the same deformed body; a moved marker computes anew.

use garment_solver::import::read_mesh;
use garment_solver::job::Job;
use garment_solver::mesh::Mesh;
use garment_solver::transfer::{run_transfer, TransferResult};
use wasm_bindgen_test::wasm_bindgen_test;

const PRESET: &str = include_str!("../../public/presets/shirt-and-pants-human-to-female.job.json");
const BODY: &[u8] = include_bytes!("../../public/assets/human/makehuman_proxy741.obj");
const SHIRT: &[u8] = include_bytes!("../../public/assets/garments/shirt.obj");
const PANTS: &[u8] = include_bytes!("../../public/assets/garments/pants.obj");

fn load(name: &str, bytes: &[u8]) -> Mesh {
    read_mesh(name, bytes, &|_| None).unwrap_or_else(|e| panic!("{e}"))
}

fn run(job: &Job, body: &Mesh, garment: &Mesh) -> TransferResult {
    let mut job = job.clone();
    job.garments.truncate(1);
    job.texture_weights.clear();
    run_transfer(&job, body, body, std::slice::from_ref(garment), &|| 0.0, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"))
}

/// The preset's job for the proxy body onto itself, markers and loops where they are.
fn identity_job() -> Job {
    let mut job = Job::parse(PRESET, "preset").unwrap_or_else(|e| panic!("{e}"));
    for m in &mut job.markers {
        m.target = m.source;
    }
    for l in &mut job.loops {
        l.target = l.source.clone();
    }
    job
}

#[wasm_bindgen_test(unsupported = test)]
fn a_second_garment_on_the_same_pair_reuses_the_correspondence() {
    let job = identity_job();
    let body = load("makehuman_proxy741.obj", BODY);
    let first = run(&job, &body, &load("shirt.obj", SHIRT));
    let second = run(&job, &body, &load("pants.obj", PANTS));
    assert_eq!(first.report["correspondence"]["cached"], false, "{}", first.report["correspondence"]);
    assert_eq!(second.report["correspondence"]["cached"], true, "{}", second.report["correspondence"]);
    assert_eq!(first.deformed_body, second.deformed_body);

    let mut moved = job.clone();
    moved.markers[0].target[1] += 0.05;
    let third = run(&moved, &body, &load("pants.obj", PANTS));
    assert_eq!(third.report["correspondence"]["cached"], false, "a moved marker computes anew");
    assert_ne!(third.deformed_body, second.deformed_body);
}

#[wasm_bindgen_test(unsupported = test)]
fn forgetting_the_cache_solves_again_and_the_report_gives_every_residual() {
    let mut job = identity_job();
    // a marker moved, so that this test's first run is not a cache hit left by the test beside it
    job.markers[1].target[0] += 0.03;
    let body = load("makehuman_proxy741.obj", BODY);
    let shirt = load("shirt.obj", SHIRT);
    let first = run(&job, &body, &shirt);
    garment_solver::correspondence::forget_cached_correspondence();
    let again = run(&job, &body, &shirt);
    assert_eq!(again.report["correspondence"]["cached"], false, "forgotten: solved again");
    assert_eq!(first.deformed_body, again.deformed_body, "the same solve gives the same body");

    let residuals = &again.report["solver"]["residuals"];
    let listed: Vec<f64> = ["correspondence", "shape_transfer_0", "fitting_0"]
        .iter()
        .flat_map(|k| match &residuals[*k] {
            serde_json::Value::Array(a) => a.iter().map(|v| v.as_f64().unwrap_or(f64::NAN)).collect::<Vec<_>>(),
            v => vec![v.as_f64().unwrap_or(f64::NAN)],
        })
        .collect();
    assert_eq!(listed.len(), 2 + again.report["solver"]["iterations"]["fitting_0"].as_array().map_or(0, Vec::len), "{residuals}");
    assert!(listed.iter().all(|r| r.is_finite() && *r < 1e-8), "{residuals}");
    // the texture stage's figure is its last iteration's change, as its own section reports it
    assert!(residuals["texture_0"].as_f64().is_some_and(f64::is_finite), "{residuals}");
    assert_eq!(residuals["texture_0"], again.report["metrics"][0]["texture_solve"]["final_change"]);
}
