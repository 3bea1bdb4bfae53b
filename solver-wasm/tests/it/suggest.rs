//! Suggested markers and loops (issue 17), measured.
//!
//! - `zoo_marker_error`: every case of the procedural zoo (`support/zoo.rs`, landmarks known by
//!   construction under the presets' marker names), moved by a seeded random similarity (any
//!   orientation, a scale from 1/100 to 100, any position), gets the 28 + 2 markers of the human
//!   template suggested; the test prints per case the median and worst error in % of the diagonal D
//!   and asserts the bounds (median <= 2% D, worst <= 6% D) where they are met today
//!   (`MEDIAN_ASSERTED`, `WORST_ASSERTED`); the others are printed, the reasons in the note there.
//!
//!     cargo test --profile test-fast --features bench --test it -- suggest --nocapture

use crate::support::zoo;

use garment_solver::import::read_mesh;
use garment_solver::job::Job;
use garment_solver::mesh::Mesh;
use garment_solver::suggest::{suggest, TemplateLoop, TemplateMarker};
use glam::{DQuat, DVec3};

const BODY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_base.obj");
const FOX_JOB: &str = include_str!("../../../public/presets/shirt-human-to-fox.job.json");

fn mesh(name: &str, bytes: &[u8]) -> Mesh {
    read_mesh(name, bytes, &|_| None).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The template: the fox preset's 30 named markers (the cow's 28 and 'side l/r') and its 4 loops.
fn template() -> (Vec<TemplateMarker>, Vec<TemplateLoop>) {
    let job = Job::parse(FOX_JOB, "fox preset").expect("the preset parses");
    let markers = job.markers.iter().map(|m| TemplateMarker { name: m.name.clone().expect("named"), source: DVec3::from_array(m.source) }).collect();
    let loops = job.loops.iter().map(|l| TemplateLoop { name: l.name.clone(), source: l.source.iter().map(|&p| DVec3::from_array(p)).collect() }).collect();
    (markers, loops)
}

/// splitmix64, seeded: the same similarities on every run.
fn random(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

/// Where the bounds are asserted today. Median <= 2% D: on every standing case (`rest`, in
/// every unit and orientation). Worst <= 6% D: only where met (the lion at rest). Left out, with the
/// reason, measured by this test (run with --nocapture):
/// - the worst marker of the standing cases is a head marker (nape, head top, chin: 8-19% D): the
///   skull is found where the section profile from the nose stops widening, and on the zoo's snouts
///   (tapered capsules) that happens in the snout, not at the skull; or a hind knee/hip (3-5% D);
/// - walking and head-turned poses but the dachshund and the cow walking (median 0.9% and 1.85% D,
///   asserted; the horse walking 2.06%, its head and stance right since the head is judged at two
///   radii and a stance's feet must stand off the plane alike: 34.9% before; the dog walking 2.04%,
///   worst 4.91%, since a stance is looked for across each candidate plane: 29.8% before, when its
///   front-back half-symmetry won): on the walking greyhound and pig and the dog with its head turned
///   no stance is found (a foot is not among the tips, or the plane leans), so the body is read as a
///   biped (median 20-36% D) or refused;
/// - sitting, crouching, grazing: the stations are taken along the level axis, not along the tilted
///   spine (median 2-5% D); a crouching greyhound's head is taken for a foot.
const MEDIAN_ASSERTED: &[&str] = &["_rest_", "dachshund_walk_", "cow_walk_"];
const WORST_ASSERTED: &[&str] = &["lion_rest_"];

#[test]
fn zoo_marker_error() {
    let source = mesh("makehuman_base.obj", BODY);
    let (markers, loops) = template();
    let mut state = 17u64;
    let mut failures = Vec::new();
    println!("{:<34} {:>6} {:>6}  {:>5} {:>9} (source and target)  worst marker; low-confidence", "case", "median", "worst", "sym", "time");
    for case in zoo::cases() {
        let axis = DVec3::new(random(&mut state) - 0.5, random(&mut state) - 0.5, random(&mut state) - 0.5).normalize();
        let rotation = DQuat::from_axis_angle(axis, std::f64::consts::TAU * random(&mut state));
        let scale = 10f64.powf(4.0 * random(&mut state) - 2.0);
        let shift = DVec3::new(random(&mut state), random(&mut state), random(&mut state)) * 200.0 - DVec3::splat(100.0);
        let case = zoo::transformed(&case, rotation, scale, shift * scale, "random");
        let d = case.mesh.diagonal();
        let started = std::time::Instant::now();
        let found = match suggest(&source, &case.mesh, &markers, &loops) {
            Ok(s) => s,
            Err(e) => {
                println!("{:<34} failed: {e}", case.name);
                if MEDIAN_ASSERTED.iter().any(|n| case.name.contains(n)) {
                    failures.push(format!("{}: {e}", case.name));
                }
                continue;
            }
        };
        let mut errors: Vec<(f64, String)> =
            found.markers.iter().filter_map(|m| case.landmark(&m.name).map(|truth| (100.0 * truth.distance(m.points[0]) / d, m.name.clone()))).collect();
        errors.sort_by(|a, b| a.0.total_cmp(&b.0));
        let median = errors[errors.len() / 2].0;
        let (worst, worst_name) = errors.last().cloned().expect("markers");
        let low: Vec<&str> = found.markers.iter().filter(|m| m.low()).map(|m| m.name.as_str()).collect();
        let ms = started.elapsed().as_secs_f64() * 1e3;
        println!(
            "{:<34} {median:>5.2}% {worst:>5.2}%  {:>5.3} {ms:>6.0} ms ({} tris)  {worst_name}; {}",
            case.name,
            found.target_frame.symmetry_error,
            case.mesh.triangle_count(),
            low.join(", ")
        );
        let median_checked = MEDIAN_ASSERTED.iter().any(|n| case.name.contains(n));
        let worst_checked = WORST_ASSERTED.iter().any(|n| case.name.contains(n));
        if (median_checked && median > 2.0) || (worst_checked && worst > 6.0) {
            failures.push(format!("{}: median {median:.2}% D, worst {worst:.2}% D ({worst_name})", case.name));
        }
    }
    assert!(failures.is_empty(), "cases over the bounds (median <= 2% D, worst <= 6% D):\n{}", failures.join("\n"));
}

const COW_JOB: &str = include_str!("../../../public/presets/shirt-human-to-cow.job.json");
const COW: &[u8] = include_bytes!("../../../public/assets/quadrupeds/spot/spot.obj");
const FOX: &[u8] = include_bytes!("../../../public/assets/quadrupeds/fox/Fox.glb");
const SHIRT: &[u8] = include_bytes!("../../../public/assets/garments/shirt.obj");

/// SPEC section 5's figures of one transfer: flipped under garments, garment_turned, worst hem,
/// max penetration over D.
fn figures(job: &Job, source: &Mesh, target: &Mesh, shirt: &Mesh) -> (f64, f64, f64, f64) {
    let result = garment_solver::transfer::run_transfer(job, source, target, std::slice::from_ref(shirt), &|| 0.0, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    let r = &result.report;
    let m = &r["metrics"][0];
    let hem = m["hem_planarity"].as_array().expect("hems").iter().filter_map(|h| h.as_f64()).fold(0.0, f64::max);
    (
        r["correspondence"]["flipped_under_garments"].as_f64().expect("flipped_under_garments"),
        m["garment_turned"].as_f64().expect("garment_turned"),
        hem,
        m["max_penetration"].as_f64().expect("max_penetration") / target.diagonal(),
    )
}

/// The suggested markers and loops through the whole transfer on the shipped cow and fox, beside the
/// presets' hand-placed ones (printed; the transfer must run; the issue-16 bounds are not asserted
/// here: the hand-placed presets do not meet them either).
#[test]
fn shipped_targets_transfer() {
    let source = mesh("makehuman_base.obj", BODY);
    let shirt = mesh("shirt.obj", SHIRT);
    println!("{:<22} {:>9} {:>8} {:>6} {:>9}  low-confidence", "case", "flip_und", "turned", "hem", "max_pen/D");
    for (name, text, target) in [("cow", COW_JOB, mesh("spot.obj", COW)), ("fox", FOX_JOB, mesh("Fox.glb", FOX))] {
        let preset = Job::parse(text, name).expect("the preset parses");
        let mut stripped = preset.clone();
        for m in &mut stripped.markers {
            m.target = None;
        }
        for l in &mut stripped.loops {
            l.target.clear();
        }
        let completed = garment_solver::suggest::complete_job(&mut stripped, &source, &target).unwrap_or_else(|e| panic!("{name}: {e}"));
        let low: Vec<String> = completed.markers.iter().chain(&completed.loops).filter(|(_, s)| s.low()).map(|(_, s)| s.name.clone()).collect();
        for (label, job) in [("hand-placed", &preset), ("suggested", &stripped)] {
            let (flipped, turned, hem, pen) = figures(job, &source, &target, &shirt);
            println!(
                "{:<22} {:>8.2}% {:>7.2}% {hem:>6.2} {pen:>9.5}  {}",
                format!("{name} {label}"),
                100.0 * flipped,
                100.0 * turned,
                if label == "suggested" { low.join(", ") } else { String::new() }
            );
        }
    }
}
