//! Native benchmark of the sparse solvers on the six systems (`npm run bench`):
//! `cargo run --release --features bench --example bench [-- --runs N]`. Prints a table, then the report as JSON.

use std::time::Instant;

use garment_solver::bench_systems::{format_table, run_benchmark_suite, BenchOptions};

fn main() {
    let mut options = BenchOptions::default();
    let args: Vec<String> = std::env::args().collect();
    if let Some(k) = args.iter().position(|a| a == "--runs") {
        match args.get(k + 1).and_then(|n| n.parse().ok()) {
            Some(runs) => options.runs = runs,
            None => {
                eprintln!("--runs needs a number");
                std::process::exit(2);
            }
        }
    }
    let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/../public/assets");
    let read = |path: &str| {
        std::fs::read(format!("{assets}/{path}")).unwrap_or_else(|e| {
            eprintln!("cannot read {assets}/{path}: {e}");
            std::process::exit(1);
        })
    };
    let body = read("human/makehuman_base.obj");
    let shirt = read("garments/shirt.obj");
    let start = Instant::now();
    let now_ms = || start.elapsed().as_secs_f64() * 1e3;
    match run_benchmark_suite(&body, &shirt, &options, &now_ms) {
        Ok(report) => {
            println!("{}", format_table(&report));
            match serde_json::to_string_pretty(&report) {
                Ok(json) => println!("{json}"),
                Err(e) => eprintln!("cannot serialise the report: {e}"),
            }
        }
        Err(e) => {
            eprintln!("benchmark systems could not be built: {e}");
            std::process::exit(1);
        }
    }
}
