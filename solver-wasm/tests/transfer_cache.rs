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

#[wasm_bindgen_test(unsupported = test)]
fn a_second_garment_on_the_same_pair_reuses_the_correspondence() {
    let mut job = Job::parse(PRESET, "preset").unwrap_or_else(|e| panic!("{e}"));
    // the proxy body onto itself, markers where they are
    for m in &mut job.markers {
        m.target = m.source;
    }
    for l in &mut job.loops {
        l.target = l.source.clone();
    }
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
