//! Preconditioned conjugate gradient for symmetric positive definite systems, and `SpdSolver`, the
//! "precompute once, solve many" object the stages keep per mesh or per marker set.
//!
//! Convergence is judged on the true relative residual `||b - A x|| / ||b||`: the recurrence's
//! residual drifts from the true one after thousands of iterations, so when it reports convergence the
//! true residual is computed, and if it is still above tolerance the recurrence restarts from it.

use std::rc::Rc;

use nalgebra_sparse::CsrMatrix;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::preconditioner::{Preconditioner, PreconditionerKind};
use crate::sparse::{check_finite, check_finite_vector, mul_vector, mul_vectors};

/// Options of a PCG solve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PcgOptions {
    /// Stop when `||b - A x|| / ||b||` falls to this. Default 1e-8.
    pub tolerance: f64,
    /// Fail with `Error::NotConverged` after this many iterations. Default 20,000 (enough for Jacobi
    /// on the squared Laplacian of a 13k-vertex body; IC(0) or Cholesky need far fewer).
    pub max_iterations: usize,
}

impl Default for PcgOptions {
    fn default() -> Self {
        Self { tolerance: 1e-8, max_iterations: 20_000 }
    }
}

/// One solved right-hand side.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// `#n` solution.
    pub x: Vec<f64>,
    /// PCG iterations taken (0 when the warm start or a zero rhs was already a solution).
    pub iterations: usize,
    /// Final true relative residual `||b - A x|| / ||b||` (0 for a zero rhs).
    pub relative_residual: f64,
}

/// Solves `A x = b` by PCG.
///
/// `matrix` is `#n x #n` SPD, `rhs` and `warm_start` (if given) have `#n` entries. A zero rhs gives the
/// zero solution. `system` names the system in errors.
///
/// # Errors
/// `Error::NonFinite` when the rhs, warm start or an iterate is NaN or infinite (the matrix is checked
/// by `SpdSolver::new`); `Error::NotConverged` after `options.max_iterations`; `Error::Input` when a
/// search direction has non-positive curvature (the matrix is not positive definite);
/// `Error::Internal` on a length mismatch.
pub fn pcg(matrix: &CsrMatrix<f64>, preconditioner: &Preconditioner, rhs: &[f64], warm_start: Option<&[f64]>, options: &PcgOptions, system: &str) -> Result<Solution> {
    let solutions = pcg_many(matrix, preconditioner, &[rhs], warm_start.map(|w| vec![w]).as_deref(), options, system)?;
    solutions.into_iter().next().ok_or_else(|| Error::internal(format!("{system}: PCG returned no solution")))
}

/// Solves `A x_c = b_c` for several right-hand sides at once (x, y, z columns), each column with its
/// own PCG recurrence but sharing every pass over the matrix and the preconditioner (one blocked
/// triangular sweep for a Cholesky preconditioner). Columns are named "`system` (column c)" in errors
/// when there is more than one.
///
/// # Errors
/// As `pcg`, for the first column that fails.
pub fn pcg_many(
    matrix: &CsrMatrix<f64>,
    preconditioner: &Preconditioner,
    rhs: &[&[f64]],
    warm_start: Option<&[&[f64]]>,
    options: &PcgOptions,
    system: &str,
) -> Result<Vec<Solution>> {
    let n = matrix.nrows();
    if rhs.iter().any(|b| b.len() != n) || warm_start.is_some_and(|w| w.len() != rhs.len() || w.iter().any(|x| x.len() != n)) {
        return Err(Error::internal(format!(
            "{system}: {} rhs columns of lengths {:?} (warm starts {:?}) for {n} unknowns",
            rhs.len(),
            rhs.iter().map(|b| b.len()).collect::<Vec<_>>(),
            warm_start.map(|w| w.iter().map(|x| x.len()).collect::<Vec<_>>())
        )));
    }
    let mut columns = Vec::with_capacity(rhs.len());
    for (c, &b) in rhs.iter().enumerate() {
        let name = if rhs.len() == 1 { system.to_string() } else { format!("{system} (column {c})") };
        check_finite_vector(b, &format!("{name}: right-hand side"))?;
        let warm = warm_start.map(|w| w[c]);
        if let Some(w) = warm {
            check_finite_vector(w, &format!("{name}: warm start"))?;
        }
        columns.push(Column::new(matrix, b, warm, options.tolerance, name));
    }
    loop {
        // r is the true residual of every column in CheckResidual here
        for column in columns.iter_mut().filter(|c| c.phase == Phase::CheckResidual) {
            let residual_norm = norm(&column.r);
            if !residual_norm.is_finite() {
                return Err(Error::NonFinite { what: format!("{}: residual after {} iterations", column.name, column.iterations) });
            }
            if residual_norm <= column.target {
                column.phase = Phase::Done;
            } else if column.iterations >= options.max_iterations {
                return Err(Error::NotConverged {
                    system: column.name.clone(),
                    iterations: column.iterations,
                    relative_residual: residual_norm / column.rhs_norm,
                    tolerance: options.tolerance,
                });
            } else {
                column.phase = Phase::Iterating;
            }
        }
        let mut active: Vec<&mut Column> = columns.iter_mut().filter(|c| c.phase == Phase::Iterating).collect();
        if active.is_empty() {
            break;
        }
        // (re)start the recurrence from the true residual
        precondition(preconditioner, &mut active);
        for column in active.iter_mut() {
            column.p.copy_from_slice(&column.z);
            column.rz = dot(&column.r, &column.z);
        }
        while !active.is_empty() {
            multiply(matrix, &mut active, Product::DirectionCurvature);
            for column in active.iter_mut() {
                column.step(options.max_iterations)?;
            }
            active.retain(|c| c.phase == Phase::Iterating);
            precondition(preconditioner, &mut active);
            for column in active.iter_mut() {
                let rz_next = dot(&column.r, &column.z);
                let beta = rz_next / column.rz;
                column.rz = rz_next;
                for (p, z) in column.p.iter_mut().zip(&column.z) {
                    *p = z + beta * *p;
                }
            }
        }
        let mut pending: Vec<&mut Column> = columns.iter_mut().filter(|c| c.phase == Phase::CheckResidual).collect();
        multiply(matrix, &mut pending, Product::Residual);
        for column in pending.iter_mut() {
            for (r, b) in column.r.iter_mut().zip(column.rhs) {
                *r = b - *r;
            }
        }
    }
    Ok(columns
        .into_iter()
        .map(|c| {
            let relative_residual = if c.rhs_norm > 0.0 { norm(&c.r) / c.rhs_norm } else { 0.0 };
            Solution { x: c.x, iterations: c.iterations, relative_residual }
        })
        .collect())
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// `r` holds the true residual `b - A x`, to be compared with the tolerance.
    CheckResidual,
    Iterating,
    Done,
}

/// One right-hand side's PCG state (`#n` vectors).
struct Column<'a> {
    name: String,
    rhs: &'a [f64],
    rhs_norm: f64,
    /// `tolerance * ||b||`.
    target: f64,
    x: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    ap: Vec<f64>,
    rz: f64,
    iterations: usize,
    phase: Phase,
}

impl<'a> Column<'a> {
    fn new(matrix: &CsrMatrix<f64>, rhs: &'a [f64], warm: Option<&[f64]>, tolerance: f64, name: String) -> Self {
        let n = rhs.len();
        let rhs_norm = norm(rhs);
        let (x, r, phase) = if rhs_norm == 0.0 {
            (vec![0.0; n], vec![0.0; n], Phase::Done)
        } else if let Some(w) = warm {
            let mut r = vec![0.0; n];
            mul_vector(matrix, w, &mut r);
            r.iter_mut().zip(rhs).for_each(|(r, b)| *r = b - *r);
            (w.to_vec(), r, Phase::CheckResidual)
        } else {
            (vec![0.0; n], rhs.to_vec(), Phase::CheckResidual)
        };
        Self { name, rhs, rhs_norm, target: tolerance * rhs_norm, x, r, z: vec![0.0; n], p: vec![0.0; n], ap: vec![0.0; n], rz: 0.0, iterations: 0, phase }
    }

    /// One CG step along `p` with `ap = A p` computed; leaves the iteration (for a true-residual
    /// check) when the recurrence's residual reaches the target or the cap is hit.
    fn step(&mut self, max_iterations: usize) -> Result<()> {
        let curvature = dot(&self.p, &self.ap);
        if !curvature.is_finite() || !self.rz.is_finite() {
            return Err(Error::NonFinite { what: format!("{}: PCG iterate {}", self.name, self.iterations) });
        }
        if curvature <= 0.0 {
            return Err(Error::input(format!("{}: the matrix is not positive definite (p^T A p = {curvature:.3e} at iteration {})", self.name, self.iterations)));
        }
        let alpha = self.rz / curvature;
        axpy(alpha, &self.p, &mut self.x);
        axpy(-alpha, &self.ap, &mut self.r);
        self.iterations += 1;
        if norm(&self.r) <= self.target || self.iterations >= max_iterations {
            self.phase = Phase::CheckResidual;
        }
        Ok(())
    }
}

#[derive(Clone, Copy)]
enum Product {
    /// `ap = A p`
    DirectionCurvature,
    /// `r = A x` (the caller subtracts it from `b`)
    Residual,
}

/// One pass over the matrix for every column.
fn multiply(matrix: &CsrMatrix<f64>, columns: &mut [&mut Column], product: Product) {
    let (inputs, mut outputs): (Vec<&[f64]>, Vec<&mut [f64]>) = columns
        .iter_mut()
        .map(|c| match product {
            Product::DirectionCurvature => (c.p.as_slice(), c.ap.as_mut_slice()),
            Product::Residual => (c.x.as_slice(), c.r.as_mut_slice()),
        })
        .unzip();
    mul_vectors(matrix, &inputs, &mut outputs);
}

/// `z = M^-1 r` for every column, in one call to the preconditioner.
fn precondition(preconditioner: &Preconditioner, columns: &mut [&mut Column]) {
    let (r, mut z): (Vec<&[f64]>, Vec<&mut [f64]>) = columns.iter_mut().map(|c| (c.r.as_slice(), c.z.as_mut_slice())).unzip();
    preconditioner.apply_many(&r, &mut z);
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// `y += alpha x`.
fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += alpha * x;
    }
}

/// Somewhere other than this PCG to solve a system (a solve context's GPU route, `solve_context`).
pub trait SolveRoute: std::fmt::Debug {
    /// Solves one system per column of `rhs`, or returns `None` to have the CPU PCG solve it.
    fn solve(&self, solver: &SpdSolver, rhs: &[&[f64]], warm_start: Option<&[&[f64]]>) -> Option<Result<Vec<Solution>>>;
}

/// A symmetric positive definite system with its preconditioner built once, solved for many
/// right-hand sides (x, y, z columns; successive iterations of a stage).
#[derive(Debug, Clone)]
pub struct SpdSolver {
    matrix: CsrMatrix<f64>,
    preconditioner: Preconditioner,
    options: PcgOptions,
    name: String,
    /// Where solves go first (`routed`); none: this PCG.
    route: Option<Rc<dyn SolveRoute>>,
}

impl SpdSolver {
    /// Checks `matrix` (square, finite) and builds its preconditioner. Default `PcgOptions`; the
    /// system is called "linear system" in errors until `named`.
    ///
    /// # Errors
    /// `Error::NonFinite` naming a bad entry; `Error::Input` when the matrix is not square or the
    /// preconditioner finds it not positive definite.
    pub fn new(matrix: CsrMatrix<f64>, kind: PreconditionerKind) -> Result<Self> {
        Self::with_preconditioner(matrix, &|matrix| Preconditioner::new(matrix, kind))
    }

    /// `new` with the preconditioner `build` makes of the checked matrix (a Cholesky factor in a
    /// chosen layout, say).
    ///
    /// # Errors
    /// As `new`, and what `build` returns.
    pub fn with_preconditioner(matrix: CsrMatrix<f64>, build: &dyn Fn(&CsrMatrix<f64>) -> Result<Preconditioner>) -> Result<Self> {
        let name = "linear system".to_string();
        if matrix.nrows() != matrix.ncols() {
            return Err(Error::input(format!("{name}: a {} x {} matrix is not square", matrix.nrows(), matrix.ncols())));
        }
        check_finite(&matrix, &name)?;
        let preconditioner = build(&matrix)?;
        Ok(Self { matrix, preconditioner, options: PcgOptions::default(), name, route: None })
    }

    /// Sends every later solve to `route` first (the solve context's; `SolveContext::adopt`).
    pub fn routed(mut self, route: Rc<dyn SolveRoute>) -> Self {
        self.route = Some(route);
        self
    }

    /// Sets the options used by every later solve.
    pub fn with_options(mut self, options: PcgOptions) -> Self {
        self.options = options;
        self
    }

    /// Names the system in error messages ("scale field", "correspondence step 3").
    pub fn named(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The `#n x #n` matrix.
    pub fn matrix(&self) -> &CsrMatrix<f64> {
        &self.matrix
    }

    /// The preconditioner in use.
    pub fn preconditioner(&self) -> &Preconditioner {
        &self.preconditioner
    }

    /// The options in use.
    pub fn options(&self) -> &PcgOptions {
        &self.options
    }

    /// The name used in error messages.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of unknowns.
    pub fn size(&self) -> usize {
        self.matrix.nrows()
    }

    /// Solves `A x = rhs` (#n), starting from `warm_start` (#n) if given.
    ///
    /// # Errors
    /// As `pcg`.
    pub fn solve(&self, rhs: &[f64], warm_start: Option<&[f64]>) -> Result<Solution> {
        if let Some(solved) = self.route.as_ref().and_then(|route| route.solve(self, &[rhs], warm_start.map(|w| vec![w]).as_deref())) {
            return solved.and_then(|s| s.into_iter().next().ok_or_else(|| Error::internal(format!("{}: the solve route returned no solution", self.name))));
        }
        pcg(&self.matrix, &self.preconditioner, rhs, warm_start, &self.options, &self.name)
    }

    /// Solves one system per rhs column (e.g. x, y, z), each with its warm start column if given,
    /// sharing the passes over the matrix and preconditioner (`pcg_many`).
    ///
    /// # Errors
    /// As `pcg`, naming the column; `Error::Internal` when the warm starts are not one per column.
    pub fn solve_many(&self, rhs: &[Vec<f64>], warm_start: Option<&[Vec<f64>]>) -> Result<Vec<Solution>> {
        let rhs: Vec<&[f64]> = rhs.iter().map(Vec::as_slice).collect();
        let warm: Option<Vec<&[f64]>> = warm_start.map(|w| w.iter().map(Vec::as_slice).collect());
        if let Some(solved) = self.route.as_ref().and_then(|route| route.solve(self, &rhs, warm.as_deref())) {
            return solved;
        }
        pcg_many(&self.matrix, &self.preconditioner, &rhs, warm.as_deref(), &self.options, &self.name)
    }

    /// Replaces the matrix and rebuilds the preconditioner for it. A Cholesky preconditioner whose
    /// pattern matches keeps its symbolic analysis (AMD ordering, elimination tree) and only refactors.
    ///
    /// # Errors
    /// As `new`; on error the solver keeps its previous matrix.
    pub fn refactor(&mut self, matrix: CsrMatrix<f64>) -> Result<()> {
        self.check_replacement(&matrix)?;
        match &mut self.preconditioner {
            Preconditioner::Cholesky(llt) => llt.refactor(&matrix)?,
            other => *other = Preconditioner::new(&matrix, other.kind())?,
        }
        self.matrix = matrix;
        Ok(())
    }

    /// Replaces the matrix but keeps the current preconditioner (built from an earlier, nearby
    /// matrix of the same size): cheaper than `refactor` when the matrix changes a little per step.
    ///
    /// # Errors
    /// `Error::Input` when the size changes; `Error::NonFinite` naming a bad entry.
    pub fn replace_matrix_keep_preconditioner(&mut self, matrix: CsrMatrix<f64>) -> Result<()> {
        self.check_replacement(&matrix)?;
        self.matrix = matrix;
        Ok(())
    }

    fn check_replacement(&self, matrix: &CsrMatrix<f64>) -> Result<()> {
        if matrix.nrows() != self.size() || matrix.ncols() != self.size() {
            return Err(Error::input(format!("{}: replacement matrix is {} x {}, the system has {} unknowns", self.name, matrix.nrows(), matrix.ncols(), self.size())));
        }
        check_finite(matrix, &self.name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sparse::Triplets;

    /// Deterministic xorshift generator in [-1, 1).
    struct Random(u64);

    impl Random {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// A random sparse SPD matrix `B^T B + shift I` as (CSR, dense row-major).
    fn random_spd(n: usize, random: &mut Random) -> (CsrMatrix<f64>, Vec<f64>) {
        let mut b = Triplets::new(n, n);
        for i in 0..n {
            b.push(i, i, 1.0 + random.next().abs());
            for _ in 0..3 {
                let j = ((random.next() + 1.0) * 0.5 * n as f64) as usize % n;
                b.push(i, j, random.next());
            }
        }
        let b = b.to_csr("B").unwrap();
        let a = crate::sparse::add_diagonal(&crate::sparse::normal_matrix(&b, None).unwrap(), &vec![0.01; n]).unwrap();
        let mut dense = vec![0.0; n * n];
        for (r, c, v) in a.triplet_iter() {
            dense[r * n + c] = *v;
        }
        (a, dense)
    }

    /// Dense Cholesky solve of a row-major SPD matrix (the test's reference).
    fn dense_solve(mut a: Vec<f64>, n: usize, b: &[f64]) -> Vec<f64> {
        for j in 0..n {
            for k in 0..j {
                let l = a[j * n + k];
                for i in j..n {
                    a[i * n + j] -= a[i * n + k] * l;
                }
            }
            let d = a[j * n + j].sqrt();
            for i in j..n {
                a[i * n + j] /= d;
            }
        }
        let mut y = b.to_vec();
        for i in 0..n {
            for k in 0..i {
                y[i] -= a[i * n + k] * y[k];
            }
            y[i] /= a[i * n + i];
        }
        for i in (0..n).rev() {
            for k in i + 1..n {
                y[i] -= a[k * n + i] * y[k];
            }
            y[i] /= a[i * n + i];
        }
        y
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn pcg_agrees_with_a_dense_solve_on_random_spd_systems() {
        let mut random = Random(0x9e3779b97f4a7c15);
        for n in [1, 5, 40, 120] {
            let (a, dense) = random_spd(n, &mut random);
            let rhs: Vec<Vec<f64>> = (0..3).map(|_| (0..n).map(|_| random.next()).collect()).collect();
            let options = PcgOptions { tolerance: 1e-12, ..PcgOptions::default() };
            for kind in PreconditionerKind::ALL {
                let solver = SpdSolver::new(a.clone(), kind).unwrap().with_options(options.clone());
                let solutions = solver.solve_many(&rhs, None).unwrap();
                for (b, solution) in rhs.iter().zip(&solutions) {
                    let reference = dense_solve(dense.clone(), n, b);
                    let error = solution.x.iter().zip(&reference).map(|(x, r)| (x - r).abs()).fold(0.0, f64::max);
                    let scale = reference.iter().map(|r| r.abs()).fold(1e-300, f64::max);
                    assert!(error / scale < 1e-8, "n {n} {kind:?}: error {error:e}");
                    assert!(solution.relative_residual <= 1e-12);
                }
            }
        }
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn warm_start_zero_rhs_and_iteration_cap() {
        let mut random = Random(7);
        let (a, dense) = random_spd(60, &mut random);
        let b: Vec<f64> = (0..60).map(|_| random.next()).collect();
        let solver = SpdSolver::new(a, PreconditionerKind::Jacobi).unwrap().named("test system");
        let zero = solver.solve(&vec![0.0; 60], None).unwrap();
        assert_eq!((zero.iterations, zero.relative_residual), (0, 0.0));
        assert!(zero.x.iter().all(|&v| v == 0.0));
        // starting from the solution takes no iterations
        let exact = dense_solve(dense, 60, &b);
        assert_eq!(solver.solve(&b, Some(&exact)).unwrap().iterations, 0);
        let capped = solver.with_options(PcgOptions { tolerance: 1e-12, max_iterations: 2 });
        match capped.solve(&b, None) {
            Err(Error::NotConverged { system, iterations, relative_residual, tolerance }) => {
                assert_eq!((system.as_str(), iterations, tolerance), ("test system", 2, 1e-12));
                assert!(relative_residual > 1e-12);
            }
            other => panic!("expected NotConverged, got {other:?}"),
        }
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn blocked_columns_match_single_solves() {
        let mut random = Random(5);
        let (a, _) = random_spd(50, &mut random);
        let b: Vec<f64> = (0..50).map(|_| random.next()).collect();
        let c: Vec<f64> = (0..50).map(|_| 10.0 * random.next()).collect();
        for kind in PreconditionerKind::ALL {
            let solver = SpdSolver::new(a.clone(), kind).unwrap().named("block");
            let together = solver.solve_many(&[b.clone(), vec![0.0; 50], c.clone()], None).unwrap();
            assert_eq!(together[1].iterations, 0);
            for (single, joint) in [solver.solve(&b, None).unwrap(), solver.solve(&c, None).unwrap()].iter().zip([&together[0], &together[2]]) {
                assert_eq!(single.iterations, joint.iterations, "{kind:?}");
                assert!(single.x.iter().zip(&joint.x).all(|(s, j)| (s - j).abs() <= 1e-12 * (1.0 + s.abs())));
            }
            // a column that cannot converge is named
            let capped = solver.clone().with_options(PcgOptions { tolerance: 1e-300, max_iterations: 1 });
            match capped.solve_many(&[vec![0.0; 50], c.clone()], None) {
                Err(Error::NotConverged { system, .. }) => assert_eq!(system, "block (column 1)"),
                other => panic!("expected NotConverged, got {other:?}"),
            }
        }
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn nan_input_gives_non_finite() {
        let mut random = Random(11);
        let (a, _) = random_spd(20, &mut random);
        let solver = SpdSolver::new(a.clone(), PreconditionerKind::IncompleteCholesky).unwrap();
        let mut b = vec![1.0; 20];
        b[3] = f64::NAN;
        assert!(matches!(solver.solve(&b, None), Err(Error::NonFinite { what }) if what.contains("entry 3")));
        let mut warm = vec![0.0; 20];
        warm[5] = f64::INFINITY;
        assert!(matches!(solver.solve(&[1.0; 20], Some(&warm)), Err(Error::NonFinite { .. })));
        let mut bad = a;
        bad.values_mut()[0] = f64::NAN;
        assert!(matches!(SpdSolver::new(bad, PreconditionerKind::Jacobi), Err(Error::NonFinite { .. })));
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn refactor_keeps_the_pattern_and_a_lagged_factor_still_converges() {
        let mut random = Random(23);
        let (a, _) = random_spd(80, &mut random);
        let b: Vec<f64> = (0..80).map(|_| random.next()).collect();
        let mut solver = SpdSolver::new(a.clone(), PreconditionerKind::Cholesky).unwrap();
        assert!(solver.solve(&b, None).unwrap().iterations <= 2);
        let mut heavier = a.clone();
        heavier.values_mut().iter_mut().for_each(|v| *v *= 1.5);
        let diagonal = crate::sparse::diagonal(&a);
        let nearby = crate::sparse::add_diagonal(&heavier, &diagonal).unwrap();
        solver.replace_matrix_keep_preconditioner(nearby.clone()).unwrap();
        let lagged = solver.solve(&b, None).unwrap();
        assert!(lagged.relative_residual <= 1e-8 && lagged.iterations > 2 && lagged.iterations < 40, "{}", lagged.iterations);
        solver.refactor(nearby).unwrap();
        assert!(solver.solve(&b, None).unwrap().iterations <= 2);
        assert!(solver.refactor(CsrMatrix::identity(3)).is_err());
    }
}
