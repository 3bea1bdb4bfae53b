//! The GPU path (feature `gpu`): the mixed-precision GPU PCG gives the CPU PCG's solution within
//! 1e-6 relative on the demo's Laplacian, correspondence and texture systems; the batched
//! closest-point queries give the CPU BVH's answers (same face, or a tie within f32 resolution);
//! no adapter or a lost device falls back with a message, never a panic.
//!
//! Natively on any Vulkan adapter (lavapipe in CI): `cargo test --profile test-fast --features
//! gpu,bench --test gpu`. In the browser on WebGPU (SwiftShader in CI): `wasm-pack test --headless
//! --chrome --release --features gpu,bench --test gpu` (webdriver.json gives Chrome its WebGPU flags).
//! The systems come from `bench_systems` (feature `bench`; Cargo.toml requires both features). Each
//! case is one async body run by `pollster` natively and awaited by wasm-bindgen-test in the browser.
#![cfg(feature = "gpu")]

use garment_solver::bench_systems::{correspondence_system, load, relative_residual, scale_field_system, texture_system, BenchSystem};
use garment_solver::bvh::Bvh;
use garment_solver::gpu::closest::{compare, tie_tolerance, Agreement, GpuBvh};
use garment_solver::gpu::pcg::{GpuPcgOptions, GpuPreconditionerKind, GpuSystem};
use garment_solver::gpu::{GpuContext, GpuError, GpuOptions};
use garment_solver::mesh::Mesh;
use garment_solver::pcg::{PcgOptions, SpdSolver};
use garment_solver::preconditioner::PreconditionerKind;
use glam::DVec3;

const BODY: &[u8] = include_bytes!("../../public/assets/human/makehuman_base.obj");
const SHIRT: &[u8] = include_bytes!("../../public/assets/garments/shirt.obj");

async fn context() -> GpuContext {
    match GpuContext::new(&GpuOptions::default()).await {
        Ok(c) => {
            println!("adapter: {} (software: {})", c.adapter_name, c.software);
            // in the browser the kernels must run on WebGPU itself (not a WebGL fallback)
            #[cfg(target_arch = "wasm32")]
            assert!(c.adapter_name.contains("BrowserWebGpu"), "{}", c.adapter_name);
            c
        }
        Err(e) => panic!("these tests need a GPU adapter (lavapipe natively: apt-get install mesa-vulkan-drivers; WebGPU in the browser): {e}"),
    }
}

fn relative_difference(a: &[f64], b: &[f64]) -> f64 {
    let diff: f64 = a.iter().zip(b).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
    let norm: f64 = b.iter().map(|b| b * b).sum::<f64>().sqrt();
    diff / norm
}

/// Solves every column of `system` on the CPU (Cholesky PCG) and on the GPU with `kind` to 1e-10,
/// and checks the solutions agree within 1e-6 relative and reach the CPU path's 1e-8.
async fn gpu_matches_cpu(ctx: &GpuContext, system: &BenchSystem, kind: GpuPreconditionerKind) {
    let tolerance = 1e-10;
    let cpu = SpdSolver::new(system.matrix.clone(), PreconditionerKind::Cholesky).expect("cpu solver").with_options(PcgOptions { tolerance, max_iterations: 20_000 });
    let gpu = GpuSystem::new(ctx, &system.matrix, kind, Some(cpu.preconditioner())).await.expect("gpu system");
    let options = GpuPcgOptions { tolerance, ..Default::default() };
    for (c, b) in system.rhs.iter().enumerate() {
        let expected = cpu.solve(b, None).expect("cpu solve");
        let got = gpu.solve(b, None, &options).await.unwrap_or_else(|e| panic!("{} column {c} ({}): {e}", system.name, kind.name()));
        let difference = relative_difference(&got.x, &expected.x);
        let residual = relative_residual(&system.matrix, b, &got.x);
        println!(
            "{} column {c}, {}: {} f32 iterations in {} refinements (CPU {}), residual {residual:.2e}, difference {difference:.2e}",
            system.name,
            kind.name(),
            got.iterations,
            got.refinements,
            expected.iterations
        );
        assert!(residual <= 1e-8 && (got.relative_residual - residual).abs() <= 1e-12, "{}: residual {residual:e}", system.name);
        assert!(difference <= 1e-6, "{} column {c}: GPU and CPU differ by {difference:e}", system.name);
        assert!(got.refinements >= 1 && got.iterations >= got.refinements);
    }
}

async fn pcg_on_the_demo_systems() {
    let ctx = context().await;
    let body = load(BODY, "makehuman_base").expect("body");
    let shirt = load(SHIRT, "shirt").expect("shirt");
    // the CPU factorization applied per iteration: the stages' preconditioner on every system
    for system in [scale_field_system(&body, true), correspondence_system(&body, 1000.0), texture_system(&shirt)] {
        gpu_matches_cpu(&ctx, &system.expect("system"), GpuPreconditionerKind::Host).await;
    }
    // GPU-only preconditioners on the well-conditioned texture system
    let texture = texture_system(&shirt).expect("texture");
    for kind in [GpuPreconditionerKind::Jacobi, GpuPreconditionerKind::Chebyshev { degree: 4 }] {
        gpu_matches_cpu(&ctx, &texture, kind).await;
    }
}

async fn chebyshev_needs_fewer_iterations_than_jacobi() {
    let ctx = context().await;
    let system = texture_system(&load(SHIRT, "shirt").expect("shirt")).expect("texture");
    let options = GpuPcgOptions { tolerance: 1e-8, ..Default::default() };
    let mut counts = Vec::new();
    for kind in [GpuPreconditionerKind::Jacobi, GpuPreconditionerKind::Chebyshev { degree: 8 }] {
        let gpu = GpuSystem::new(&ctx, &system.matrix, kind, None).await.expect("gpu system");
        counts.push(gpu.solve(&system.rhs[0], None, &options).await.expect("solve").iterations);
    }
    println!("texture system: jacobi {} iterations, chebyshev8 {}", counts[0], counts[1]);
    assert!(counts[1] < counts[0], "{counts:?}");
}

/// Query points around the body: vertices pushed off the surface along their normals (in and out,
/// varied offsets), the exact vertices (every adjacent face ties), and points spread over the box.
fn queries(mesh: &Mesh) -> Vec<DVec3> {
    let normals = mesh.vertex_normals();
    let (lo, hi) = mesh.bounding_box();
    let d = mesh.diagonal();
    let mut seed: u64 = 12345;
    let mut random = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut out = Vec::new();
    for (v, (&p, &n)) in mesh.positions.iter().zip(&normals).enumerate().step_by(3) {
        out.push(p + n * (random() - 0.5) * 0.05 * d);
        if v % 30 == 0 {
            out.push(p);
        }
    }
    for _ in 0..3000 {
        out.push(lo + (hi - lo) * DVec3::new(random(), random(), random()) * 1.2 - (hi - lo) * 0.1);
    }
    out
}

async fn closest_points_match_the_cpu_bvh() {
    let ctx = context().await;
    let body = load(BODY, "makehuman_base").expect("body");
    let bvh = Bvh::new(&body);
    let face_normals = body.face_normals();
    let gpu = GpuBvh::new(&ctx, &bvh, &body.positions, &body.triangles, Some(&face_normals)).await.expect("gpu bvh");
    let points = queries(&body);
    let tolerance = tie_tolerance(body.diagonal());
    // plain queries, then the correspondence stage's filtered form (normals agree, a search radius)
    let vertex_normals = body.vertex_normals();
    let query_normals: Vec<DVec3> =
        points.iter().map(|p| bvh.closest_point(*p).map_or(DVec3::Y, |h| vertex_normals[body.triangles[h.point.face as usize][0] as usize] * -1.0)).collect();
    let radius = 0.02 * body.diagonal();
    for (label, normals, max_distance) in [("plain", None, f64::INFINITY), ("filtered", Some(query_normals.as_slice()), radius)] {
        let got = gpu.closest_points(&points, normals, max_distance).await.expect("gpu queries");
        let (mut same, mut ties, mut none, mut gap) = (0, 0, 0, 0.0f64);
        for (k, (p, g)) in points.iter().zip(&got).enumerate() {
            let expected = match normals {
                None => bvh.closest_point(*p),
                Some(n) => bvh.closest_point_filtered(*p, max_distance, &|f| face_normals[f as usize].dot(n[k]) > 0.0),
            };
            match compare(expected.as_ref(), g.as_ref(), tolerance, max_distance) {
                Agreement::Same => same += 1,
                Agreement::Tie => {
                    ties += 1;
                    // a tie's two points (equally near within the tolerance): shared edges, coplanar
                    // neighbours, or two sheets of a thin part; reported, not bounded
                    if let (Some(e), Some(g)) = (&expected, g) {
                        gap = gap.max(e.position.distance(g.position) / body.diagonal());
                    }
                }
                Agreement::Differ => panic!("{label} query {k} at {p:?}: CPU {expected:?}, GPU {g:?}"),
            }
            none += usize::from(g.is_none());
        }
        if normals.is_none() {
            // the same queries on a BVH uploaded without face normals give the same faces
            let bare = GpuBvh::new(&ctx, &bvh, &body.positions, &body.triangles, None).await.expect("gpu bvh without normals");
            let again = bare.closest_points(&points, None, max_distance).await.expect("gpu queries");
            assert!(again == got, "{label}: the BVH without normals answered differently");
        }
        println!("{label}: {} queries, {same} same face, {ties} ties (points up to {gap:.1e} D apart), {none} none", points.len());
        // ties are the exact-vertex queries and a few near-equal faces, never the bulk
        assert!(ties * 20 < points.len(), "{label}: {ties} ties");
        if normals.is_some() {
            assert!(none > 0 && none < points.len(), "the radius leaves some queries without a point: {none}");
        }
    }
}

async fn bad_input_and_a_lost_device_are_errors() {
    let ctx = context().await;
    let shirt = load(SHIRT, "shirt").expect("shirt");
    let system = texture_system(&shirt).expect("texture");
    let gpu = GpuSystem::new(&ctx, &system.matrix, GpuPreconditionerKind::Jacobi, None).await.expect("gpu system");
    match gpu.solve(&[1.0, 2.0], None, &GpuPcgOptions::default()).await {
        Err(GpuError::Input(m)) => assert!(m.contains("2 entries"), "{m}"),
        other => panic!("expected an input error, got {other:?}"),
    }
    let mut bad = system.rhs[0].clone();
    bad[3] = f64::NAN;
    assert!(matches!(gpu.solve(&bad, None, &GpuPcgOptions::default()).await, Err(GpuError::Input(_))));
    match GpuSystem::new(&ctx, &system.matrix, GpuPreconditionerKind::Host, None).await {
        Err(GpuError::Input(m)) => assert!(m.contains("host preconditioner"), "{m}"),
        other => panic!("expected an input error, got {:?}", other.err()),
    }
    // a refinement that cannot converge (a cap of one f32 iteration) is reported, not looped on
    let capped = GpuPcgOptions { max_iterations: 1, ..Default::default() };
    assert!(matches!(gpu.solve(&system.rhs[0], None, &capped).await, Err(GpuError::NotConverged(_))));
    ctx.device.destroy();
    match gpu.solve(&system.rhs[0], None, &GpuPcgOptions::default()).await {
        Err(GpuError::Lost(m)) => println!("after destroy: {m}"),
        other => panic!("a destroyed device must fail the solve, got {:?}", other.map(|s| s.iterations)),
    }
}

async fn no_adapter_is_an_error() {
    match GpuContext::new(&GpuOptions { backends: wgpu::Backends::empty() }).await {
        Err(GpuError::NoAdapter(m)) => assert!(m.contains("no backend"), "{m}"),
        other => panic!("expected no adapter, got {:?}", other.map(|c| c.adapter_name)),
    }
}

#[cfg(not(target_arch = "wasm32"))]
mod native {
    use garment_solver::gpu::GpuOptions;
    use garment_solver::job::{Job, SolverBackend};
    use garment_solver::solve_context::SolveContext;

    /// The context's decision, and whether it routes solves to the GPU.
    fn decide(requested: SolverBackend, largest_unknowns: usize, options: &GpuOptions) -> (garment_solver::solve_context::BackendDecision, Option<()>) {
        let context = SolveContext::with_gpu_options(requested, largest_unknowns, options);
        (context.decision().clone(), context.routes().then_some(()))
    }

    #[test]
    fn pcg_on_the_demo_systems() {
        pollster::block_on(super::pcg_on_the_demo_systems());
    }

    #[test]
    fn chebyshev_needs_fewer_iterations_than_jacobi() {
        pollster::block_on(super::chebyshev_needs_fewer_iterations_than_jacobi());
    }

    #[test]
    fn closest_points_match_the_cpu_bvh() {
        pollster::block_on(super::closest_points_match_the_cpu_bvh());
    }

    #[test]
    fn bad_input_and_a_lost_device_are_errors() {
        pollster::block_on(super::bad_input_and_a_lost_device_are_errors());
    }

    #[test]
    fn no_adapter_is_an_error() {
        pollster::block_on(super::no_adapter_is_an_error());
    }

    #[test]
    fn backend_choice_falls_back_to_the_cpu_and_says_why() {
        let none = GpuOptions { backends: wgpu::Backends::empty() };
        for requested in [SolverBackend::Auto, SolverBackend::Gpu] {
            let (decision, context) = decide(requested, 1_000_000, &none);
            assert!(context.is_none());
            assert_eq!(decision.backend, "cpu-pcg");
            assert!(decision.why.contains("no GPU adapter") && decision.why.contains("CPU ran"), "{}", decision.why);
        }
        let (decision, context) = decide(SolverBackend::Cpu, 1_000_000, &GpuOptions::default());
        assert!(context.is_none() && decision.why.contains("asks for the CPU"), "{}", decision.why);
        // on a software adapter auto stays on the CPU; gpu takes it
        let (decision, context) = decide(SolverBackend::Auto, 1_000_000, &GpuOptions::default());
        let software = decision.adapter.as_deref().is_some_and(|a| a.contains("Cpu"));
        if software {
            assert!(context.is_none() && decision.why.contains("software"), "{}", decision.why);
        }
        let (decision, context) = decide(SolverBackend::Gpu, 10, &GpuOptions::default());
        assert!(context.is_some() && decision.backend == "gpu-pcg", "{decision:?}");
    }

    #[test]
    fn a_job_asking_for_the_gpu_runs_its_solves_there_and_says_so() {
        // Two sessions on one thread, one per backend, run in turn (issue 19: the route and the
        // correspondence cache are the session's and the context's, not the thread's): each report
        // says where its own solves ran, and each session's second run is its own cache hit.
        use garment_solver::import::read_mesh;
        use garment_solver::transfer::{job_context, TransferSession};
        const PRESET: &str = include_str!("../../public/presets/shirt-human-to-cow.job.json");
        const COW: &[u8] = include_bytes!("../../public/assets/quadrupeds/spot/spot.obj");
        let body = read_mesh("makehuman_base.obj", super::BODY, &|_| None).expect("body");
        let cow = read_mesh("spot.obj", COW, &|_| None).expect("cow");
        let shirt = read_mesh("shirt.obj", super::SHIRT, &|_| None).expect("shirt");
        let job_for = |backend| {
            let mut job = Job::parse(PRESET, "shirt-human-to-cow.job.json").expect("preset");
            job.options.backend = backend;
            job
        };
        let (cpu_job, gpu_job) = (job_for(SolverBackend::Cpu), job_for(SolverBackend::Gpu));
        let (cpu_context, gpu_context) = (job_context(&cpu_job, &body), job_context(&gpu_job, &body));
        let (mut cpu_session, mut gpu_session) = (TransferSession::new(), TransferSession::new());
        let run = |session: &mut TransferSession, job: &Job, context: &SolveContext| {
            session.run(job, &body, &cow, std::slice::from_ref(&shirt), context, &|| 0.0, &mut |_| {}).expect("transfer")
        };
        let cpu_first = run(&mut cpu_session, &cpu_job, &cpu_context);
        let gpu_first = run(&mut gpu_session, &gpu_job, &gpu_context);
        let cpu_again = run(&mut cpu_session, &cpu_job, &cpu_context);
        let (cpu, gpu) = (&cpu_first.report["solver"], &gpu_first.report["solver"]);
        println!("cpu: backend {}, why: {}\ngpu: backend {}, why: {}", cpu["backend"], cpu["why"], gpu["backend"], gpu["why"]);
        assert_eq!(cpu["backend"], "cpu-pcg");
        assert!(cpu["solves"].as_array().is_some_and(Vec::is_empty), "{cpu}");
        assert_eq!(gpu["backend"], "gpu-pcg", "{gpu}");
        assert_eq!(gpu_first.report["correspondence"]["cached"], false, "the GPU session computed its own correspondence");
        assert_eq!(cpu_again.report["correspondence"]["cached"], true, "the CPU session's cache outlived the GPU session's run");
        assert_eq!(cpu_again.report["solver"]["backend"], "cpu-pcg");
        let solves = gpu["solves"].as_array().expect("solves");
        let on_gpu: Vec<&str> = solves.iter().filter(|s| s["ran_on"] == "gpu").filter_map(|s| s["system"].as_str()).collect();
        println!("{} routed solves, {} on the GPU: {:?}", solves.len(), on_gpu.len(), on_gpu.iter().take(8).collect::<Vec<_>>());
        // every SpdSolver solve of the job (scale field, shape transfer, fitting, ...) ran on the GPU
        assert!(on_gpu.iter().any(|s| s.contains("scale field")) && on_gpu.iter().any(|s| s.contains("correspondence")) && on_gpu.len() == solves.len(), "{solves:?}");
        // the same garment within the solves' tolerance, amplified a little by the stages' nonlinear steps
        let diagonal = cow.diagonal();
        let worst = cpu_first.garments[0].iter().zip(&gpu_first.garments[0]).map(|(a, b)| a.distance(*b)).fold(0.0, f64::max);
        println!("largest CPU/GPU garment vertex difference: {:.2e} of the target's diagonal", worst / diagonal);
        assert!(worst <= 1e-4 * diagonal, "the GPU run moved a vertex {worst} from the CPU run's");
    }

    #[test]
    fn the_job_option_is_strict() {
        let job = |backend: &str| {
            format!(r#"{{"version":1,"source_body":{{"uri":"a.obj"}},"garments":[{{"uri":"g.obj"}}],"target_body":{{"uri":"b.obj"}},"options":{{"backend":{backend}}}}}"#)
        };
        for (text, expected) in [("\"auto\"", SolverBackend::Auto), ("\"cpu\"", SolverBackend::Cpu), ("\"gpu\"", SolverBackend::Gpu)] {
            assert_eq!(Job::parse(&job(text), "job.json").expect("job").options.backend, expected);
        }
        let error = Job::parse(&job("\"vulkan\""), "job.json").expect_err("unknown backend").to_string();
        assert!(error.contains("vulkan") && error.contains("gpu"), "{error}");
    }
}

#[cfg(target_arch = "wasm32")]
mod browser {
    use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};

    wasm_bindgen_test_configure!(run_in_browser);

    #[wasm_bindgen_test]
    async fn pcg_on_the_demo_systems() {
        super::pcg_on_the_demo_systems().await;
    }

    #[wasm_bindgen_test]
    async fn chebyshev_needs_fewer_iterations_than_jacobi() {
        super::chebyshev_needs_fewer_iterations_than_jacobi().await;
    }

    #[wasm_bindgen_test]
    async fn closest_points_match_the_cpu_bvh() {
        super::closest_points_match_the_cpu_bvh().await;
    }

    #[wasm_bindgen_test]
    async fn bad_input_and_a_lost_device_are_errors() {
        super::bad_input_and_a_lost_device_are_errors().await;
    }

    #[wasm_bindgen_test]
    async fn no_adapter_is_an_error() {
        super::no_adapter_is_an_error().await;
    }
}
