//! Native GPU benchmark (issue 7): CPU PCG against GPU PCG against the direct baseline (faer
//! Cholesky) on systems built from the demo body midpoint-subdivided to about 27k, 107k, 428k and
//! 1.7M triangles (made here, never stored), plus the batched closest-point queries against the CPU
//! BVH. Medians of `--runs` (default 3; the largest sizes run once), iterations, and the crossover:
//! the smallest size at which the GPU PCG's total beat the best CPU PCG's.
//!
//! `cargo run --release --features gpu,bench --example bench_gpu [-- --runs N --max-triangles N --json FILE
//! --closest-only | --memory TRIANGLES]`
//! (`GPU_BENCH_MAX_TRIANGLES` also caps the sizes). On a software adapter (lavapipe, SwiftShader)
//! the GPU figures are a CPU emulating a GPU: they show correctness, not GPU speed.

use std::time::Instant;

use garment_solver::bench_systems::{correspondence_system, load, relative_residual, scale_field_system, BenchSystem};
use garment_solver::bvh::Bvh;
use garment_solver::gpu::closest::{compare, tie_tolerance, Agreement, GpuBvh};
use garment_solver::gpu::pcg::{GpuPcgOptions, GpuPreconditionerKind, GpuSystem};
use garment_solver::gpu::{GpuContext, GpuOptions};
use garment_solver::mesh::Mesh;
use garment_solver::pcg::{PcgOptions, SpdSolver};
use garment_solver::preconditioner::{PreconditionerKind, SparseCholesky};
use glam::DVec3;
use serde_json::{json, Value};

const TOLERANCE: f64 = 1e-8;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str| args.iter().position(|a| a == name).and_then(|k| args.get(k + 1)).cloned();
    let runs: usize = arg("--runs").and_then(|r| r.parse().ok()).unwrap_or(3);
    let max_triangles: usize = arg("--max-triangles").or_else(|| std::env::var("GPU_BENCH_MAX_TRIANGLES").ok()).and_then(|r| r.parse().ok()).unwrap_or(usize::MAX);
    let body_path = concat!(env!("CARGO_MANIFEST_DIR"), "/../public/assets/human/makehuman_base.obj");
    let bytes = std::fs::read(body_path).unwrap_or_else(|e| {
        eprintln!("cannot read {body_path}: {e}");
        std::process::exit(1);
    });
    let base = load(&bytes, "makehuman_base").unwrap_or_else(|e| {
        eprintln!("makehuman_base: {e}");
        std::process::exit(1);
    });
    let context = match GpuContext::new_blocking(&GpuOptions::default()) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("bench_gpu: {e}; install a Vulkan driver (lavapipe: apt-get install mesa-vulkan-drivers)");
            std::process::exit(1);
        }
    };
    println!("GPU adapter: {}", context.adapter_name);
    if context.software {
        println!("NOTE: this adapter is SOFTWARE (a CPU emulating a GPU): the GPU times below show correctness only, not GPU speed.");
    }
    println!(
        "CPU: {} threads available; relative residual {TOLERANCE:e}; medians of {runs} runs (one run past 400k triangles)\n",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );

    if let Some(triangles) = arg("--memory").and_then(|t| t.parse::<usize>().ok()) {
        let mut body = base.clone();
        while body.triangle_count() < triangles {
            body = subdivide(&body);
        }
        memory_per_stage(&body);
        return;
    }
    let mut sizes = Vec::new();
    let mut mesh = base;
    loop {
        if mesh.triangle_count() > max_triangles {
            break;
        }
        sizes.push(mesh.clone());
        if sizes.len() == 4 {
            break;
        }
        mesh = subdivide(&mesh);
    }
    let mut rows = Vec::new();
    let mut crossover: Option<usize> = None;
    for mesh in &sizes {
        let runs = if mesh.triangle_count() > 400_000 { 1 } else { runs };
        println!("== body {} triangles, {} vertices ==", mesh.triangle_count(), mesh.vertex_count());
        if args.iter().any(|a| a == "--closest-only") {
            rows.push(bench_closest(&context, mesh, runs));
            continue;
        }
        let started = Instant::now();
        let mut systems = vec![scale_field_system(mesh, true).expect("laplacian system"), correspondence_system(mesh, 1000.0).expect("correspondence system")];
        if rows.is_empty() {
            // the two systems Jacobi is hopeless on (foundation issue): iteration counts at the demo size
            systems.push(scale_field_system(mesh, false).expect("bi-Laplacian system"));
            systems.push(correspondence_system(mesh, 0.0).expect("correspondence system"));
        }
        println!("  systems built in {:.1} s", started.elapsed().as_secs_f64());
        for system in &systems {
            // on a software adapter the GPU-only preconditioners (hundreds of dispatches a solve) run
            // on the demo body's Laplacian only, to keep the bench to minutes
            let gpu_only = !context.software || (rows.is_empty() && system.name.starts_with("harmonic"));
            let row = bench_system(&context, system, mesh.triangle_count(), runs, gpu_only);
            if let (Some(cpu), Some(gpu)) = (row["best_cpu_ms"].as_f64(), row["best_gpu_ms"].as_f64()) {
                if gpu < cpu && crossover.is_none() {
                    crossover = Some(mesh.triangle_count());
                }
            }
            rows.push(row);
        }
        rows.push(bench_closest(&context, mesh, runs));
    }
    print_summary(&rows);
    let crossover_text = match crossover {
        Some(t) => format!("the GPU PCG first beat the best CPU PCG at {t} triangles"),
        None => "none: the GPU PCG did not beat the best CPU PCG at any size measured".to_string(),
    };
    println!("crossover: {crossover_text}{}", if context.software { " (software adapter)" } else { "" });
    let report = json!({
        "adapter": context.adapter_name,
        "software": context.software,
        "tolerance": TOLERANCE,
        "rows": rows,
        "crossover_triangles": crossover,
        "crossover": crossover_text,
    });
    if let Some(path) = arg("--json") {
        if let Err(e) = std::fs::write(&path, serde_json::to_string_pretty(&report).unwrap_or_default()) {
            eprintln!("cannot write {path}: {e}");
            std::process::exit(1);
        }
    }
}

/// One line per system and size: the direct baseline, the fastest CPU PCG and the fastest GPU PCG
/// (total = setup + solve, medians), with iterations, and GPU over CPU.
fn print_summary(rows: &[Value]) {
    let best = |entries: &[Value], prefix: &str| {
        entries
            .iter()
            .filter(|e| e["solver"].as_str().is_some_and(|s| s.starts_with(prefix)) && e["total_ms"].is_number())
            .min_by(|a, b| a["total_ms"].as_f64().unwrap_or(f64::INFINITY).total_cmp(&b["total_ms"].as_f64().unwrap_or(f64::INFINITY)))
            .cloned()
    };
    let cell = |e: &Option<Value>| {
        e.as_ref().map_or("-".to_string(), |e| {
            format!("{:.0} ms ({}, {} it)", e["total_ms"].as_f64().unwrap_or(f64::NAN), e["solver"].as_str().unwrap_or("?"), e["iterations"].as_u64().unwrap_or(0))
        })
    };
    println!("== summary (medians; total = setup + solve) ==");
    println!("{:>10} {:<32} {:>9} {:>10}  {:<40} {:<44} {:>8}", "triangles", "system", "unknowns", "direct", "best CPU PCG", "best GPU PCG", "GPU/CPU");
    for row in rows.iter().filter(|r| r["system"].is_string()) {
        let entries = row["entries"].as_array().map_or(&[][..], Vec::as_slice);
        let direct = best(entries, "direct").and_then(|e| e["total_ms"].as_f64()).map_or("-".to_string(), |t| format!("{t:.0} ms"));
        let (cpu, gpu) = (best(entries, "cpu-"), best(entries, "gpu pcg"));
        let ratio = match (row["best_cpu_ms"].as_f64(), row["best_gpu_ms"].as_f64()) {
            (Some(c), Some(g)) => format!("{:.2}x", g / c),
            _ => "-".into(),
        };
        println!(
            "{:>10} {:<32} {:>9} {:>10}  {:<40} {:<44} {:>8}",
            row["triangles"].as_u64().unwrap_or(0),
            row["system"].as_str().unwrap_or("?"),
            row["unknowns"].as_u64().unwrap_or(0),
            direct,
            cell(&cpu),
            cell(&gpu),
            ratio
        );
    }
    println!();
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn time<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        last = Some(f());
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    (median(times), last.expect("one run"))
}

/// Peak resident memory (VmHWM) in MiB, reset by `reset_peak` (Linux; 0 elsewhere).
fn peak_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok()))
        .map_or(0.0, |kb| kb / 1024.0)
}

fn reset_peak() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// The solvers that finish in reasonable time at `n` unknowns: Jacobi-preconditioned CPU PCG up to
/// 50k, IC(0) (CPU, and host-applied on the GPU) up to 50k on a software adapter and 200k otherwise;
/// Cholesky everywhere; the GPU-only preconditioners where `gpu_only` and up to 1M unknowns.
fn bench_system(context: &GpuContext, system: &BenchSystem, triangles: usize, runs: usize, gpu_only: bool) -> Value {
    let n = system.matrix.nrows();
    println!("  {} : {} unknowns, {} nonzeros, {} rhs", system.name, n, system.matrix.nnz(), system.rhs.len());
    let mut entries = Vec::new();
    let mut best_cpu: Option<f64> = None;
    let mut best_gpu: Option<f64> = None;
    let pcg_options = PcgOptions { tolerance: TOLERANCE, max_iterations: 20_000 };
    // direct baseline
    reset_peak();
    let (factor_ms, factor) = time(runs, || SparseCholesky::new(&system.matrix));
    let direct_peak = peak_mib();
    match factor {
        Ok(llt) => {
            let (solve_ms, columns) = time(runs, || {
                let mut c = system.rhs.clone();
                llt.solve_columns_in_place(&mut c).map(|_| c)
            });
            let residual = columns.map_or(f64::NAN, |c| c.iter().zip(&system.rhs).map(|(x, b)| relative_residual(&system.matrix, b, x)).fold(0.0, f64::max));
            println!(
                "    {:<22} {:>9.1} ms setup {:>9.1} ms solve {:>9.1} ms total         residual {residual:.1e}  peak {direct_peak:.0} MiB",
                "direct (faer LLT)",
                factor_ms,
                solve_ms,
                factor_ms + solve_ms
            );
            entries.push(json!({"solver": "direct", "setup_ms": factor_ms, "solve_ms": solve_ms, "total_ms": factor_ms + solve_ms, "residual": residual, "peak_mib": direct_peak}));
        }
        Err(e) => println!("    direct failed: {e}"),
    }
    // CPU PCG and GPU PCG with each preconditioner
    let ic0_limit = if context.software { 50_000 } else { 200_000 };
    // Jacobi on the two hard systems needs 7,400 / 20,000 iterations (a minute and more here): their
    // counts come from the foundation issue's table, and the GPU-only rows are not run on them
    let hard = system.name.starts_with("scale field eq.1") || system.name.ends_with("w_c=0");
    let mut cpu_kinds = Vec::new();
    if n <= 50_000 && !hard {
        cpu_kinds.push(PreconditionerKind::Jacobi);
    }
    if n <= ic0_limit && !hard {
        cpu_kinds.push(PreconditionerKind::IncompleteCholesky);
    }
    if hard {
        println!("    (Jacobi / IC(0) on this system: the first section of npm run bench; 7,400 / 1,300 and 20,000 / 5,600 iterations)");
    }
    cpu_kinds.push(PreconditionerKind::Cholesky);
    for kind in cpu_kinds {
        let runs = if kind == PreconditionerKind::Jacobi { 1 } else { runs };
        let (setup_ms, solver) = time(runs, || SpdSolver::new(system.matrix.clone(), kind).map(|s| s.with_options(pcg_options.clone())));
        let Ok(solver) = solver else {
            println!("    cpu {} setup failed", kind.name());
            continue;
        };
        let (solve_ms, solved) = time(runs, || solver.solve_many(&system.rhs, None));
        let mut cpu_iterations = 0;
        match solved {
            Ok(s) => {
                let iterations = s.iter().map(|s| s.iterations).max().unwrap_or(0);
                cpu_iterations = iterations;
                let residual = s.iter().map(|s| s.relative_residual).fold(0.0, f64::max);
                let total = setup_ms + solve_ms;
                best_cpu = Some(best_cpu.map_or(total, |b: f64| b.min(total)));
                println!(
                    "    {:<22} {setup_ms:>9.1} ms setup {solve_ms:>9.1} ms solve {total:>9.1} ms total {iterations:>6} it residual {residual:.1e}",
                    format!("cpu pcg {}", kind.name())
                );
                entries.push(json!({"solver": format!("cpu-{}", kind.name()), "setup_ms": setup_ms, "solve_ms": solve_ms, "total_ms": total, "iterations": iterations, "residual": residual}));
            }
            Err(e) => println!("    cpu pcg {}: {e}", kind.name()),
        }
        if kind == PreconditionerKind::Jacobi {
            continue; // the GPU's own Jacobi runs below
        }
        if context.software && cpu_iterations > 500 {
            // one read-back a iteration on a software adapter: minutes for thousands of iterations
            println!("    gpu pcg host-{:<13} not run: {cpu_iterations} iterations on the CPU (one read-back each on a software adapter)", kind.name());
            continue;
        }
        // the same factorization applied per iteration, matrix products and reductions on the GPU
        gpu_row(context, system, GpuPreconditionerKind::Host, Some(&solver), kind.name(), setup_ms, runs, &mut entries, &mut best_gpu);
    }
    // GPU-only preconditioners: one run, capped (tens of thousands of iterations on these systems)
    if gpu_only && n <= 1_000_000 {
        for kind in [GpuPreconditionerKind::Chebyshev { degree: 8 }, GpuPreconditionerKind::Jacobi] {
            gpu_row(context, system, kind, None, "", 0.0, 1, &mut entries, &mut best_gpu);
        }
    } else {
        println!("    gpu jacobi / chebyshev8: not run here (a software adapter runs them on the demo Laplacian only; 1M unknowns at most)");
    }
    json!({
        "system": system.name, "triangles": triangles, "unknowns": n, "nnz": system.matrix.nnz(),
        "entries": entries, "best_cpu_ms": best_cpu, "best_gpu_ms": best_gpu,
    })
}

#[allow(clippy::too_many_arguments)]
fn gpu_row(
    context: &GpuContext,
    system: &BenchSystem,
    kind: GpuPreconditionerKind,
    host: Option<&SpdSolver>,
    host_name: &str,
    host_setup_ms: f64,
    runs: usize,
    entries: &mut Vec<Value>,
    best_gpu: &mut Option<f64>,
) {
    let label = if kind == GpuPreconditionerKind::Host { format!("gpu pcg host-{host_name}") } else { format!("gpu pcg {}", kind.name()) };
    let options = GpuPcgOptions { tolerance: TOLERANCE, max_iterations: 20_000, ..Default::default() };
    let (upload_ms, gpu) = time(runs, || pollster::block_on(GpuSystem::new(context, &system.matrix, kind, host.map(SpdSolver::preconditioner))));
    let gpu = match gpu {
        Ok(g) => g,
        Err(e) => {
            println!("    {label:<22} failed: {e}");
            entries.push(json!({"solver": label, "error": e.to_string()}));
            return;
        }
    };
    let (solve_ms, solved) = time(runs, || system.rhs.iter().map(|b| gpu.solve_blocking(b, None, &options)).collect::<Result<Vec<_>, _>>());
    match solved {
        Ok(s) => {
            let iterations = s.iter().map(|s| s.iterations).max().unwrap_or(0);
            let refinements = s.iter().map(|s| s.refinements).max().unwrap_or(0);
            let residual = s.iter().map(|s| s.relative_residual).fold(0.0, f64::max);
            let setup = host_setup_ms + upload_ms;
            let total = setup + solve_ms;
            *best_gpu = Some(best_gpu.map_or(total, |b| b.min(total)));
            println!("    {label:<22} {setup:>9.1} ms setup {solve_ms:>9.1} ms solve {total:>9.1} ms total {iterations:>6} it residual {residual:.1e} ({refinements} refinements)");
            entries.push(
                json!({"solver": label, "setup_ms": setup, "solve_ms": solve_ms, "total_ms": total, "iterations": iterations, "refinements": refinements, "residual": residual}),
            );
        }
        Err(e) => {
            println!("    {label:<22} {e}");
            entries.push(json!({"solver": label, "error": e.to_string()}));
        }
    }
}

fn bench_closest(context: &GpuContext, mesh: &Mesh, runs: usize) -> Value {
    let (build_ms, bvh) = time(runs, || Bvh::new(mesh));
    let normals = mesh.vertex_normals();
    let d = mesh.diagonal();
    // every vertex pushed 1% of the diagonal off the surface, the fitting stage's kind of query
    let queries: Vec<DVec3> = mesh.positions.iter().zip(&normals).enumerate().map(|(k, (p, n))| *p + *n * d * 0.01 * (((k % 7) as f64) - 3.0) / 3.0).collect();
    let (cpu_ms, cpu) = time(runs, || queries.iter().map(|q| bvh.closest_point(*q)).collect::<Vec<_>>());
    let (upload_ms, gpu) = time(runs, || pollster::block_on(GpuBvh::new(context, &bvh, &mesh.positions, &mesh.triangles, None)));
    let gpu = match gpu {
        Ok(g) => g,
        Err(e) => {
            println!("  closest points: GPU upload failed: {e}\n");
            return json!({"closest_points": queries.len(), "error": e.to_string()});
        }
    };
    let (gpu_ms, got) = time(runs, || gpu.closest_points_blocking(&queries, None, f64::INFINITY));
    let (mut same, mut ties, mut differ, mut tie_gap) = (0, 0, 0, 0.0f64);
    if let Ok(got) = &got {
        for (c, g) in cpu.iter().zip(got) {
            match compare(c.as_ref(), g.as_ref(), tie_tolerance(d), f64::INFINITY) {
                Agreement::Same => same += 1,
                Agreement::Tie => {
                    ties += 1;
                    if let (Some(c), Some(g)) = (c, g) {
                        tie_gap = tie_gap.max(c.position.distance(g.position) / d);
                    }
                }
                Agreement::Differ => differ += 1,
            }
        }
    }
    println!(
        "  closest points, {} queries: BVH build {build_ms:.1} ms; CPU {cpu_ms:.1} ms; GPU {gpu_ms:.1} ms (+ {upload_ms:.1} ms upload); {same} same face, {ties} ties (points up to {tie_gap:.1e} D apart), {differ} different{}\n",
        queries.len(),
        got.as_ref().err().map(|e| format!(" (GPU failed: {e})")).unwrap_or_default()
    );
    json!({"closest_points": queries.len(), "triangles": mesh.triangle_count(), "bvh_build_ms": build_ms, "cpu_ms": cpu_ms, "gpu_ms": gpu_ms, "gpu_upload_ms": upload_ms, "same": same, "ties": ties, "tie_position_gap_over_diagonal": tie_gap, "differ": differ})
}

/// Midpoint subdivision: each triangle into four, edge midpoints shared (the surface is unchanged;
/// enough to grow the systems with the body's topology).
fn subdivide(mesh: &Mesh) -> Mesh {
    let mut positions = mesh.positions.clone();
    let mut midpoint = std::collections::HashMap::with_capacity(3 * mesh.triangle_count() / 2);
    let mut triangles = Vec::with_capacity(4 * mesh.triangle_count());
    for t in &mesh.triangles {
        let mut mid = |a: u32, b: u32| {
            *midpoint.entry((a.min(b), a.max(b))).or_insert_with(|| {
                positions.push(0.5 * (positions[a as usize] + positions[b as usize]));
                (positions.len() - 1) as u32
            })
        };
        let (ab, bc, ca) = (mid(t[0], t[1]), mid(t[1], t[2]), mid(t[2], t[0]));
        triangles.extend_from_slice(&[[t[0], ab, ca], [ab, t[1], bc], [ca, bc, t[2]], [ab, bc, ca]]);
    }
    Mesh { positions, triangles, uvs: Vec::new(), uv_vertex: Vec::new(), triangle_uvs: Vec::new(), texture: None, ..mesh.clone() }
}

/// The shirt-to-cow preset with the source body midpoint-subdivided (same surface, so the preset's
/// markers and loops still hold): wall time and peak resident memory of each stage, the peak reset
/// at every progress line (`--memory TRIANGLES`; Linux).
fn memory_per_stage(body: &Mesh) {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../public");
    let read = |p: &str| std::fs::read(format!("{root}/{p}")).unwrap_or_else(|e| panic!("{p}: {e}"));
    let preset = String::from_utf8(read("presets/shirt-human-to-cow.job.json")).expect("utf-8 preset");
    let mut job = garment_solver::job::Job::parse(&preset, "shirt-human-to-cow.job.json").expect("preset");
    job.options.backend = garment_solver::job::SolverBackend::Cpu;
    let cow = garment_solver::import::read_mesh("spot.obj", &read("assets/quadrupeds/spot/spot.obj"), &|_| None).expect("cow");
    let shirt = garment_solver::import::read_mesh("shirt.obj", &read("assets/garments/shirt.obj"), &|_| None).expect("shirt");
    println!("== memory per stage: shirt onto the cow, source body {} triangles ({} vertices), CPU backend ==", body.triangle_count(), body.vertex_count());
    let start = Instant::now();
    let last = std::cell::RefCell::new((String::from("load"), 0.0f64));
    let mut progress = |line: &str| {
        let now = start.elapsed().as_secs_f64();
        let (stage, since) = last.replace((line.to_string(), now));
        println!("  {stage:<70} {:>8.1} s {:>8.0} MiB peak", now - since, peak_mib());
        reset_peak();
    };
    reset_peak();
    match garment_solver::transfer::run_transfer(&job, body, &cow, std::slice::from_ref(&shirt), &|| 0.0, &mut progress) {
        Ok(_) => println!("  whole transfer {:.1} s", start.elapsed().as_secs_f64()),
        Err(e) => println!("  the transfer failed: {e}"),
    }
}
