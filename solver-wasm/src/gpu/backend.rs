//! The backend choice of a job (`options.backend`: auto | cpu | gpu) when the solver is built with
//! the `gpu` feature, natively.
//!
//! `auto` takes the GPU only where the benchmark (`examples/bench_gpu.rs`, `scripts/gpu-bench.sh`)
//! showed it winning: a hardware adapter and a largest system of at least `HARDWARE_CROSSOVER_UNKNOWNS`.
//! On a software adapter (lavapipe, SwiftShader) the GPU PCG lost to the CPU PCG at every size
//! measured (27k to 1.7M triangles), so `auto` stays on the CPU there. `gpu` takes any adapter.
//! No adapter, or a device that fails to open, falls back to the CPU with the reason.
//!
//! In a browser (wasm) the pipeline runs synchronously in a Worker and WebGPU cannot be waited on
//! there, so the wasm builds always run the CPU and say so (`job::SolverBackend::decide`).

use super::{GpuContext, GpuOptions};
use crate::job::{BackendDecision, SolverBackend};

/// Unknowns from which `auto` takes a hardware GPU. No hardware GPU was available to measure the
/// crossover (only lavapipe, where the GPU never won): this is the smallest bench size (the 107k
/// triangle body's correspondence system, ~160k unknowns), to be replaced by the crossover that
/// `scripts/gpu-bench.sh` prints on a real GPU.
pub const HARDWARE_CROSSOVER_UNKNOWNS: usize = 160_000;

/// Decides where a job's solves run; the context is returned when the GPU was chosen.
/// `largest_unknowns` is the size of the job's largest system.
pub fn decide(requested: SolverBackend, largest_unknowns: usize, options: &GpuOptions) -> (BackendDecision, Option<GpuContext>) {
    let cpu = |why: String, adapter: Option<String>| (BackendDecision { backend: "cpu-pcg".into(), requested, why, adapter }, None);
    if requested == SolverBackend::Cpu {
        return cpu("the job asks for the CPU (options.backend = cpu)".into(), None);
    }
    let context = match GpuContext::new_blocking(options) {
        Ok(c) => c,
        Err(e) => return cpu(format!("{e}; the CPU ran instead"), None),
    };
    let adapter = Some(context.adapter_name.clone());
    if requested == SolverBackend::Auto {
        if context.software {
            return cpu(format!("auto: the adapter {} is a software rasterizer, slower than the CPU PCG at every size the GPU bench measured", context.adapter_name), adapter);
        }
        if largest_unknowns < HARDWARE_CROSSOVER_UNKNOWNS {
            return cpu(format!("auto: the largest system has {largest_unknowns} unknowns, below the GPU crossover of {HARDWARE_CROSSOVER_UNKNOWNS}"), adapter);
        }
    }
    let why = match requested {
        SolverBackend::Gpu => format!("the job asks for the GPU (options.backend = gpu); adapter {}", context.adapter_name),
        _ => format!("auto: {largest_unknowns} unknowns, above the GPU crossover of {HARDWARE_CROSSOVER_UNKNOWNS}, on {}", context.adapter_name),
    };
    (BackendDecision { backend: "gpu-pcg".into(), requested, why, adapter }, Some(context))
}

/// One stage solve while a route was installed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RoutedSolve {
    pub system: String,
    pub unknowns: usize,
    /// `gpu` or `cpu`.
    pub ran_on: String,
    /// Inner f32 iterations over the columns (GPU), 0 on the CPU.
    pub iterations: usize,
    pub refinements: usize,
    /// Why a solve stayed on or fell back to the CPU.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

struct Route {
    context: GpuContext,
    min_unknowns: usize,
    log: Vec<RoutedSolve>,
}

thread_local! {
    static ROUTE: std::cell::RefCell<Option<Route>> = const { std::cell::RefCell::new(None) };
}

/// While alive, `SpdSolver` solves of at least `min_unknowns` on this thread run on the GPU
/// (`routed_solve`). Dropping it removes the route.
pub struct RouteGuard(());

impl RouteGuard {
    /// Installs the route (replacing any earlier one on this thread).
    pub fn install(context: GpuContext, min_unknowns: usize) -> RouteGuard {
        ROUTE.with(|r| *r.borrow_mut() = Some(Route { context, min_unknowns, log: Vec::new() }));
        RouteGuard(())
    }

    /// The solves routed so far (and clears the list).
    pub fn take_log(&self) -> Vec<RoutedSolve> {
        ROUTE.with(|r| r.borrow_mut().as_mut().map(|route| std::mem::take(&mut route.log)).unwrap_or_default())
    }
}

impl Drop for RouteGuard {
    fn drop(&mut self) {
        ROUTE.with(|r| *r.borrow_mut() = None);
    }
}

/// Called by `SpdSolver::solve` / `solve_many`: with a route installed and a system of at least its
/// size, solves every column on the GPU (mixed precision, the solver's own preconditioner applied on
/// the host, the solver's tolerance) and returns the solutions; `None` means "solve on the CPU"
/// (no route, a small system, or a GPU failure, which is logged with its message).
pub fn routed_solve(solver: &crate::pcg::SpdSolver, rhs: &[&[f64]], warm_start: Option<&[&[f64]]>) -> Option<crate::Result<Vec<crate::pcg::Solution>>> {
    ROUTE.with(|cell| {
        let mut borrowed = cell.try_borrow_mut().ok()?;
        let route = borrowed.as_mut()?;
        let n = solver.size();
        let mut entry = RoutedSolve { system: solver.name().to_string(), unknowns: n, ran_on: "cpu".into(), iterations: 0, refinements: 0, note: None };
        if n < route.min_unknowns {
            entry.note = Some(format!("{n} unknowns, below the GPU crossover of {}", route.min_unknowns));
            route.log.push(entry);
            return None;
        }
        let options = super::pcg::GpuPcgOptions { tolerance: solver.options().tolerance, max_iterations: solver.options().max_iterations, ..Default::default() };
        let solved = (|| {
            let system = pollster::block_on(super::pcg::GpuSystem::new(&route.context, solver.matrix(), super::pcg::GpuPreconditionerKind::Host, Some(solver.preconditioner())))?;
            rhs.iter().enumerate().map(|(c, b)| system.solve_blocking(b, warm_start.map(|w| w[c]), &options)).collect::<super::GpuResult<Vec<_>>>()
        })();
        match solved {
            Ok(solutions) => {
                entry.ran_on = "gpu".into();
                entry.iterations = solutions.iter().map(|s| s.iterations).sum();
                entry.refinements = solutions.iter().map(|s| s.refinements).max().unwrap_or(0);
                route.log.push(entry);
                Some(Ok(solutions.into_iter().map(|s| crate::pcg::Solution { x: s.x, iterations: s.iterations, relative_residual: s.relative_residual }).collect()))
            }
            Err(e) => {
                entry.note = Some(format!("{e}; fell back to the CPU"));
                route.log.push(entry);
                None
            }
        }
    })
}
