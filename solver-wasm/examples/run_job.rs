//! Development runner: a job file natively through the same pipeline as `garment-transfer transfer`
//! (`pipeline::run_job_file`), printing the report's correspondence and garment figures and writing
//! the result `.glb`, the deformed body and the garments as OBJ into OUT_DIR (for looking at while
//! tuning).
//!
//!     cargo run --release --example run_job -- public/presets/shirt-human-to-cow.job.json /tmp/out
use garment_solver::pipeline::{run_job_file, JobMeshes};
use garment_solver::transfer::TransferSession;
use glam::DVec3;
use std::path::Path;

fn write_obj(path: &Path, positions: &[DVec3], triangles: &[[u32; 3]]) {
    let mut obj = String::new();
    for p in positions {
        obj.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
    }
    for t in triangles {
        obj.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    std::fs::write(path, obj).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: run_job JOB.json OUT_DIR");
        std::process::exit(2);
    }
    let job_path = Path::new(&args[1]);
    let out = Path::new(&args[2]);
    std::fs::create_dir_all(out).expect("out dir");
    let folder = job_path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let text = std::fs::read_to_string(job_path).expect("job");
    // the files a job names, relative to it (pipeline::Fetch): missing, or unreadable with why
    let fetch = |uri: &str| -> Result<Option<Vec<u8>>, String> {
        match std::fs::read(folder.join(uri)) {
            Ok(bytes) => Ok(Some(bytes)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(e.to_string()),
        }
    };
    let clock = std::time::Instant::now();
    let now = || clock.elapsed().as_secs_f64() * 1e3;
    let mut session = TransferSession::new();
    let output = run_job_file(&mut session, &text, &args[1], &fetch, false, &now, &mut |line| eprintln!("{line}")).unwrap_or_else(|e| panic!("{e}"));
    let (job, result) = (&output.job, &output.result);
    let JobMeshes { source, target, garments } = &output.meshes;
    std::fs::write(out.join("result.glb"), &output.glb).expect("glb");
    let report = &output.report;
    println!("timings {}", report["timings_ms"]);
    println!("correspondence {}", report["correspondence"]);
    for m in report["metrics"].as_array().into_iter().flatten() {
        let mut m = m.clone();
        if let Some(o) = m.as_object_mut() {
            o.remove("texture");
        }
        println!("metrics {m}");
    }
    write_obj(&out.join("deformed_body.obj"), &result.deformed_body, &source.triangles);
    write_obj(&out.join("target.obj"), &target.positions, &target.triangles);
    for (g, p) in garments.iter().zip(&result.garments) {
        write_obj(&out.join(format!("{}.obj", g.name)), p, &g.triangles);
    }
    // texture (issue 5): per garment with UVs, its UV wedges before and after the texture stage
    // (<garment>.uvs.json) and the built-in checker and logo (placed by its first dab) as PNG
    for (k, g) in garments.iter().enumerate() {
        let Some(uvs) = result.garment_uvs.get(k).filter(|u| !u.is_empty()) else { continue };
        let pairs = |u: &[glam::DVec2]| u.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>();
        let uv_json = serde_json::json!({ "source_uvs": pairs(&g.uvs), "uvs": pairs(uvs), "triangle_uvs": g.triangle_uvs });
        std::fs::write(out.join(format!("{}.uvs.json", g.name)), uv_json.to_string()).expect("uvs");
        let dab = job.texture_weights.iter().find(|d| d.garment == k);
        for name in ["checker", "logo"] {
            let image = garment_solver::procedural_texture::built_in(name, g, dab, 512).expect("built-in texture");
            std::fs::write(out.join(format!("{}.{name}.png", g.name)), image.png().expect("png")).expect("texture");
        }
    }
    // issue 16: per garment triangle, the cosine against the body under it on the source and on the
    // result (SPEC section 5's `garment_turned`), for looking at where a garment turns over
    let (source_bvh, target_bvh) = (garment_solver::bvh::Bvh::new(source), garment_solver::bvh::Bvh::new(target));
    for (g, p) in garments.iter().zip(&result.garments) {
        let before = garment_solver::garment_metrics::body_cosines(&g.positions, &g.triangles, source, &source_bvh);
        let after = garment_solver::garment_metrics::body_cosines(p, &g.triangles, target, &target_bvh);
        let cosines = serde_json::json!({ "source": before, "result": after });
        std::fs::write(out.join(format!("{}.cosines.json", g.name)), cosines.to_string()).expect("cosines");
    }
    let flags: Vec<u8> = result.deformed_body_flipped.iter().zip(&result.under_garments).map(|(&f, &u)| f as u8 + 2 * u as u8).collect();
    std::fs::write(out.join("triangle_flags.bin"), flags).expect("flags");
    std::fs::write(out.join("report.json"), serde_json::to_string_pretty(report).unwrap()).expect("report");
}
