//! The benchmark systems of the foundation issue, built from the shipped meshes, and a runner that
//! solves each with every preconditioner and with a direct sparse Cholesky (faer) as the baseline.
//!
//! The systems stand for the stages' real solves (same operators, sizes and weights), with
//! right-hand sides made from the mesh coordinates:
//! 1. scale field eq. 1 on the body: `U^T U` (umbrella operator), three horizontal loops fixed;
//! 2. the same with the harmonic (cotangent) Laplacian `-L`;
//! 3. SP04 correspondence: smoothness 1.0 over adjacent triangle pairs + identity 0.001, 20 markers
//!    fixed, closest-point weight 0;
//! 4. the same with closest-point weight 1000 on every vertex;
//! 5. garment transfer eq. 2 on the shirt: `G^T G` to per-triangle targets, one weak anchor;
//! 6. texture eq. 4 on the shirt's UV wedges: edge springs + 0.1 I.
//!
//! Timing goes through a `now_ms` clock so the same code runs natively (`Instant`) and in wasm
//! (`performance.now`).

use glam::{DMat3, DVec3};
use nalgebra_sparse::CsrMatrix;
use serde::{Deserialize, Serialize};

use crate::deformation_gradient::{deformation_gradient_operator, edge_adjacent_triangle_pairs, gradient_targets, smoothness_operator};
use crate::error::{Error, Result};
use crate::laplacian::{cotangent_laplacian, graph_laplacian, umbrella_operator, unique_edges};
use crate::mesh::Mesh;
use crate::pcg::{PcgOptions, SpdSolver};
use crate::preconditioner::{Preconditioner, PreconditionerKind, SparseCholesky};
use crate::sparse::{add_diagonal, linear_combination, mul_vector, normal_matrix, normal_rhs, FixedSplit};

/// One SPD system with its right-hand-side columns.
#[derive(Debug, Clone)]
pub struct BenchSystem {
    pub name: String,
    /// `#n x #n` symmetric positive definite.
    pub matrix: CsrMatrix<f64>,
    /// Right-hand sides, each `#n` (x, y, z columns, or one for a scalar field).
    pub rhs: Vec<Vec<f64>>,
}

/// Vertices fixed per loop of the scale-field systems (three loops: ~300 fixed).
const LOOP_VERTICES: usize = 100;
/// Markers fixed in the correspondence systems.
const MARKER_COUNT: usize = 20;

/// Builds the six systems from the body (makehuman_base.obj) and the shirt (shirt.obj) file bytes.
///
/// # Errors
/// `Error::Input` when a file does not parse, the shirt has no UVs, or a mesh is too small for the
/// fixed vertices; the operators' errors otherwise.
pub fn bench_systems(body_obj: &[u8], shirt_obj: &[u8]) -> Result<Vec<BenchSystem>> {
    let body = load(body_obj, "makehuman_base")?;
    let shirt = load(shirt_obj, "shirt")?;
    Ok(vec![
        scale_field_system(&body, false)?,
        scale_field_system(&body, true)?,
        correspondence_system(&body, 0.0)?,
        correspondence_system(&body, 1000.0)?,
        garment_system(&shirt)?,
        texture_system(&shirt)?,
    ])
}

/// Parses and welds an OBJ file.
///
/// # Errors
/// The importer's and welder's errors.
pub fn load(bytes: &[u8], name: &str) -> Result<Mesh> {
    crate::weld::weld(crate::obj::read_obj(bytes, name)?, name)
}

/// Eq. 1 (`harmonic: false`: `U^T U`, umbrella operator) or its harmonic variant (`-L`, cotangent),
/// with the vertices nearest three horizontal planes through the torso fixed to scales 1.0, 1.3, 0.8.
///
/// # Errors
/// `Error::Input` for a mesh with fewer than 300 vertices; the operators' errors.
pub fn scale_field_system(mesh: &Mesh, harmonic: bool) -> Result<BenchSystem> {
    let n = mesh.vertex_count();
    let q = if harmonic { cotangent_laplacian(&mesh.positions, &mesh.triangles)? * -1.0 } else { normal_matrix(&umbrella_operator(n, &mesh.triangles)?, None)? };
    let (lo, hi) = mesh.bounding_box();
    let mut fixed = Vec::new();
    let mut values = Vec::new();
    for (height, scale) in [(0.50, 1.0), (0.60, 1.3), (0.70, 0.8)] {
        let plane_y = lo.y + height * (hi.y - lo.y);
        let mut by_distance: Vec<usize> = (0..n).filter(|v| !fixed.contains(v)).collect();
        if by_distance.len() < LOOP_VERTICES {
            return Err(Error::input(format!("{}: {n} vertices are too few for three fixed loops", mesh.name)));
        }
        by_distance.sort_by(|&a, &b| (mesh.positions[a].y - plane_y).abs().total_cmp(&(mesh.positions[b].y - plane_y).abs()));
        fixed.extend_from_slice(&by_distance[..LOOP_VERTICES]);
        values.extend(std::iter::repeat_n(scale, LOOP_VERTICES));
    }
    let split = FixedSplit::new(&q, &fixed)?;
    let rhs = split.reduced_rhs(&vec![0.0; n], &values)?;
    let name = if harmonic { "harmonic scale (cotangent)" } else { "scale field eq.1 (L^T L)" };
    Ok(BenchSystem { name: name.to_string(), matrix: split.free_matrix, rhs: vec![rhs] })
}

/// The body pulled towards a mildly non-rigid shape (marker and closest-point targets).
fn target_shape(p: DVec3) -> DVec3 {
    DVec3::new(1.08 * p.x, 0.96 * p.y + 0.01 * p.x * p.x, 1.05 * p.z)
}

/// SP04 correspondence normal equations on `#V + #F` unknowns: smoothness 1.0 + identity 0.001 +
/// `closest_point_weight` on every vertex, 20 markers fixed at `target_shape`.
///
/// # Errors
/// The operators' errors.
pub fn correspondence_system(mesh: &Mesh, closest_point_weight: f64) -> Result<BenchSystem> {
    let (smoothness_weight, identity_weight) = (1.0, 0.001);
    let n = mesh.vertex_count();
    let g = deformation_gradient_operator(&mesh.positions, &mesh.triangles)?;
    let smooth = smoothness_operator(&g, &edge_adjacent_triangle_pairs(&mesh.triangles))?;
    let mut q = linear_combination(smoothness_weight, &normal_matrix(&smooth, None)?, identity_weight, &normal_matrix(&g, None)?)?;
    let unknowns = g.ncols();
    if closest_point_weight > 0.0 {
        let mut weights = vec![0.0; unknowns];
        weights[..n].fill(closest_point_weight);
        q = add_diagonal(&q, &weights)?;
    }
    let identity = gradient_targets(&vec![DMat3::IDENTITY; mesh.triangle_count()]);
    let markers: Vec<usize> = (0..MARKER_COUNT).map(|k| (2 * k + 1) * n / (2 * MARKER_COUNT)).collect();
    let split = FixedSplit::new(&q, &markers)?;
    let mut rhs = Vec::with_capacity(3);
    for (r, identity_targets) in identity.iter().enumerate() {
        let mut b = normal_rhs(&g, None, identity_targets)?;
        for (v, b) in b.iter_mut().enumerate().take(n) {
            *b = identity_weight * *b + closest_point_weight * target_shape(mesh.positions[v])[r];
        }
        for b in b.iter_mut().skip(n) {
            *b *= identity_weight;
        }
        let fixed_values: Vec<f64> = markers.iter().map(|&v| target_shape(mesh.positions[v])[r]).collect();
        rhs.push(split.reduced_rhs(&b, &fixed_values)?);
    }
    Ok(BenchSystem { name: format!("SP04 correspondence w_c={closest_point_weight}"), matrix: split.free_matrix, rhs })
}

/// Eq. 2 on a garment: `sum_j ||T_j - S_j||^2` over `#V + #F` unknowns with targets `S_j` (a twist
/// about the vertical axis growing with height, scaled 1.05), plus a weak anchor on vertex 0 (weight
/// 1e-3 of the mean diagonal) that removes the translation null space.
///
/// # Errors
/// The operators' errors.
pub fn garment_system(mesh: &Mesh) -> Result<BenchSystem> {
    let g = deformation_gradient_operator(&mesh.positions, &mesh.triangles)?;
    let (lo, hi) = mesh.bounding_box();
    let targets: Vec<DMat3> = mesh
        .triangles
        .iter()
        .map(|t| {
            let centroid_y = t.iter().map(|&v| mesh.positions[v as usize].y).sum::<f64>() / 3.0;
            let angle = 0.4 * (centroid_y - lo.y) / (hi.y - lo.y).max(f64::MIN_POSITIVE);
            DMat3::from_rotation_y(angle) * 1.05
        })
        .collect();
    let q = normal_matrix(&g, None)?;
    let diagonal = crate::sparse::diagonal(&q);
    let anchor_weight = 1e-3 * diagonal.iter().sum::<f64>() / diagonal.len().max(1) as f64;
    let mut anchor = vec![0.0; q.nrows()];
    anchor[0] = anchor_weight;
    let q = add_diagonal(&q, &anchor)?;
    let b = gradient_targets(&targets);
    let rhs = (0..3)
        .map(|r| {
            let mut column = normal_rhs(&g, None, &b[r])?;
            column[0] += anchor_weight * mesh.positions[0][r];
            Ok(column)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(BenchSystem { name: "garment eq.2 (shirt)".to_string(), matrix: q, rhs })
}

/// Eq. 4 on a garment's UV wedges: springs `-L` over UV edges + 0.1 I, pulling each edge to 1.1 times
/// its UV vector while damped towards the original UVs (u and v columns).
///
/// # Errors
/// `Error::Input` when the mesh has no UVs.
pub fn texture_system(mesh: &Mesh) -> Result<BenchSystem> {
    if !mesh.has_uvs() {
        return Err(Error::input(format!("{}: the texture system needs UVs", mesh.name)));
    }
    let lambda = 0.1;
    let wedges = mesh.uvs.len();
    let springs = graph_laplacian(wedges, &unique_edges(wedges, &mesh.triangle_uvs)?)? * -1.0;
    let q = add_diagonal(&springs, &vec![lambda; wedges])?;
    let mut rhs = Vec::with_capacity(2);
    for c in 0..2 {
        let uv: Vec<f64> = mesh.uvs.iter().map(|w| w[c]).collect();
        let mut stretched = vec![0.0; wedges];
        mul_vector(&springs, &uv, &mut stretched);
        rhs.push(stretched.iter().zip(&uv).map(|(s, u)| 1.1 * s + lambda * u).collect());
    }
    Ok(BenchSystem { name: "texture eq.4 (shirt UVs)".to_string(), matrix: q, rhs })
}

/// Options of `run_benchmarks`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BenchOptions {
    /// Runs per measurement; the median is reported. Default 5.
    pub runs: usize,
    /// Relative residual every solve must reach. Default 1e-8.
    pub tolerance: f64,
    /// PCG iteration cap; a solve that hits it is reported as not converged. Default 50,000.
    pub max_iterations: usize,
    /// Stop repeating a measurement once its runs took this long in all (it still runs once).
    /// Default 10,000 ms, so the slow Jacobi solves run once.
    pub budget_ms: f64,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self { runs: 5, tolerance: 1e-8, max_iterations: 50_000, budget_ms: 10_000.0 }
    }
}

/// One preconditioner on one system.
#[derive(Debug, Clone, Serialize)]
pub struct PcgReport {
    pub preconditioner: PreconditionerKind,
    /// Median time to build the preconditioner.
    pub setup_ms: f64,
    /// Median time to solve every rhs column.
    pub solve_ms: f64,
    /// `setup_ms + solve_ms`.
    pub total_ms: f64,
    /// Largest iteration count over the columns.
    pub iterations: usize,
    /// Largest final relative residual over the columns.
    pub relative_residual: f64,
    pub runs: usize,
    /// The diagonal shift alpha IC(0) needed to avoid breakdown (0: none); `None` for other kinds.
    pub ic0_shift: Option<f64>,
    /// The error when a solve failed (then the times are those of the failing run).
    pub error: Option<String>,
}

/// The direct baseline: faer sparse Cholesky, factor and solve timed apart.
#[derive(Debug, Clone, Serialize)]
pub struct DirectReport {
    pub factor_ms: f64,
    /// Median time to solve every rhs column (one blocked triangular sweep).
    pub solve_ms: f64,
    /// Largest relative residual over the columns.
    pub relative_residual: f64,
    pub runs: usize,
}

/// One system's results.
#[derive(Debug, Clone, Serialize)]
pub struct SystemReport {
    pub system: String,
    pub unknowns: usize,
    pub nnz: usize,
    pub columns: usize,
    pub pcg: Vec<PcgReport>,
    pub direct: Option<DirectReport>,
    /// The converged preconditioner with the smallest `total_ms`.
    pub best_preconditioner: Option<PreconditionerKind>,
    /// Its `total_ms / (factor_ms + solve_ms)` of the direct solve.
    pub best_over_direct: Option<f64>,
    /// Its `solve_ms / direct solve_ms`: the ratio when the setup is reused across solves.
    pub best_solve_over_direct_solve: Option<f64>,
}

/// Every system's results.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    pub tolerance: f64,
    pub systems: Vec<SystemReport>,
}

/// Runs every system with each preconditioner and with the direct Cholesky.
///
/// `now_ms` is a monotonic clock in milliseconds. Failures of a solve are reported in the table, not
/// returned, so one bad system does not hide the others.
pub fn run_benchmarks(systems: &[BenchSystem], options: &BenchOptions, now_ms: &dyn Fn() -> f64) -> BenchReport {
    let reports = systems.iter().map(|system| run_system(system, options, now_ms)).collect();
    BenchReport { tolerance: options.tolerance, systems: reports }
}

/// `bench_systems` then `run_benchmarks`: the one call the native runner and the wasm API make.
///
/// # Errors
/// As `bench_systems`.
pub fn run_benchmark_suite(body_obj: &[u8], shirt_obj: &[u8], options: &BenchOptions, now_ms: &dyn Fn() -> f64) -> Result<BenchReport> {
    Ok(run_benchmarks(&bench_systems(body_obj, shirt_obj)?, options, now_ms))
}

fn run_system(system: &BenchSystem, options: &BenchOptions, now_ms: &dyn Fn() -> f64) -> SystemReport {
    let pcg_options = PcgOptions { tolerance: options.tolerance, max_iterations: options.max_iterations };
    let pcg: Vec<PcgReport> = PreconditionerKind::ALL.iter().map(|&kind| run_pcg(system, kind, &pcg_options, options, now_ms)).collect();
    let direct = run_direct(system, options, now_ms).ok();
    let best = pcg.iter().filter(|p| p.error.is_none()).min_by(|a, b| a.total_ms.total_cmp(&b.total_ms));
    let (best_over_direct, best_solve_over_direct_solve) = match (best, &direct) {
        (Some(best), Some(direct)) => (Some(best.total_ms / (direct.factor_ms + direct.solve_ms)), Some(best.solve_ms / direct.solve_ms)),
        _ => (None, None),
    };
    SystemReport {
        system: system.name.clone(),
        unknowns: system.matrix.nrows(),
        nnz: system.matrix.nnz(),
        columns: system.rhs.len(),
        best_preconditioner: best.map(|b| b.preconditioner),
        pcg,
        direct,
        best_over_direct,
        best_solve_over_direct_solve,
    }
}

fn run_pcg(system: &BenchSystem, kind: PreconditionerKind, pcg_options: &PcgOptions, options: &BenchOptions, now_ms: &dyn Fn() -> f64) -> PcgReport {
    let (mut setups, mut solves) = (Vec::new(), Vec::new());
    let (mut iterations, mut relative_residual) = (0, 0.0);
    let mut ic0_shift = None;
    let started = now_ms();
    while setups.len() < options.runs.max(1) && (setups.is_empty() || now_ms() - started < options.budget_ms) {
        let t0 = now_ms();
        let solver = SpdSolver::new(system.matrix.clone(), kind).map(|s| s.with_options(pcg_options.clone()).named(system.name.clone()));
        let t1 = now_ms();
        if let Ok(Preconditioner::IncompleteCholesky(ic)) = solver.as_ref().map(SpdSolver::preconditioner) {
            ic0_shift = Some(ic.shift);
        }
        let result = solver.and_then(|s| s.solve_many(&system.rhs, None));
        let t2 = now_ms();
        setups.push(t1 - t0);
        solves.push(t2 - t1);
        match result {
            Ok(solutions) => {
                iterations = solutions.iter().map(|s| s.iterations).max().unwrap_or(0);
                relative_residual = solutions.iter().map(|s| s.relative_residual).fold(0.0, f64::max);
            }
            Err(error) => {
                if let Error::NotConverged { iterations: i, relative_residual: r, .. } = &error {
                    (iterations, relative_residual) = (*i, *r);
                }
                let error = Some(error.to_string());
                return PcgReport { ic0_shift, ..report(kind, &setups, &solves, iterations, relative_residual, error) };
            }
        }
    }
    PcgReport { ic0_shift, ..report(kind, &setups, &solves, iterations, relative_residual, None) }
}

fn report(kind: PreconditionerKind, setups: &[f64], solves: &[f64], iterations: usize, relative_residual: f64, error: Option<String>) -> PcgReport {
    let (setup_ms, solve_ms) = (median(setups), median(solves));
    PcgReport { preconditioner: kind, setup_ms, solve_ms, total_ms: setup_ms + solve_ms, iterations, relative_residual, runs: setups.len(), ic0_shift: None, error }
}

/// The direct baseline on one system: faer's sparse Cholesky factored and every column solved, median
/// of `options.runs` (within `options.budget_ms`).
///
/// # Errors
/// The factorization's errors (a matrix that is not positive definite).
pub fn run_direct(system: &BenchSystem, options: &BenchOptions, now_ms: &dyn Fn() -> f64) -> Result<DirectReport> {
    let (mut factors, mut solves) = (Vec::new(), Vec::new());
    let mut solution = Vec::new();
    let started = now_ms();
    while factors.len() < options.runs.max(1) && (factors.is_empty() || now_ms() - started < options.budget_ms) {
        let t0 = now_ms();
        let llt = SparseCholesky::new(&system.matrix)?;
        let t1 = now_ms();
        solution = system.rhs.clone();
        llt.solve_columns_in_place(&mut solution)?;
        let t2 = now_ms();
        factors.push(t1 - t0);
        solves.push(t2 - t1);
    }
    let relative_residual = system.rhs.iter().zip(&solution).map(|(b, x)| relative_residual(&system.matrix, b, x)).fold(0.0, f64::max);
    Ok(DirectReport { factor_ms: median(&factors), solve_ms: median(&solves), relative_residual, runs: factors.len() })
}

/// `||b - A x|| / ||b||` (0 for a zero `b`).
pub fn relative_residual(matrix: &CsrMatrix<f64>, b: &[f64], x: &[f64]) -> f64 {
    let mut ax = vec![0.0; b.len()];
    mul_vector(matrix, x, &mut ax);
    let residual: f64 = b.iter().zip(&ax).map(|(b, ax)| (b - ax) * (b - ax)).sum::<f64>().sqrt();
    let norm: f64 = b.iter().map(|b| b * b).sum::<f64>().sqrt();
    if norm > 0.0 {
        residual / norm
    } else {
        0.0
    }
}

fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    match sorted.len() {
        0 => f64::NAN,
        len if len % 2 == 1 => sorted[len / 2],
        len => 0.5 * (sorted[len / 2 - 1] + sorted[len / 2]),
    }
}

/// A plain-text table of a report (one row per system and solver).
pub fn format_table(report: &BenchReport) -> String {
    let mut out = format!(
        "{:<30} {:>8} {:>9} {:>3} | {:<9} {:>10} {:>10} {:>10} {:>7} {:>9}\n",
        "system", "unknowns", "nnz", "rhs", "solver", "setup ms", "solve ms", "total ms", "iters", "residual"
    );
    for s in &report.systems {
        let head = format!("{:<30} {:>8} {:>9} {:>3}", s.system, s.unknowns, s.nnz, s.columns);
        let blank = " ".repeat(head.len());
        for (k, p) in s.pcg.iter().enumerate() {
            let shift = match p.ic0_shift {
                Some(alpha) if alpha > 0.0 => format!(" (shift {alpha:.0e})"),
                _ => String::new(),
            };
            let status = if p.error.is_some() { " NOT CONVERGED" } else { "" };
            out += &format!(
                "{} | {:<9} {:>10.2} {:>10.2} {:>10.2} {:>7} {:>9.2e}{shift}{status}\n",
                if k == 0 { &head } else { &blank },
                p.preconditioner.name(),
                p.setup_ms,
                p.solve_ms,
                p.total_ms,
                p.iterations,
                p.relative_residual
            );
        }
        match &s.direct {
            Some(d) => {
                out +=
                    &format!("{blank} | {:<9} {:>10.2} {:>10.2} {:>10.2} {:>7} {:>9.2e}\n", "direct", d.factor_ms, d.solve_ms, d.factor_ms + d.solve_ms, "-", d.relative_residual);
            }
            None => out += &format!("{blank} | direct    failed\n"),
        }
        if let (Some(best), Some(ratio), Some(solve_ratio)) = (s.best_preconditioner, s.best_over_direct, s.best_solve_over_direct_solve) {
            out += &format!("{blank} | best PCG ({}) / direct: {ratio:.2}x total, {solve_ratio:.2}x solve only\n", best.name());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pcg::PcgOptions;

    const BODY: &[u8] = include_bytes!("../../public/assets/human/makehuman_base.obj");
    const SHIRT: &[u8] = include_bytes!("../../public/assets/garments/shirt.obj");

    fn is_symmetric(m: &CsrMatrix<f64>) -> bool {
        let t = m.transpose();
        let scale = m.values().iter().fold(0.0f64, |a, v| a.max(v.abs()));
        m.row_offsets() == t.row_offsets() && m.col_indices() == t.col_indices() && m.values().iter().zip(t.values()).all(|(a, b)| (a - b).abs() <= 1e-12 * scale)
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn body_laplacian_system_reaches_1e_10_and_stronger_preconditioners_need_fewer_iterations() {
        let body = load(BODY, "makehuman_base").unwrap();
        let system = scale_field_system(&body, true).unwrap();
        println!("harmonic scale system: {} unknowns, {} nonzeros", system.matrix.nrows(), system.matrix.nnz());
        let options = PcgOptions { tolerance: 1e-10, max_iterations: 20_000 };
        let mut counts = Vec::new();
        for kind in PreconditionerKind::ALL {
            let solver = SpdSolver::new(system.matrix.clone(), kind).unwrap().with_options(options.clone());
            let solution = solver.solve(&system.rhs[0], None).unwrap();
            assert!(solution.relative_residual <= 1e-10);
            assert!(relative_residual(&system.matrix, &system.rhs[0], &solution.x) <= 1e-10);
            println!("{:>9}: {} iterations, relative residual {:.2e}", kind.name(), solution.iterations, solution.relative_residual);
            counts.push(solution.iterations);
        }
        assert!(counts[1] < counts[0] && counts[2] < counts[1], "jacobi, ic0, cholesky: {counts:?}");
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn bench_systems_have_the_issue_sizes_and_are_symmetric() {
        let body = load(BODY, "makehuman_base").unwrap();
        let shirt = load(SHIRT, "shirt").unwrap();
        let scale = scale_field_system(&body, false).unwrap();
        assert_eq!(scale.matrix.nrows(), body.vertex_count() - 3 * LOOP_VERTICES);
        let garment = garment_system(&shirt).unwrap();
        assert_eq!(garment.matrix.nrows(), shirt.vertex_count() + shirt.triangle_count());
        let texture = texture_system(&shirt).unwrap();
        assert_eq!(texture.matrix.nrows(), shirt.uvs.len());
        for system in [&scale, &garment, &texture] {
            println!("{}: {} unknowns", system.name, system.matrix.nrows());
            assert!(is_symmetric(&system.matrix), "{}", system.name);
        }
        let correspondence = correspondence_system(&body, 1000.0).unwrap();
        println!("{}: {} unknowns", correspondence.name, correspondence.matrix.nrows());
        assert_eq!(correspondence.matrix.nrows(), body.vertex_count() + body.triangle_count() - MARKER_COUNT);
        assert!(is_symmetric(&correspondence.matrix));
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn runner_reports_every_solver_on_the_small_systems() {
        let shirt = load(SHIRT, "shirt").unwrap();
        let systems = vec![garment_system(&shirt).unwrap(), texture_system(&shirt).unwrap()];
        let ticks = std::cell::Cell::new(0.0);
        let clock = || {
            ticks.set(ticks.get() + 1.0);
            ticks.get()
        };
        let options = BenchOptions { runs: 2, ..BenchOptions::default() };
        let report = run_benchmarks(&systems, &options, &clock);
        for s in &report.systems {
            assert_eq!(s.pcg.len(), 3);
            for p in &s.pcg {
                assert!(p.error.is_none() && p.relative_residual <= 1e-8 && p.runs == 2, "{}: {p:?}", s.system);
            }
            let direct = s.direct.as_ref().unwrap();
            assert!(direct.relative_residual <= 1e-8, "{}: direct residual {}", s.system, direct.relative_residual);
            assert!(s.best_over_direct.is_some_and(f64::is_finite));
        }
        let table = format_table(&report);
        assert!(table.contains("garment eq.2") && table.contains("direct"));
        assert!(serde_json::to_string(&report).unwrap().contains("\"incomplete_cholesky\""));
    }
}
