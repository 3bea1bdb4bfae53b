//! The GPU half of a solve context's route (`solve_context`), natively: an open device and the
//! solve of an `SpdSolver`'s system on it (mixed precision, the solver's own preconditioner applied
//! on the host, the solver's tolerance). The choice of backend and the log of where each solve ran
//! are `solve_context`'s.

use super::pcg::{GpuPcgOptions, GpuPreconditionerKind, GpuSystem};
use super::{GpuContext, GpuOptions, GpuResult};
use crate::pcg::{Solution, SpdSolver};

/// An open GPU device for the stages' solves.
pub struct GpuRoute {
    context: GpuContext,
}

/// What one routed solve did on the GPU.
pub struct GpuSolved {
    pub solutions: Vec<Solution>,
    /// Inner f32 iterations over the columns.
    pub iterations: usize,
    /// Most f64 refinements of a column.
    pub refinements: usize,
}

impl GpuRoute {
    /// Opens a device.
    ///
    /// # Errors
    /// As `GpuContext::new`: no adapter, a device that fails to open.
    pub fn open(options: &GpuOptions) -> GpuResult<GpuRoute> {
        Ok(GpuRoute { context: GpuContext::new_blocking(options)? })
    }

    /// "name (backend, device type)".
    pub fn adapter_name(&self) -> &str {
        &self.context.adapter_name
    }

    /// A software adapter (lavapipe, SwiftShader, WARP).
    pub fn software(&self) -> bool {
        self.context.software
    }

    /// Solves every column of `rhs` with `solver`'s matrix, preconditioner and tolerance.
    ///
    /// # Errors
    /// A device failure (lost, out of memory, validation) or a solve that does not converge.
    pub fn solve(&self, solver: &SpdSolver, rhs: &[&[f64]], warm_start: Option<&[&[f64]]>) -> GpuResult<GpuSolved> {
        let options = GpuPcgOptions { tolerance: solver.options().tolerance, max_iterations: solver.options().max_iterations, ..Default::default() };
        let system = pollster::block_on(GpuSystem::new(&self.context, solver.matrix(), GpuPreconditionerKind::Host, Some(solver.preconditioner())))?;
        let solved = rhs.iter().enumerate().map(|(c, b)| system.solve_blocking(b, warm_start.map(|w| w[c]), &options)).collect::<GpuResult<Vec<_>>>()?;
        Ok(GpuSolved {
            iterations: solved.iter().map(|s| s.iterations).sum(),
            refinements: solved.iter().map(|s| s.refinements).max().unwrap_or(0),
            solutions: solved.into_iter().map(|s| Solution { x: s.x, iterations: s.iterations, relative_residual: s.relative_residual }).collect(),
        })
    }
}
