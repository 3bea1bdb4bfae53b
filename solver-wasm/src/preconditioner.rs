//! Preconditioners for PCG on a symmetric positive definite CSR matrix: Jacobi, incomplete Cholesky
//! IC(0), and a sparse Cholesky factorization (faer) of the same or of a nearby matrix.
//!
//! Design note. Jacobi is the scipy baseline of the foundation issue (thousands of iterations on the
//! squared Laplacian). IC(0) keeps the lower triangle's pattern, so it costs one extra matrix's memory
//! and roughly halves to quarters the iteration count. The factorization preconditioner is faer's
//! supernodal/simplicial LL^T with its AMD ordering: of the same matrix it makes PCG converge in one or
//! two iterations (PCG then only certifies the residual); of a nearby matrix (the correspondence raises
//! a weight step by step) it is reused across steps and each step takes a handful of iterations.
//! faer was chosen over a hand-written supernodal Cholesky because it exists, is maintained and builds
//! for wasm32 (no BLAS, no threads with default features off).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use nalgebra_sparse::CsrMatrix;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Which preconditioner a solver builds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PreconditionerKind {
    /// Inverse of the diagonal.
    Jacobi,
    /// IC(0): Cholesky restricted to the lower triangle's sparsity, with a diagonal shift on breakdown.
    IncompleteCholesky,
    /// Exact sparse Cholesky (faer, AMD ordering) of the matrix it was built from.
    Cholesky,
}

impl PreconditionerKind {
    /// Every kind, weakest first.
    pub const ALL: [PreconditionerKind; 3] = [PreconditionerKind::Jacobi, PreconditionerKind::IncompleteCholesky, PreconditionerKind::Cholesky];

    /// A short name for tables and messages.
    pub fn name(self) -> &'static str {
        match self {
            PreconditionerKind::Jacobi => "jacobi",
            PreconditionerKind::IncompleteCholesky => "ic0",
            PreconditionerKind::Cholesky => "cholesky",
        }
    }
}

/// A built preconditioner `M ~ A`; `apply` computes `z = M^-1 r`.
#[derive(Debug, Clone)]
pub enum Preconditioner {
    /// `#n` inverse diagonal.
    Jacobi(Vec<f64>),
    IncompleteCholesky(IncompleteCholesky),
    Cholesky(SparseCholesky),
}

impl Preconditioner {
    /// Builds the preconditioner of `kind` for the square SPD matrix `a`.
    ///
    /// # Errors
    /// `Error::Input` when the matrix has a non-positive diagonal entry (Jacobi, IC(0)) or is not
    /// positive definite (Cholesky); `Error::Internal` when faer runs out of memory.
    pub fn new(a: &CsrMatrix<f64>, kind: PreconditionerKind) -> Result<Self> {
        match kind {
            PreconditionerKind::Jacobi => Ok(Preconditioner::Jacobi(inverse_diagonal(a)?)),
            PreconditionerKind::IncompleteCholesky => Ok(Preconditioner::IncompleteCholesky(IncompleteCholesky::new(a)?)),
            PreconditionerKind::Cholesky => Ok(Preconditioner::Cholesky(SparseCholesky::new(a)?)),
        }
    }

    /// Which kind this is.
    pub fn kind(&self) -> PreconditionerKind {
        match self {
            Preconditioner::Jacobi(_) => PreconditionerKind::Jacobi,
            Preconditioner::IncompleteCholesky(_) => PreconditionerKind::IncompleteCholesky,
            Preconditioner::Cholesky(_) => PreconditionerKind::Cholesky,
        }
    }

    /// `z = M^-1 r`; both have the matrix's size.
    pub fn apply(&self, r: &[f64], z: &mut [f64]) {
        match self {
            Preconditioner::Jacobi(inverse) => {
                for ((z, r), d) in z.iter_mut().zip(r).zip(inverse) {
                    *z = r * d;
                }
            }
            Preconditioner::IncompleteCholesky(ic) => ic.solve(r, z),
            Preconditioner::Cholesky(llt) => {
                z.copy_from_slice(r);
                llt.solve_in_place(z);
            }
        }
    }

    /// `z_c = M^-1 r_c` for several columns; a Cholesky factor solves them in one blocked sweep.
    pub fn apply_many(&self, r: &[&[f64]], z: &mut [&mut [f64]]) {
        match self {
            Preconditioner::Cholesky(llt) if r.len() > 1 => {
                let n = llt.size();
                let mut block: Vec<f64> = r.iter().flat_map(|c| c.iter().copied()).collect();
                llt.solve_block_in_place(&mut block, r.len());
                for (z, solved) in z.iter_mut().zip(block.chunks_exact(n.max(1))) {
                    z.copy_from_slice(solved);
                }
            }
            _ => {
                for (r, z) in r.iter().zip(z.iter_mut()) {
                    self.apply(r, z);
                }
            }
        }
    }
}

/// `1 / A_ii` for every row.
fn inverse_diagonal(a: &CsrMatrix<f64>) -> Result<Vec<f64>> {
    let d = crate::sparse::diagonal(a);
    d.iter()
        .enumerate()
        .map(|(i, &v)| if v > 0.0 && v.is_finite() { Ok(1.0 / v) } else { Err(Error::input(format!("diagonal entry {i} of the system is {v}; an SPD matrix needs > 0"))) })
        .collect()
}

/// IC(0): a lower-triangular `L` with the pattern of `A`'s lower triangle such that `L L^T ~ A`.
///
/// Breakdown (a pivot `<= 0`, possible for SPD matrices that are not M-matrices, such as the squared
/// Laplacian) is fixed as Manteuffel (1980) does: factor `A + alpha diag(A)` instead, with alpha
/// starting at 1e-3 and doubled until the factorization succeeds (at most 1e3, at which point the
/// matrix is nearly diagonal and must factor). `shift` records the alpha used (0 if none).
/// Measured (bench, tolerance 1e-8): doubling stops at 0.032 where x10 stopped at 0.1; eq. 1 went from
/// 1,710 to 1,278 iterations, SP04 w_c=0 from 5,141 to 5,566, SP04 w_c=1000 stayed at 83.
#[derive(Debug, Clone)]
pub struct IncompleteCholesky {
    /// `#n + 1` row offsets of `L` (CSR, columns ascending, diagonal last in each row).
    offsets: Vec<usize>,
    cols: Vec<usize>,
    values: Vec<f64>,
    /// The diagonal shift alpha that made the factorization succeed.
    pub shift: f64,
}

impl IncompleteCholesky {
    /// Factors the lower triangle of the square SPD matrix `a`.
    ///
    /// # Errors
    /// `Error::Input` when a diagonal entry is not positive or the shifted factorization still breaks
    /// down.
    pub fn new(a: &CsrMatrix<f64>) -> Result<Self> {
        let n = a.nrows();
        let lower = a.lower_triangle();
        let (offsets, cols, base_values) = lower.csr_data();
        // every row must end with its (positive) diagonal
        for i in 0..n {
            let end = offsets[i + 1];
            if end == offsets[i] || cols[end - 1] != i || base_values[end - 1].is_nan() || base_values[end - 1] <= 0.0 {
                let value = if end > offsets[i] && cols[end - 1] == i { base_values[end - 1] } else { 0.0 };
                return Err(Error::input(format!("diagonal entry {i} of the system is {value}; an SPD matrix needs > 0")));
            }
        }
        let mut shift = 0.0;
        loop {
            let mut values = base_values.to_vec();
            if shift > 0.0 {
                for i in 0..n {
                    values[offsets[i + 1] - 1] *= 1.0 + shift;
                }
            }
            if factor_in_place(offsets, cols, &mut values) {
                return Ok(Self { offsets: offsets.to_vec(), cols: cols.to_vec(), values, shift });
            }
            shift = if shift == 0.0 { 1e-3 } else { shift * 2.0 };
            if shift > 1e3 {
                return Err(Error::input("incomplete Cholesky broke down even with a diagonal shift of 1e3"));
            }
        }
    }

    /// `z = (L L^T)^-1 r`.
    pub fn solve(&self, r: &[f64], z: &mut [f64]) {
        let n = self.offsets.len() - 1;
        // forward: L y = r, row by row
        for i in 0..n {
            let (start, diag) = (self.offsets[i], self.offsets[i + 1] - 1);
            let mut sum = r[i];
            for k in start..diag {
                sum -= self.values[k] * z[self.cols[k]];
            }
            z[i] = sum / self.values[diag];
        }
        // backward: L^T z = y, scattering each solved entry into the earlier ones
        for i in (0..n).rev() {
            let (start, diag) = (self.offsets[i], self.offsets[i + 1] - 1);
            z[i] /= self.values[diag];
            let zi = z[i];
            for k in start..diag {
                z[self.cols[k]] -= self.values[k] * zi;
            }
        }
    }
}

/// Row-by-row IC(0) on a lower-triangular CSR pattern (diagonal last). Returns false on breakdown.
///
/// `L_ik = (A_ik - sum_{j<k} L_ij L_kj) / L_kk`, `L_ii = sqrt(A_ii - sum_{j<i} L_ij^2)`, where the sums
/// run over the pattern only: row i is scattered into a dense work row so that each product against
/// row k is one pass over row k.
fn factor_in_place(offsets: &[usize], cols: &[usize], values: &mut [f64]) -> bool {
    let n = offsets.len() - 1;
    let mut work = vec![0.0; n];
    for i in 0..n {
        let (start, diag) = (offsets[i], offsets[i + 1] - 1);
        for p in start..=diag {
            work[cols[p]] = values[p];
        }
        for p in start..diag {
            let k = cols[p];
            let (k_start, k_diag) = (offsets[k], offsets[k + 1] - 1);
            let mut sum = work[k];
            for q in k_start..k_diag {
                sum -= values[q] * work[cols[q]];
            }
            // work[j] for j < k is L_ij by now, zero off the pattern, so the product above is exact
            work[k] = sum / values[k_diag];
        }
        let mut pivot = work[i];
        for p in start..diag {
            pivot -= work[cols[p]] * work[cols[p]];
        }
        if !pivot.is_finite() || pivot <= 0.0 {
            return false;
        }
        work[i] = pivot.sqrt();
        for p in start..=diag {
            values[p] = work[cols[p]];
            work[cols[p]] = 0.0;
        }
    }
    true
}

/// Sparse LL^T of a symmetric positive definite CSR matrix (faer, AMD fill-reducing ordering).
///
/// The symbolic analysis is kept, so `refactor` with a matrix of the same pattern only redoes the
/// numeric factorization.
#[derive(Debug, Clone)]
pub struct SparseCholesky {
    symbolic: std::sync::Arc<SymbolicCholesky<usize>>,
    layout: CholeskyLayout,
    /// The factor's values, in `symbolic`'s layout.
    values: Vec<f64>,
    /// The pattern the symbolic analysis was made for (CSR row offsets and column indices).
    offsets: Vec<usize>,
    cols: Vec<usize>,
}

/// How faer lays out the factor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CholeskyLayout {
    /// faer chooses by the flop count: supernodal (dense blocks) for much fill, simplicial (column by
    /// column) for little.
    Chosen,
    /// Always simplicial: no dense kernels (in wasm faer's are scalar, and small blocks go through a
    /// generic product; see `correspondence`).
    Simplicial,
}

impl SparseCholesky {
    /// Analyses and factors `a` (square, symmetric; only its upper triangle in CSR terms is read),
    /// in the layout faer chooses.
    ///
    /// # Errors
    /// `Error::Input` when `a` is not square or not positive definite; `Error::Internal` when faer
    /// runs out of memory or indices overflow.
    pub fn new(a: &CsrMatrix<f64>) -> Result<Self> {
        Self::with_layout(a, CholeskyLayout::Chosen)
    }

    /// `new` in `layout`.
    ///
    /// # Errors
    /// As `new`.
    pub fn with_layout(a: &CsrMatrix<f64>, layout: CholeskyLayout) -> Result<Self> {
        let view = symmetric_view(a)?;
        let threshold = match layout {
            CholeskyLayout::Chosen => SupernodalThreshold::AUTO,
            CholeskyLayout::Simplicial => SupernodalThreshold::FORCE_SIMPLICIAL,
        };
        let params = CholeskySymbolicParams { supernodal_flop_ratio_threshold: threshold, ..Default::default() };
        let symbolic =
            factorize_symbolic_cholesky(view.symbolic(), Side::Lower, SymmetricOrdering::Amd, params).map_err(|e| Error::internal(format!("sparse Cholesky analysis: {e:?}")))?;
        let mut factor =
            Self { values: vec![0.0; symbolic.len_val()], symbolic: std::sync::Arc::new(symbolic), layout, offsets: a.row_offsets().to_vec(), cols: a.col_indices().to_vec() };
        factor.factor_values(view)?;
        Ok(factor)
    }

    /// Refactors with a new matrix, reusing the symbolic analysis when the pattern is the same (and
    /// analysing afresh when it is not).
    ///
    /// # Errors
    /// As `new`.
    pub fn refactor(&mut self, a: &CsrMatrix<f64>) -> Result<()> {
        if !self.has_pattern_of(a) {
            *self = Self::with_layout(a, self.layout)?;
            return Ok(());
        }
        self.factor_values(symmetric_view(a)?)
    }

    /// The numeric factorization of `view` (of the analysed pattern) into `values`.
    fn factor_values(&mut self, view: SparseColMatRef<'_, usize, f64>) -> Result<()> {
        let mut buffer = MemBuffer::try_new(self.symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()))
            .map_err(|e| Error::internal(format!("sparse Cholesky workspace: {e:?}")))?;
        self.symbolic
            .factorize_numeric_llt(&mut self.values, view, Side::Lower, LltRegularization::default(), Par::Seq, MemStack::new(&mut buffer), Default::default())
            .map(|_| ())
            .map_err(|_| {
                Error::input(
                    "the system matrix is not positive definite (sparse Cholesky met a non-positive pivot); \
                          fix at least one vertex per connected part",
                )
            })
    }

    /// True when `a` has exactly the sparsity pattern this factorization was analysed for.
    pub fn has_pattern_of(&self, a: &CsrMatrix<f64>) -> bool {
        a.row_offsets() == self.offsets.as_slice() && a.col_indices() == self.cols.as_slice()
    }

    /// Number of unknowns.
    pub fn size(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Solves `A x = b` in place (`b` becomes `x`).
    pub fn solve_in_place(&self, b: &mut [f64]) {
        self.solve_block_in_place(b, 1);
    }

    /// Solves `A X = B` in place for a column-major `#n x columns` block.
    pub fn solve_block_in_place(&self, block: &mut [f64], columns: usize) {
        let n = self.size();
        let mut buffer = MemBuffer::new(self.symbolic.solve_in_place_scratch::<f64>(columns, Par::Seq));
        LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(block, n, columns), Par::Seq, MemStack::new(&mut buffer));
    }

    /// Solves `A X = B` in place for several right-hand sides at once (one factor sweep for all).
    ///
    /// # Errors
    /// `Error::Internal` when a column has the wrong length.
    pub fn solve_columns_in_place(&self, columns: &mut [Vec<f64>]) -> Result<()> {
        let n = self.size();
        if let Some(bad) = columns.iter().position(|c| c.len() != n) {
            return Err(Error::internal(format!("rhs column {bad} has {} entries, the system {n}", columns[bad].len())));
        }
        let mut block: Vec<f64> = columns.iter().flatten().copied().collect();
        self.solve_block_in_place(&mut block, columns.len());
        for (column, solved) in columns.iter_mut().zip(block.chunks_exact(n.max(1))) {
            column.copy_from_slice(solved);
        }
        Ok(())
    }
}

/// A symmetric CSR matrix read as CSC (the same arrays describe `A^T = A`).
fn symmetric_view(a: &CsrMatrix<f64>) -> Result<SparseColMatRef<'_, usize, f64>> {
    if a.nrows() != a.ncols() {
        return Err(Error::input(format!("Cholesky of a {} x {} matrix: it must be square", a.nrows(), a.ncols())));
    }
    let (offsets, cols, values) = a.csr_data();
    // nalgebra-sparse guarantees sorted, in-range, duplicate-free indices: faer's invariants
    let symbolic = SymbolicSparseColMatRef::new_checked(a.nrows(), a.ncols(), offsets, None, cols);
    Ok(SparseColMatRef::new(symbolic, values))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pcg::{PcgOptions, SpdSolver};
    use crate::sparse::{mul_vector, Triplets};

    fn dense_to_csr(rows: &[[f64; 4]]) -> CsrMatrix<f64> {
        let mut t = Triplets::new(4, 4);
        for (r, row) in rows.iter().enumerate() {
            for (c, &v) in row.iter().enumerate() {
                if v != 0.0 {
                    t.push(r, c, v);
                }
            }
        }
        t.to_csr("test matrix").unwrap()
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn ic0_breakdown_on_kershaws_matrix_is_fixed_by_a_shift() {
        // Kershaw (1978): SPD, yet IC(0) meets a pivot of -5 in the last row
        let kershaw = dense_to_csr(&[[3.0, -2.0, 0.0, 2.0], [-2.0, 3.0, -2.0, 0.0], [0.0, -2.0, 3.0, -2.0], [2.0, 0.0, -2.0, 3.0]]);
        let ic = IncompleteCholesky::new(&kershaw).unwrap();
        assert!(ic.shift > 0.0);
        let solver = SpdSolver::new(kershaw.clone(), PreconditionerKind::IncompleteCholesky).unwrap().with_options(PcgOptions { tolerance: 1e-12, max_iterations: 50 });
        let b = [1.0, 2.0, -1.0, 0.5];
        let solution = solver.solve(&b, None).unwrap();
        let mut ax = [0.0; 4];
        mul_vector(&kershaw, &solution.x, &mut ax);
        assert!(ax.iter().zip(&b).all(|(a, b)| (a - b).abs() < 1e-10), "{ax:?}");
        // a well-behaved M-matrix needs no shift
        let laplace = dense_to_csr(&[[2.0, -1.0, 0.0, 0.0], [-1.0, 2.0, -1.0, 0.0], [0.0, -1.0, 2.0, -1.0], [0.0, 0.0, -1.0, 2.0]]);
        assert_eq!(IncompleteCholesky::new(&laplace).unwrap().shift, 0.0);
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn indefinite_or_zero_diagonal_matrices_are_refused() {
        let indefinite = dense_to_csr(&[[1.0, 2.0, 0.0, 0.0], [2.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]);
        assert!(matches!(Preconditioner::new(&indefinite, PreconditionerKind::Cholesky), Err(Error::Input(_))));
        let zero_diagonal = dense_to_csr(&[[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]);
        for kind in [PreconditionerKind::Jacobi, PreconditionerKind::IncompleteCholesky] {
            match Preconditioner::new(&zero_diagonal, kind) {
                Err(Error::Input(message)) => assert!(message.contains("diagonal entry 1"), "{message}"),
                other => panic!("{kind:?}: expected an input error, got {other:?}"),
            }
        }
    }
}
