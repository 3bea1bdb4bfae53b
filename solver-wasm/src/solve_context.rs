//! The solve context of one transfer (issue 19): where its big linear solves run and the log of where
//! each one ran. `run_transfer` takes it and hands it to the stages, which give it to the `SpdSolver`s
//! they build (`SpdSolver::routed`); nothing of it lives in a thread-local, so two sessions on one
//! thread with different backends each get their own answer.
//!
//! The choice (`options.backend`: auto | cpu | gpu):
//! - `cpu`: the CPU PCG.
//! - `gpu` (a build with the `gpu` feature, natively): the GPU on any adapter, the CPU with the reason
//!   where none opens.
//! - `auto`: the GPU only where the benchmark (`examples/bench_gpu.rs`, `scripts/gpu-bench.sh`)
//!   showed it winning: a hardware adapter and a system of at least `HARDWARE_CROSSOVER_UNKNOWNS`. On
//!   a software adapter (lavapipe, SwiftShader) the GPU PCG lost to the CPU PCG at every size measured
//!   (27k to 1.7M triangles), so `auto` stays on the CPU there.
//!
//! In a browser (wasm) the pipeline runs synchronously in a Worker where WebGPU cannot be waited on,
//! so the wasm builds always run the CPU and say so.
//!
//! Below it: `pcg` (which knows a `SolveRoute` only as a trait) and `gpu` (the kernels, the route's
//! GPU half); above it: the stages, `transfer`, the boundary.

use std::cell::RefCell;
use std::rc::Rc;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::error::Result;
use crate::pcg::{Solution, SolveRoute, SpdSolver};

/// Unknowns from which `auto` takes a hardware GPU. No hardware GPU was available to measure the
/// crossover (only lavapipe, where the GPU never won): this is the smallest bench size (the 107k
/// triangle body's correspondence system, ~160k unknowns), to be replaced by the crossover that
/// `scripts/gpu-bench.sh` prints on a real GPU.
pub const HARDWARE_CROSSOVER_UNKNOWNS: usize = 160_000;

/// The `backend` job option.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SolverBackend {
    #[default]
    Auto,
    Cpu,
    Gpu,
}

/// Where a job's solves ran and why (the report's `solver.backend` and `solver.why`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BackendDecision {
    /// `cpu-pcg` or `gpu-pcg`.
    pub backend: String,
    pub requested: SolverBackend,
    pub why: String,
    /// The GPU adapter found, if any.
    pub adapter: Option<String>,
}

/// One solve that went through a route.
#[derive(Debug, Clone, PartialEq, Serialize)]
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

/// The solve context of one transfer: the backend decision and, where the GPU was chosen, the route
/// that the stages' solvers take.
pub struct SolveContext {
    decision: BackendDecision,
    route: Option<Rc<Route>>,
}

/// Where routed solves go and what they did. Only the `gpu` feature opens one.
#[cfg_attr(not(all(feature = "gpu", not(target_arch = "wasm32"))), allow(dead_code))]
struct Route {
    #[cfg(all(feature = "gpu", not(target_arch = "wasm32")))]
    gpu: crate::gpu::backend::GpuRoute,
    min_unknowns: usize,
    log: RefCell<Vec<RoutedSolve>>,
}

impl SolveContext {
    /// Everything on the CPU (a pattern, a rig, a test): no route.
    pub fn cpu() -> SolveContext {
        SolveContext { decision: cpu_decision(SolverBackend::Cpu, "the job asks for the CPU (options.backend = cpu)".into(), None), route: None }
    }

    /// Decides the backend for a job whose largest system has `largest_unknowns` unknowns. Builds
    /// without the `gpu` feature (the default and the wasm builds) always run the CPU and say why.
    pub fn for_job(requested: SolverBackend, largest_unknowns: usize) -> SolveContext {
        #[cfg(all(feature = "gpu", not(target_arch = "wasm32")))]
        {
            SolveContext::with_gpu_options(requested, largest_unknowns, &crate::gpu::GpuOptions::default())
        }
        #[cfg(not(all(feature = "gpu", not(target_arch = "wasm32"))))]
        {
            let _ = largest_unknowns;
            let no_path = "this build has no GPU path (the browser and Node packages run the pipeline synchronously in wasm, where WebGPU cannot be waited on; native builds need the gpu feature)";
            let why = match requested {
                SolverBackend::Cpu => "the job asks for the CPU (options.backend = cpu)".to_string(),
                SolverBackend::Auto => format!("auto: {no_path}"),
                SolverBackend::Gpu => format!("the job asks for the GPU, but {no_path}; the CPU ran"),
            };
            SolveContext { decision: cpu_decision(requested, why, None), route: None }
        }
    }

    /// `for_job` with the GPU's options (which backends wgpu may try).
    #[cfg(all(feature = "gpu", not(target_arch = "wasm32")))]
    pub fn with_gpu_options(requested: SolverBackend, largest_unknowns: usize, options: &crate::gpu::GpuOptions) -> SolveContext {
        use crate::gpu::backend::GpuRoute;
        let cpu = |why: String, adapter: Option<String>| SolveContext { decision: cpu_decision(requested, why, adapter), route: None };
        if requested == SolverBackend::Cpu {
            return cpu("the job asks for the CPU (options.backend = cpu)".into(), None);
        }
        let gpu = match GpuRoute::open(options) {
            Ok(gpu) => gpu,
            Err(e) => return cpu(format!("{e}; the CPU ran instead"), None),
        };
        let adapter = gpu.adapter_name().to_string();
        if requested == SolverBackend::Auto {
            if gpu.software() {
                return cpu(format!("auto: the adapter {adapter} is a software rasterizer, slower than the CPU PCG at every size the GPU bench measured"), Some(adapter));
            }
            if largest_unknowns < HARDWARE_CROSSOVER_UNKNOWNS {
                return cpu(format!("auto: the largest system has {largest_unknowns} unknowns, below the GPU crossover of {HARDWARE_CROSSOVER_UNKNOWNS}"), Some(adapter));
            }
        }
        let (why, min_unknowns) = match requested {
            SolverBackend::Gpu => (format!("the job asks for the GPU (options.backend = gpu); adapter {adapter}"), 0),
            _ => (format!("auto: {largest_unknowns} unknowns, above the GPU crossover of {HARDWARE_CROSSOVER_UNKNOWNS}, on {adapter}"), HARDWARE_CROSSOVER_UNKNOWNS),
        };
        let decision = BackendDecision { backend: "gpu-pcg".into(), requested, why, adapter: Some(adapter) };
        SolveContext { decision, route: Some(Rc::new(Route { gpu, min_unknowns, log: RefCell::new(Vec::new()) })) }
    }

    /// The decision as taken before any solve.
    pub fn decision(&self) -> &BackendDecision {
        &self.decision
    }

    /// True when solves may leave the CPU.
    pub fn routes(&self) -> bool {
        self.route.is_some()
    }

    /// `solver` with this context's route (unchanged without one).
    pub fn adopt(&self, solver: SpdSolver) -> SpdSolver {
        match &self.route {
            Some(route) => solver.routed(route.clone()),
            None => solver,
        }
    }

    /// The route for a solver built later (`SpdSolver::routed`), if solves may leave the CPU.
    pub fn route(&self) -> Option<Rc<dyn SolveRoute>> {
        self.route.clone().map(|r| r as Rc<dyn SolveRoute>)
    }

    /// The solves routed so far.
    pub fn solves(&self) -> Vec<RoutedSolve> {
        self.route.as_ref().map(|r| r.log.borrow().clone()).unwrap_or_default()
    }

    /// The report's `solver` fields `backend`, `why`, `requested`, `adapter` and `solves` (each
    /// routed solve and where it ran). A GPU choice under which no solve ran on the GPU reports
    /// `cpu-pcg` with the reasons.
    pub fn report(&self) -> Value {
        let solves = self.solves();
        let (mut backend, mut why) = (self.decision.backend.clone(), self.decision.why.clone());
        if backend == "gpu-pcg" && !solves.iter().any(|s| s.ran_on == "gpu") {
            backend = "cpu-pcg".into();
            let notes: Vec<String> = solves.iter().filter_map(|s| s.note.clone().map(|n| format!("{}: {n}", s.system))).collect();
            why = format!("{why}; but no solve ran on the GPU ({})", if notes.is_empty() { "no routed solve".into() } else { notes.join("; ") });
        }
        serde_json::json!({
            "backend": backend,
            "why": why,
            "requested": self.decision.requested,
            "adapter": self.decision.adapter,
            "solves": solves,
        })
    }
}

fn cpu_decision(requested: SolverBackend, why: String, adapter: Option<String>) -> BackendDecision {
    BackendDecision { backend: "cpu-pcg".into(), requested, why, adapter }
}

impl std::fmt::Debug for Route {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Route").field("min_unknowns", &self.min_unknowns).field("solves", &self.log.borrow().len()).finish()
    }
}

impl SolveRoute for Route {
    fn solve(&self, solver: &SpdSolver, rhs: &[&[f64]], warm_start: Option<&[&[f64]]>) -> Option<Result<Vec<Solution>>> {
        let n = solver.size();
        let mut entry = RoutedSolve { system: solver.name().to_string(), unknowns: n, ran_on: "cpu".into(), iterations: 0, refinements: 0, note: None };
        if n < self.min_unknowns {
            entry.note = Some(format!("{n} unknowns, below the GPU crossover of {}", self.min_unknowns));
            self.log.borrow_mut().push(entry);
            return None;
        }
        #[cfg(all(feature = "gpu", not(target_arch = "wasm32")))]
        {
            match self.gpu.solve(solver, rhs, warm_start) {
                Ok(solved) => {
                    entry.ran_on = "gpu".into();
                    entry.iterations = solved.iterations;
                    entry.refinements = solved.refinements;
                    self.log.borrow_mut().push(entry);
                    Some(Ok(solved.solutions))
                }
                Err(e) => {
                    entry.note = Some(format!("{e}; fell back to the CPU"));
                    self.log.borrow_mut().push(entry);
                    None
                }
            }
        }
        #[cfg(not(all(feature = "gpu", not(target_arch = "wasm32"))))]
        {
            let _ = (rhs, warm_start);
            entry.note = Some("this build has no GPU path".into());
            self.log.borrow_mut().push(entry);
            None
        }
    }
}
