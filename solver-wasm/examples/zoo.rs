//! Writes the procedural quadruped zoo (issue 16, tests/it/support/zoo.rs) to a folder: `<case>.obj` and
//! `<case>.job.json` per case. Each job is the preset shirt-human-to-cow with the target body, the
//! marker targets and the loop targets of the case; its source body and garment are the repo's, named
//! by absolute path, so the jobs run from anywhere:
//!
//!     cargo run --release --example zoo -- /tmp/zoo [--only cow_rest,dog_sit] [--perturb 0.01 --seed 7]
//!     cargo run --release --example run_job -- /tmp/zoo/cow_rest.job.json /tmp/zoo-out/cow_rest
//!     node bin/garment-transfer.mjs transfer /tmp/zoo/cow_rest.job.json --out x.glb
//!
//! `--perturb F` moves each marker target by up to F of the diagonal (seeded by `--seed`, default 1),
//! snapped back onto the surface.

#[path = "../tests/it/support/zoo.rs"]
mod zoo;

use std::path::{Path, PathBuf};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = || -> ! {
        eprintln!("usage: zoo OUT_DIR [--only NAME,...] [--perturb FRACTION] [--seed N]");
        std::process::exit(2)
    };
    let mut out: Option<PathBuf> = None;
    let mut only: Option<Vec<String>> = None;
    let (mut perturb, mut seed) = (None, 1u64);
    let mut i = 0;
    while i < args.len() {
        let value = |i: usize| args.get(i + 1).cloned().unwrap_or_else(|| usage());
        match args[i].as_str() {
            "--only" => {
                only = Some(value(i).split(',').map(str::to_string).collect());
                i += 1;
            }
            "--perturb" => {
                perturb = Some(value(i).parse::<f64>().unwrap_or_else(|_| usage()));
                i += 1;
            }
            "--seed" => {
                seed = value(i).parse().unwrap_or_else(|_| usage());
                i += 1;
            }
            a if a.starts_with("--") || out.is_some() => usage(),
            a => out = Some(PathBuf::from(a)),
        }
        i += 1;
    }
    let out = out.unwrap_or_else(|| usage());
    std::fs::create_dir_all(&out).unwrap_or_else(|e| panic!("{}: {e}", out.display()));

    // the preset, with its source body and garment uris made absolute
    let presets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../public/presets");
    let preset = presets.join("shirt-human-to-cow.job.json");
    let text = std::fs::read_to_string(&preset).unwrap_or_else(|e| panic!("{}: {e}", preset.display()));
    let mut human: serde_json::Value = serde_json::from_str(&text).expect("the preset is JSON");
    let absolute = |uri: &serde_json::Value| {
        let path = presets.join(uri.as_str().expect("a uri"));
        let path = path.canonicalize().unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        serde_json::Value::String(path.to_string_lossy().into_owned())
    };
    human["source_body"]["uri"] = absolute(&human["source_body"]["uri"]);
    for g in human["garments"].as_array_mut().expect("garments") {
        g["uri"] = absolute(&g["uri"]);
    }

    let clock = std::time::Instant::now();
    let cases = zoo::cases();
    let built = clock.elapsed().as_secs_f64();
    println!("{:<32} {:>6} {:>6} {:>9} {:>9}", "case", "verts", "tris", "diagonal", "snap/D");
    let mut written = 0;
    for case in &cases {
        if only.as_ref().is_some_and(|names| !names.contains(&case.name)) {
            continue;
        }
        let job = zoo::job_json(case, &human, perturb.map(|f| (f, seed)));
        let obj = out.join(format!("{}.obj", case.name));
        std::fs::write(&obj, zoo::obj_text(&case.mesh)).unwrap_or_else(|e| panic!("{}: {e}", obj.display()));
        let job_path = out.join(format!("{}.job.json", case.name));
        std::fs::write(&job_path, serde_json::to_string_pretty(&job).expect("json") + "\n").unwrap_or_else(|e| panic!("{}: {e}", job_path.display()));
        println!("{:<32} {:>6} {:>6} {:>9.4} {:>9.2e}", case.name, case.mesh.vertex_count(), case.mesh.triangle_count(), case.mesh.diagonal(), case.snap_distance);
        written += 1;
    }
    println!("{written} cases written to {} ({} built in {built:.2} s)", out.display(), cases.len());
}
