//! Mixed-precision preconditioned CG on the GPU.
//!
//! The outer loop is iterative refinement in f64 on the CPU: `r = b - A x` with the f64 matrix, then
//! the GPU solves `A d = r / ||r||` in f32 by PCG to a loose relative tolerance (default 1e-4), and
//! `x += ||r|| d`. Each refinement gains about four digits, so three or four reach the CPU path's
//! 1e-8 on the true f64 residual, which is what `relative_residual` reports (the same measure as
//! `pcg.rs`). A refinement that stops gaining fails with `GpuError::NotConverged` (the caller falls
//! back to the CPU): f32 cannot resolve systems whose condition number approaches 1 / 6e-8 unless
//! the preconditioner carries the precision, as the host factorization does.
//!
//! Preconditioners (`GpuPreconditionerKind`):
//! - `Jacobi`: `z = D^-1 r` on the GPU. Cheap, but tens of thousands of iterations on the stages'
//!   fourth-order systems (the foundation issue's table).
//! - `Chebyshev { degree }`: `z = p(D^-1 A) D^-1 r`, the Chebyshev polynomial of `degree` for the
//!   interval `[lambda_max / 30, lambda_max]` of `D^-1 A` (Gershgorin bound), all on the GPU: CG
//!   iterations (and so global reductions and read-backs) fall by roughly the degree, the matrix
//!   products stay about the same.
//! - `Host`: the CPU's preconditioner (`preconditioner.rs`: IC(0) or the sparse Cholesky the stages
//!   build) applied to `r` every iteration, the matrix products and reductions on the GPU: the
//!   iteration count of the CPU PCG, at the price of one read-back and upload a iteration.

use nalgebra_sparse::CsrMatrix;

use super::{GpuContext, GpuError, GpuResult};
use crate::preconditioner::Preconditioner;
use crate::sparse::mul_vector;

const WG: usize = 256;
const SLOT_RZ: u32 = 0;
const SLOT_PAP: u32 = 1;
const SLOT_RZ_NEW: u32 = 2;
const SLOT_RR: u32 = 3;
const SLOT_COUNT: usize = 6;
const SCALARS: usize = 8;

/// The preconditioner of the f32 inner PCG.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GpuPreconditionerKind {
    Jacobi,
    Chebyshev {
        degree: u32,
    },
    /// The CPU preconditioner given to `GpuSystem::new`, applied per iteration.
    Host,
}

impl GpuPreconditionerKind {
    pub fn name(&self) -> String {
        match self {
            GpuPreconditionerKind::Jacobi => "jacobi".into(),
            GpuPreconditionerKind::Chebyshev { degree } => format!("chebyshev{degree}"),
            GpuPreconditionerKind::Host => "host".into(),
        }
    }
}

/// Options of a GPU solve.
#[derive(Debug, Clone, PartialEq)]
pub struct GpuPcgOptions {
    /// Target of the true f64 relative residual `||b - A x|| / ||b||`. Default 1e-8 (as `PcgOptions`).
    pub tolerance: f64,
    /// Relative residual each f32 inner solve stops at. Default 1e-4.
    pub inner_tolerance: f32,
    /// Cap on inner iterations over all refinements. Default 20,000.
    pub max_iterations: usize,
    /// Cap on refinements. Default 30.
    pub max_refinements: usize,
    /// GPU-only preconditioners read the residual back every this many iterations. Default 16.
    pub check_every: usize,
    /// An inner solve whose f32 residual has not halved for this many iterations returns what it
    /// has (f32 has run out of digits there); the refinement then judges the progress. Default 200.
    pub stagnation: usize,
}

impl Default for GpuPcgOptions {
    fn default() -> Self {
        Self { tolerance: 1e-8, inner_tolerance: 1e-4, max_iterations: 20_000, max_refinements: 30, check_every: 16, stagnation: 200 }
    }
}

/// One solved right-hand side.
#[derive(Debug, Clone, PartialEq)]
pub struct GpuSolution {
    pub x: Vec<f64>,
    /// Inner (f32 PCG) iterations over all refinements.
    pub iterations: usize,
    /// Refinements (outer f64 steps) taken.
    pub refinements: usize,
    /// Final true relative residual in f64.
    pub relative_residual: f64,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    n: u32,
    slot: u32,
    a: f32,
    b: f32,
}

/// A matrix uploaded with its preconditioner and the PCG's vectors and bind groups.
pub struct GpuSystem<'a> {
    context: &'a GpuContext,
    matrix: &'a CsrMatrix<f64>,
    host: Option<&'a Preconditioner>,
    kind: GpuPreconditionerKind,
    n: usize,
    grid: (u32, u32),
    r: wgpu::Buffer,
    z: wgpu::Buffer,
    p: wgpu::Buffer,
    x: wgpu::Buffer,
    az: wgpu::Buffer,
    scalars: wgpu::Buffer,
    pipelines: Pipelines,
    groups: Groups,
}

struct Pipelines {
    spmv: wgpu::ComputePipeline,
    dot: wgpu::ComputePipeline,
    reduce: wgpu::ComputePipeline,
    alpha: wgpu::ComputePipeline,
    beta: wgpu::ComputePipeline,
    update_xr: wgpu::ComputePipeline,
    update_p: wgpu::ComputePipeline,
    scale: wgpu::ComputePipeline,
    chebyshev: wgpu::ComputePipeline,
}

struct Groups {
    spmv_p: wgpu::BindGroup,
    spmv_z: wgpu::BindGroup,
    dot_p_ap: wgpu::BindGroup,
    dot_r_z: wgpu::BindGroup,
    dot_r_r: wgpu::BindGroup,
    reduce: [wgpu::BindGroup; 4],
    alpha: wgpu::BindGroup,
    beta: wgpu::BindGroup,
    update_xr: wgpu::BindGroup,
    update_p: wgpu::BindGroup,
    jacobi: wgpu::BindGroup,
    chebyshev: Vec<wgpu::BindGroup>,
    _keep: Vec<wgpu::Buffer>,
}

impl<'a> GpuSystem<'a> {
    /// Uploads `matrix` (square SPD, f64 kept for the refinement) and builds the `kind` preconditioner;
    /// `host` is the CPU preconditioner for `GpuPreconditionerKind::Host`.
    ///
    /// # Errors
    /// `GpuError::Input` for a non-square matrix, a non-positive diagonal or a missing host
    /// preconditioner; `GpuError::OutOfMemory` when a buffer exceeds the device's limits or
    /// allocation fails; `GpuError::Lost` on a device error.
    pub async fn new(context: &'a GpuContext, matrix: &'a CsrMatrix<f64>, kind: GpuPreconditionerKind, host: Option<&'a Preconditioner>) -> GpuResult<GpuSystem<'a>> {
        let n = matrix.nrows();
        if matrix.ncols() != n || n == 0 {
            return Err(GpuError::Input(format!("a {} x {} matrix: the GPU PCG needs a non-empty square one", n, matrix.ncols())));
        }
        if kind == GpuPreconditionerKind::Host && host.is_none() {
            return Err(GpuError::Input("the host preconditioner was not given".into()));
        }
        let diagonal = crate::sparse::diagonal(matrix);
        if let Some(i) = diagonal.iter().position(|&d| !(d > 0.0 && d.is_finite())) {
            return Err(GpuError::Input(format!("diagonal entry {i} of the system is {}; an SPD matrix needs > 0", diagonal[i])));
        }
        let inverse_diagonal: Vec<f32> = diagonal.iter().map(|&d| (1.0 / d) as f32).collect();
        let scope = context.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let (offsets, cols, vals) = matrix.csr_data();
        let offsets32: Vec<u32> = offsets.iter().map(|&o| o as u32).collect();
        let cols32: Vec<u32> = cols.iter().map(|&c| c as u32).collect();
        let vals32: Vec<f32> = vals.iter().map(|&v| v as f32).collect();
        if offsets[n] > u32::MAX as usize {
            return Err(GpuError::OutOfMemory(format!("{} nonzeros exceed the kernels' 32-bit indices", offsets[n])));
        }
        let row_offsets = context.storage("row offsets", &offsets32)?;
        let col_indices = context.storage("column indices", &cols32)?;
        let values = context.storage("matrix values", &vals32)?;
        drop((offsets32, cols32, vals32));
        let dinv = context.storage("inverse diagonal", &inverse_diagonal)?;
        let r = context.storage_zeroed("r", n)?;
        let z = context.storage_zeroed("z", n)?;
        let p = context.storage_zeroed("p", n)?;
        let ap = context.storage_zeroed("ap", n)?;
        let x = context.storage_zeroed("x", n)?;
        let az = context.storage_zeroed("az", n)?;
        let dir = context.storage_zeroed("chebyshev direction", n)?;
        let grid = context.grid(n, WG);
        let partial_count = grid.0 * grid.1;
        let partials = context.storage_zeroed("partials", partial_count as usize)?;
        let scalars = context.storage_zeroed("scalars", SCALARS)?;
        if let Some(e) = scope.pop().await {
            return Err(GpuError::OutOfMemory(format!("uploading a {n}-unknown system: {e}")));
        }

        let m = &context.linear;
        let pipelines = Pipelines {
            spmv: context.pipeline(m, "spmv"),
            dot: context.pipeline(m, "dot_partial"),
            reduce: context.pipeline(m, "reduce"),
            alpha: context.pipeline(m, "cg_alpha"),
            beta: context.pipeline(m, "cg_beta"),
            update_xr: context.pipeline(m, "update_xr"),
            update_p: context.pipeline(m, "update_p"),
            scale: context.pipeline(m, "scale"),
            chebyshev: context.pipeline(m, "chebyshev_step"),
        };
        let params = |slot: u32, a: f32, b: f32| context.uniform("params", &Params { n: n as u32, slot, a, b });
        let vector_params = params(0, 0.0, 0.0);
        let reduce_params: Vec<wgpu::Buffer> = (0..4).map(|slot| context.uniform("reduce params", &Params { n: partial_count, slot, a: 0.0, b: 0.0 })).collect();
        let pl = &pipelines;
        let bind = |pipeline: &wgpu::ComputePipeline, buffers: &[&wgpu::Buffer]| context.bind(pipeline, buffers);
        let coefficients = match kind {
            GpuPreconditionerKind::Chebyshev { degree } => chebyshev_coefficients(matrix, &diagonal, degree.max(1)),
            _ => Vec::new(),
        };
        let chebyshev_params: Vec<wgpu::Buffer> = coefficients.iter().map(|&(a, b)| params(0, a as f32, b as f32)).collect();
        let groups = Groups {
            spmv_p: bind(&pl.spmv, &[&vector_params, &row_offsets, &col_indices, &values, &p, &ap]),
            spmv_z: bind(&pl.spmv, &[&vector_params, &row_offsets, &col_indices, &values, &z, &az]),
            dot_p_ap: bind(&pl.dot, &[&vector_params, &p, &ap, &partials]),
            dot_r_z: bind(&pl.dot, &[&vector_params, &r, &z, &partials]),
            dot_r_r: bind(&pl.dot, &[&vector_params, &r, &r, &partials]),
            reduce: [0, 1, 2, 3].map(|s| bind(&pl.reduce, &[&reduce_params[s], &partials, &scalars])),
            alpha: context.bind(&pl.alpha, &[&vector_params, &scalars]),
            beta: context.bind(&pl.beta, &[&vector_params, &scalars]),
            update_xr: bind(&pl.update_xr, &[&vector_params, &scalars, &p, &ap, &x, &r]),
            update_p: bind(&pl.update_p, &[&vector_params, &scalars, &z, &p]),
            jacobi: bind(&pl.scale, &[&vector_params, &dinv, &r, &z]),
            chebyshev: chebyshev_params.iter().map(|u| bind(&pl.chebyshev, &[u, &dinv, &r, &az, &dir, &z])).collect(),
            _keep: vec![row_offsets, col_indices, values, dinv, ap, dir, partials, vector_params],
        };
        context.check("setting up the GPU system")?;
        Ok(GpuSystem { context, matrix, host, kind, n, grid, r, z, p, x, az, scalars, pipelines, groups })
    }

    /// Number of unknowns.
    pub fn size(&self) -> usize {
        self.n
    }

    /// Solves `A x = rhs` from `warm_start` (or zero) by f64 refinement around f32 GPU PCG solves.
    ///
    /// # Errors
    /// `GpuError::Input` for a wrong length or non-finite rhs; `GpuError::NotConverged` when the
    /// refinement stalls or a cap is hit; device errors as `new`.
    pub async fn solve(&self, rhs: &[f64], warm_start: Option<&[f64]>, options: &GpuPcgOptions) -> GpuResult<GpuSolution> {
        let n = self.n;
        if rhs.len() != n || warm_start.is_some_and(|w| w.len() != n) {
            return Err(GpuError::Input(format!("rhs of {} entries for {n} unknowns", rhs.len())));
        }
        if rhs.iter().chain(warm_start.unwrap_or(&[])).any(|v| !v.is_finite()) {
            return Err(GpuError::Input("the right-hand side or warm start is not finite".into()));
        }
        let rhs_norm = norm(rhs);
        let mut x = warm_start.map_or_else(|| vec![0.0; n], <[f64]>::to_vec);
        if rhs_norm == 0.0 {
            return Ok(GpuSolution { x: vec![0.0; n], iterations: 0, refinements: 0, relative_residual: 0.0 });
        }
        let mut r = residual(self.matrix, rhs, &x);
        let mut relative = norm(&r) / rhs_norm;
        let (mut iterations, mut refinements, mut stalls) = (0, 0, 0);
        while relative > options.tolerance {
            if refinements >= options.max_refinements || iterations >= options.max_iterations {
                return Err(GpuError::NotConverged(format!(
                    "relative residual {relative:.3e} after {refinements} refinements and {iterations} f32 iterations (tolerance {:.1e})",
                    options.tolerance
                )));
            }
            let scale = norm(&r);
            let r32: Vec<f32> = r.iter().map(|v| (v / scale) as f32).collect();
            let (d, taken) = self.inner(&r32, options, options.max_iterations - iterations).await?;
            iterations += taken;
            refinements += 1;
            for (x, d) in x.iter_mut().zip(&d) {
                *x += scale * f64::from(*d);
            }
            r = residual(self.matrix, rhs, &x);
            let next = norm(&r) / rhs_norm;
            if !next.is_finite() {
                return Err(GpuError::NotConverged(format!("the residual became {next} after refinement {refinements}")));
            }
            // a refinement that gains less than a factor 2, three times running: f32 is not enough
            stalls = if next > 0.5 * relative { stalls + 1 } else { 0 };
            if stalls >= 3 {
                return Err(GpuError::NotConverged(format!(
                    "iterative refinement stalled at relative residual {next:.3e} (tolerance {:.1e}); the system is too ill-conditioned for f32 with the {} preconditioner",
                    options.tolerance,
                    self.kind.name()
                )));
            }
            relative = next;
        }
        Ok(GpuSolution { x, iterations, refinements, relative_residual: relative })
    }

    /// `solve` for native callers.
    ///
    /// # Errors
    /// As `solve`.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn solve_blocking(&self, rhs: &[f64], warm_start: Option<&[f64]>, options: &GpuPcgOptions) -> GpuResult<GpuSolution> {
        pollster::block_on(self.solve(rhs, warm_start, options))
    }

    /// f32 PCG for `A d = r` (`||r|| = 1`) from zero to `options.inner_tolerance`; returns `d` and the
    /// iterations taken (at most `cap`).
    async fn inner(&self, r: &[f32], options: &GpuPcgOptions, cap: usize) -> GpuResult<(Vec<f32>, usize)> {
        let ctx = self.context;
        ctx.queue.write_buffer(&self.r, 0, bytemuck::cast_slice(r));
        if self.kind == GpuPreconditionerKind::Host {
            self.upload_host_z(r);
        }
        let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("pcg start") });
        encoder.clear_buffer(&self.x, 0, None);
        if self.kind != GpuPreconditionerKind::Host {
            self.precondition(&mut encoder);
        }
        encoder.copy_buffer_to_buffer(&self.z, 0, &self.p, 0, 4 * self.n as u64);
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            self.dot(&mut pass, &self.groups.dot_r_z, SLOT_RZ);
        }
        let target = options.inner_tolerance * options.inner_tolerance;
        ctx.queue.write_buffer(&self.scalars, 4 * SLOT_COUNT as u64, bytemuck::cast_slice(&[0.0f32, target]));
        ctx.queue.submit([encoder.finish()]);
        let mut taken = 0;
        let (mut best, mut improved_at) = (f32::INFINITY, 0);
        let mut stagnated = |rr: f32, taken: usize| {
            if rr < 0.5 * best {
                best = rr;
                improved_at = taken;
            }
            taken - improved_at > options.stagnation
        };
        let batch = if self.kind == GpuPreconditionerKind::Host { 1 } else { options.check_every.max(1) };
        while taken < cap {
            let steps = batch.min(cap - taken);
            let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("pcg steps") });
            for _ in 0..steps {
                self.step_first_half(&mut encoder);
                if self.kind != GpuPreconditionerKind::Host {
                    self.precondition(&mut encoder);
                    self.step_second_half(&mut encoder);
                }
            }
            ctx.queue.submit([encoder.finish()]);
            taken += steps;
            if self.kind == GpuPreconditionerKind::Host {
                let r_now: Vec<f32> = ctx.read_words(&self.r, 0, self.n).await?;
                let rr: f32 = r_now.iter().map(|v| v * v).sum();
                if !rr.is_finite() {
                    return Err(GpuError::NotConverged(format!("the f32 residual became {rr} at inner iteration {taken}")));
                }
                if rr <= target || stagnated(rr, taken) {
                    break;
                }
                self.upload_host_z(&r_now);
                let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("pcg host") });
                self.step_second_half(&mut encoder);
                ctx.queue.submit([encoder.finish()]);
            } else {
                let s: Vec<f32> = ctx.read_words(&self.scalars, 0, SCALARS).await?;
                let rr = s[SLOT_RR as usize];
                if !rr.is_finite() || !s[SLOT_RZ as usize].is_finite() {
                    return Err(GpuError::NotConverged(format!("the f32 recurrence became non-finite at inner iteration {taken}")));
                }
                if stagnated(rr, taken) {
                    break;
                }
                if rr <= target || s[SLOT_RZ as usize] <= 0.0 {
                    // the batch ran past the iteration that converged
                    taken = taken.min(s[SLOT_COUNT] as usize + 1);
                    break;
                }
            }
        }
        let d: Vec<f32> = ctx.read_words(&self.x, 0, self.n).await?;
        Ok((d, taken))
    }

    /// `z = M^-1 r` by the CPU preconditioner, uploaded.
    fn upload_host_z(&self, r: &[f32]) {
        let Some(host) = self.host else { return };
        let r64: Vec<f64> = r.iter().map(|&v| f64::from(v)).collect();
        let mut z = vec![0.0; self.n];
        host.apply(&r64, &mut z);
        let z32: Vec<f32> = z.iter().map(|&v| v as f32).collect();
        self.context.queue.write_buffer(&self.z, 0, bytemuck::cast_slice(&z32));
    }

    /// `ap = A p`, `alpha = rz / p.ap`, `x += alpha p`, `r -= alpha ap`.
    fn step_first_half(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        let (g, p) = (&self.groups, &self.pipelines);
        self.vector(&mut pass, &p.spmv, &g.spmv_p);
        self.dot(&mut pass, &g.dot_p_ap, SLOT_PAP);
        self.single(&mut pass, &p.alpha, &g.alpha);
        self.vector(&mut pass, &p.update_xr, &g.update_xr);
    }

    /// With `z = M^-1 r` in place: `rz_new`, `rr`, `beta`, `p = z + beta p`.
    fn step_second_half(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        let (g, p) = (&self.groups, &self.pipelines);
        self.dot(&mut pass, &g.dot_r_z, SLOT_RZ_NEW);
        self.dot(&mut pass, &g.dot_r_r, SLOT_RR);
        self.single(&mut pass, &p.beta, &g.beta);
        self.vector(&mut pass, &p.update_p, &g.update_p);
    }

    /// `z = M^-1 r` on the GPU (Jacobi or Chebyshev).
    fn precondition(&self, encoder: &mut wgpu::CommandEncoder) {
        let (g, p) = (&self.groups, &self.pipelines);
        match self.kind {
            GpuPreconditionerKind::Chebyshev { .. } => {
                encoder.clear_buffer(&self.z, 0, None);
                encoder.clear_buffer(&self.az, 0, None);
                let mut pass = encoder.begin_compute_pass(&Default::default());
                for (k, group) in g.chebyshev.iter().enumerate() {
                    if k > 0 {
                        self.vector(&mut pass, &p.spmv, &g.spmv_z);
                    }
                    self.vector(&mut pass, &p.chebyshev, group);
                }
            }
            _ => {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                self.vector(&mut pass, &p.scale, &g.jacobi);
            }
        }
    }

    fn vector(&self, pass: &mut wgpu::ComputePass, pipeline: &wgpu::ComputePipeline, group: &wgpu::BindGroup) {
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.dispatch_workgroups(self.grid.0, self.grid.1, 1);
    }

    fn single(&self, pass: &mut wgpu::ComputePass, pipeline: &wgpu::ComputePipeline, group: &wgpu::BindGroup) {
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.dispatch_workgroups(1, 1, 1);
    }

    fn dot(&self, pass: &mut wgpu::ComputePass, group: &wgpu::BindGroup, slot: u32) {
        self.vector(pass, &self.pipelines.dot, group);
        self.single(pass, &self.pipelines.reduce, &self.groups.reduce[slot as usize]);
    }
}

/// `(a_k, b_k)` of each Chebyshev step `dir = a_k D^-1 (r - A z) + b_k dir; z += dir` for the
/// interval `[lambda_max / 30, lambda_max]` of `D^-1 A`, `lambda_max` by Gershgorin
/// (`max_i sum_j |a_ij| / a_ii`), Saad, Iterative Methods, algorithm 12.1.
fn chebyshev_coefficients(matrix: &CsrMatrix<f64>, diagonal: &[f64], degree: u32) -> Vec<(f64, f64)> {
    let lambda_max = matrix.row_iter().zip(diagonal).map(|(row, d)| row.values().iter().map(|v| v.abs()).sum::<f64>() / d).fold(0.0, f64::max);
    let lambda_min = lambda_max / 30.0;
    let theta = 0.5 * (lambda_max + lambda_min);
    let delta = 0.5 * (lambda_max - lambda_min);
    let sigma = theta / delta;
    let mut rho = 1.0 / sigma;
    let mut out = vec![(1.0 / theta, 0.0)];
    for _ in 1..degree {
        let next = 1.0 / (2.0 * sigma - rho);
        out.push((2.0 * next / delta, next * rho));
        rho = next;
    }
    out
}

fn residual(matrix: &CsrMatrix<f64>, b: &[f64], x: &[f64]) -> Vec<f64> {
    let mut ax = vec![0.0; b.len()];
    mul_vector(matrix, x, &mut ax);
    b.iter().zip(&ax).map(|(b, ax)| b - ax).collect()
}

fn norm(a: &[f64]) -> f64 {
    a.iter().map(|v| v * v).sum::<f64>().sqrt()
}
