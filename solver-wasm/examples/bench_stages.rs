//! Native stage benchmarks (`npm run bench`): `cargo run --release --features bench --example bench_stages [-- --runs N]`.
//! Prints the scale stage's medians as JSON.

use std::time::Instant;

use garment_solver::bench_stages::scale_stage_benchmark;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let runs = args.iter().position(|a| a == "--runs").and_then(|k| args.get(k + 1)).and_then(|n| n.parse().ok()).unwrap_or(5);
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let body = std::fs::read(format!("{root}/public/assets/human/makehuman_base.obj")).unwrap_or_else(|e| {
        eprintln!("cannot read the body: {e}");
        std::process::exit(1);
    });
    let preset = std::fs::read_to_string(format!("{root}/public/presets/shirt-human-to-cow.job.json")).unwrap_or_else(|e| {
        eprintln!("cannot read the preset: {e}");
        std::process::exit(1);
    });
    let start = Instant::now();
    let now_ms = || start.elapsed().as_secs_f64() * 1e3;
    match scale_stage_benchmark(&body, &preset, runs, &now_ms) {
        Ok(t) => println!("{}", serde_json::to_string(&t).unwrap_or_default()),
        Err(e) => {
            eprintln!("scale benchmark: {e}");
            std::process::exit(1);
        }
    }
}
