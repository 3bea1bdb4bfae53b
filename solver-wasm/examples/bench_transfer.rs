//! Native transfer benchmark (`npm run bench`): `cargo run --release --example bench_transfer [-- --runs N]`.
//! Runs the shirt-to-cow preset N times (the correspondence cache emptied before each run, so every
//! run solves it) and prints, as JSON, each run's stage timings, the correspondence's phases, the
//! solver's iterations and residuals and the correspondence figures.

use std::path::Path;
use std::time::Instant;

use garment_solver::import::read_mesh;
use garment_solver::job::Job;
use garment_solver::mesh::Mesh;
use garment_solver::transfer::run_transfer;
use serde_json::json;

fn fail(what: &str) -> ! {
    eprintln!("bench_transfer: {what}");
    std::process::exit(1);
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let runs = args.iter().position(|a| a == "--runs").and_then(|k| args.get(k + 1)).and_then(|n| n.parse().ok()).unwrap_or(5);
    let presets = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../public/presets"));
    let text = std::fs::read_to_string(presets.join("shirt-human-to-cow.job.json")).unwrap_or_else(|e| fail(&format!("the preset: {e}")));
    let job = Job::parse(&text, "shirt-human-to-cow.job.json").unwrap_or_else(|e| fail(&e.to_string()));
    let load = |uri: &str| -> Mesh {
        let path = presets.join(uri);
        let bytes = std::fs::read(&path).unwrap_or_else(|e| fail(&format!("{}: {e}", path.display())));
        let folder = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        read_mesh(uri, &bytes, &|name: &str| std::fs::read(folder.join(name)).ok()).unwrap_or_else(|e| fail(&e.to_string()))
    };
    let (source, target) = (load(&job.source_body.uri), load(&job.target_body.uri));
    let garments: Vec<Mesh> = job.garments.iter().map(|g| load(&g.uri)).collect();
    let start = Instant::now();
    let now_ms = || start.elapsed().as_secs_f64() * 1e3;
    let reports: Vec<serde_json::Value> = (0..runs)
        .map(|_| {
            let result = run_transfer(&job, &source, &target, &garments, &now_ms, &mut |_| {}).unwrap_or_else(|e| fail(&e.to_string()));
            let r = result.report;
            json!({
                "timings_ms": r["timings_ms"],
                "correspondence": r["correspondence"],
                "solver": {
                    "correspondence_phases_ms": r["solver"]["correspondence_phases_ms"],
                    "iterations": r["solver"]["iterations"],
                    "residuals": r["solver"]["residuals"],
                    "correspondence_steps": r["solver"]["correspondence_steps"],
                },
            })
        })
        .collect();
    println!("{}", serde_json::Value::Array(reports));
}
