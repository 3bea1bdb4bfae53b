//! The correspondence is computed once per (source body, target body, markers, options, backend) in
//! a `TransferSession`: a second job on the same pair reuses it and gives the same deformed body; a
//! moved marker computes anew; two sessions on one thread each keep their own (issue 19: no
//! thread-local solver state).

use garment_solver::import::read_mesh;
use garment_solver::job::Job;
use garment_solver::mesh::Mesh;
use garment_solver::transfer::{job_context, TransferResult, TransferSession};
use wasm_bindgen_test::wasm_bindgen_test;

const PRESET: &str = include_str!("../../../public/presets/shirt-and-pants-human-to-female.job.json");
const BODY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_proxy741.obj");
const SHIRT: &[u8] = include_bytes!("../../../public/assets/garments/shirt.obj");
const PANTS: &[u8] = include_bytes!("../../../public/assets/garments/pants.obj");

fn load(name: &str, bytes: &[u8]) -> Mesh {
    read_mesh(name, bytes, &|_| None).unwrap_or_else(|e| panic!("{e}"))
}

fn run(session: &mut TransferSession, job: &Job, body: &Mesh, garment: &Mesh) -> TransferResult {
    let mut job = job.clone();
    job.garments.truncate(1);
    job.texture_weights.clear();
    session.run(&job, body, body, std::slice::from_ref(garment), &job_context(&job, body), &|| 0.0, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"))
}

fn cached(result: &TransferResult) -> bool {
    result.report["correspondence"]["cached"].as_bool().unwrap_or_else(|| panic!("no cached flag: {}", result.report["correspondence"]))
}

/// The preset's job for the proxy body onto itself, markers and loops where they are.
fn identity_job() -> Job {
    let mut job = Job::parse(PRESET, "preset").unwrap_or_else(|e| panic!("{e}"));
    for m in &mut job.markers {
        m.target = Some(m.source);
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
    let mut session = TransferSession::new();
    let first = run(&mut session, &job, &body, &load("shirt.obj", SHIRT));
    let second = run(&mut session, &job, &body, &load("pants.obj", PANTS));
    assert!(!cached(&first) && cached(&second));
    assert_eq!(first.deformed_body, second.deformed_body);

    let mut moved = job.clone();
    moved.markers[0].target.as_mut().expect("a target")[1] += 0.05;
    let third = run(&mut session, &moved, &body, &load("pants.obj", PANTS));
    assert!(!cached(&third), "a moved marker computes anew");
    assert_ne!(third.deformed_body, second.deformed_body);
}

#[wasm_bindgen_test(unsupported = test)]
fn two_sessions_on_one_thread_each_keep_their_own_correspondence() {
    let job = identity_job();
    let mut moved = job.clone();
    moved.markers[0].target.as_mut().expect("a target")[1] += 0.05;
    let body = load("makehuman_proxy741.obj", BODY);
    let shirt = load("shirt.obj", SHIRT);
    let (mut a, mut b) = (TransferSession::new(), TransferSession::new());
    let a1 = run(&mut a, &job, &body, &shirt);
    // b has its own cache: the same job is not a hit there, and its other job does not evict a's
    let b1 = run(&mut b, &job, &body, &shirt);
    let b2 = run(&mut b, &moved, &body, &shirt);
    let a2 = run(&mut a, &job, &body, &shirt);
    assert!(!cached(&a1) && !cached(&b1) && !cached(&b2), "fresh sessions solve");
    assert!(cached(&a2), "a's correspondence survived b's other job on the same thread");
    assert_eq!(a2.deformed_body, a1.deformed_body);
    assert_eq!(b1.deformed_body, a1.deformed_body, "the same job gives the same body in either session");
    assert_ne!(b2.deformed_body, a1.deformed_body);
}

#[wasm_bindgen_test(unsupported = test)]
fn forgetting_the_cache_solves_again_and_the_report_gives_every_residual() {
    let job = identity_job();
    let body = load("makehuman_proxy741.obj", BODY);
    let shirt = load("shirt.obj", SHIRT);
    let mut session = TransferSession::new();
    let first = run(&mut session, &job, &body, &shirt);
    session.forget_correspondence();
    let again = run(&mut session, &job, &body, &shirt);
    assert!(!cached(&again), "forgotten: solved again");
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
