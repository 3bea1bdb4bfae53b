//! The job file parser and the scale stage on the shipped human-to-cow preset.

use garment_solver::import::read_mesh;
use garment_solver::job::Job;
use garment_solver::scale_field::ScaleEnergy;
use garment_solver::scale_stage::{scale_solver, scale_stage, PreparedBody};
use wasm_bindgen_test::wasm_bindgen_test;

const PRESET: &str = include_str!("../../../public/presets/shirt-human-to-cow.job.json");
const BODY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_base.obj");
const COW: &[u8] = include_bytes!("../../../public/assets/quadrupeds/spot/spot.obj");

fn parse_error(text: &str) -> String {
    match Job::parse(text, "bad.job.json") {
        Ok(_) => panic!("should be refused: {text}"),
        Err(e) => e.to_string(),
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn preset_parses_with_enough_markers_and_loops() {
    let job = Job::parse(PRESET, "shirt-human-to-cow.job.json").unwrap_or_else(|e| panic!("{e}"));
    assert!(job.markers.len() >= 20 && job.loops.len() >= 3);
    assert_eq!(job.garments.len(), 1);
}

#[wasm_bindgen_test(unsupported = test)]
fn bad_jobs_name_what_is_wrong() {
    let minimal = r#"{"version":1,"source_body":{"uri":"a.obj"},"garments":[{"uri":"g.obj"}],"target_body":{"uri":"b.obj"}"#;
    assert!(Job::parse(&format!("{minimal}}}"), "ok.job.json").is_ok());
    let message = parse_error(&format!("{minimal},\"colour\":1}}"));
    assert!(message.contains("bad.job.json") && message.contains("unknown field `colour`"), "{message}");
    let message = parse_error(&format!("{minimal},\"options\":{{\"scale_enrgy\":\"paper\"}}}}"));
    assert!(message.contains("unknown field `scale_enrgy`"), "{message}");
    let message = parse_error(&format!("{}}}", minimal.replace("\"version\":1", "\"version\":\"one\"")));
    assert!(message.contains("invalid type"), "{message}");
    let message = parse_error(&format!("{}}}", minimal.replace("\"version\":1", "\"version\":2")));
    assert!(message.contains("version 2"), "{message}");
    let message = parse_error("{ not json");
    assert!(message.contains("not valid JSON"), "{message}");
    let message = parse_error(&format!("{minimal},\"loops\":[{{\"name\":\"waist\",\"source\":[],\"target\":[[0,0,0]]}}]}}"));
    assert!(message.contains("'waist'") && message.contains("no source points"), "{message}");
    let message = parse_error(&format!("{minimal},\"texture_weights\":[{{\"garment\":0,\"center\":[0,0,0],\"radius\":-1,\"weight\":2}}]}}"));
    assert!(message.contains("positive radius"), "{message}");
    let message = parse_error(&format!("{minimal},\"texture_weights\":[{{\"garment\":3,\"center\":[0,0,0],\"radius\":1,\"weight\":2}}]}}"));
    assert!(message.contains("garment 3"), "{message}");
    for (option, needle) in [
        ("\"match_normal_cosine\":1.5", "options.correspondence.match_normal_cosine is 1.5"),
        ("\"closest_point_weights\":[1,-10]", "options.correspondence.closest_point_weights has -10"),
        ("\"smoothness_weight\":0", "options.correspondence.smoothness_weight is 0"),
        ("\"reverse_weight\":-0.5", "options.correspondence.reverse_weight is -0.5"),
        ("\"max_match_distance\":0", "options.correspondence.max_match_distance is 0"),
    ] {
        let message = parse_error(&format!("{minimal},\"options\":{{\"correspondence\":{{{option}}}}}}}"));
        assert!(message.contains("bad.job.json") && message.contains(needle), "{option}: {message}");
    }
    assert!(Job::parse(&format!("{minimal},\"options\":{{\"correspondence\":{{\"match_normal_cosine\":0}}}}}}"), "ok.job.json").is_ok());
}

#[wasm_bindgen_test(unsupported = test)]
fn scale_stage_on_the_cow_preset_stays_within_the_ratios() {
    let job = Job::parse(PRESET, "preset").unwrap_or_else(|e| panic!("{e}"));
    let body = read_mesh("makehuman_base.obj", BODY, &|_| None).unwrap_or_else(|e| panic!("{e}"));
    let cow = read_mesh("spot.obj", COW, &|_| None).unwrap_or_else(|e| panic!("{e}"));
    let (source, target) = (PreparedBody::new(&body), PreparedBody::new(&cow));
    let mut solver = scale_solver(&body, ScaleEnergy::Harmonic).unwrap_or_else(|e| panic!("{e}"));
    let stage = scale_stage(&source, &target, &job.loops, &mut solver).unwrap_or_else(|e| panic!("{e}"));
    let ratios: Vec<f64> = stage.loops.iter().map(|l| l.ratio).collect();
    for l in &stage.loops {
        println!("loop {}: source {:.3} dm, target {:.3}, ratio {:.4}", l.name, l.source_length, l.target_length, l.ratio);
        // a human girth in decimetres: the neck about 3, the torso 7 to 10
        assert!(l.source_length > 2.0 && l.source_length < 40.0, "a human girth in decimetres: {}", l.source_length);
        assert!(l.ratio > 0.02 && l.ratio < 1.0, "the cow is about a tenth of the human's units: {}", l.ratio);
    }
    let (lo, hi) = ratios.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    println!("scale field: {:.4} .. {:.4} (mean {:.4})", stage.field.min, stage.field.max, stage.field.mean);
    assert!(stage.field.min >= lo * 0.98 && stage.field.max <= hi * 1.02);
}
