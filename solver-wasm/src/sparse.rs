//! Sparse matrices of the core: triplet assembly into CSR, normal products `A^T W A`, and the split
//! of a system into free and fixed unknowns.
//!
//! Storage is nalgebra-sparse's `CsrMatrix<f64>` (rows sorted, no duplicates). The products call
//! nalgebra-sparse's own `spmm`; only the matrix-vector product is written here, because PCG spends
//! nearly all its time in it and a plain loop over the three CSR arrays is the fastest form on both
//! targets (no allocation, no dimension checks inside the loop).

use nalgebra_sparse::{CooMatrix, CsrMatrix};

use crate::error::{Error, Result};

/// Entries `(row, column, value)` of a matrix being assembled; duplicates are summed.
#[derive(Debug, Clone)]
pub struct Triplets {
    nrows: usize,
    ncols: usize,
    rows: Vec<usize>,
    cols: Vec<usize>,
    values: Vec<f64>,
}

impl Triplets {
    /// An empty `nrows x ncols` matrix.
    pub fn new(nrows: usize, ncols: usize) -> Self {
        Self { nrows, ncols, rows: Vec::new(), cols: Vec::new(), values: Vec::new() }
    }

    /// An empty matrix with room for `capacity` entries.
    pub fn with_capacity(nrows: usize, ncols: usize, capacity: usize) -> Self {
        Self { nrows, ncols, rows: Vec::with_capacity(capacity), cols: Vec::with_capacity(capacity), values: Vec::with_capacity(capacity) }
    }

    /// Adds `value` at `(row, col)`; checked when the matrix is built.
    pub fn push(&mut self, row: usize, col: usize, value: f64) {
        self.rows.push(row);
        self.cols.push(col);
        self.values.push(value);
    }

    /// Appends every entry of `other` (same shape).
    pub fn extend(&mut self, other: &Triplets) {
        self.rows.extend_from_slice(&other.rows);
        self.cols.extend_from_slice(&other.cols);
        self.values.extend_from_slice(&other.values);
    }

    /// Number of entries pushed so far (duplicates counted).
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Every entry pushed so far, `(row, col, value)`, duplicates separate.
    pub fn iter(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        self.rows.iter().zip(&self.cols).zip(&self.values).map(|((&r, &c), &v)| (r, c, v))
    }

    /// True when nothing was pushed.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Sums duplicates into a CSR matrix.
    ///
    /// # Errors
    /// `Error::NonFinite` naming the first non-finite entry and its row and column; `Error::Internal`
    /// for an index outside the matrix (the assembling stage has a bug).
    pub fn to_csr(&self, what: &str) -> Result<CsrMatrix<f64>> {
        for k in 0..self.values.len() {
            let (row, col, value) = (self.rows[k], self.cols[k], self.values[k]);
            if row >= self.nrows || col >= self.ncols {
                return Err(Error::internal(format!("{what}: entry ({row}, {col}) lies outside the {} x {} matrix", self.nrows, self.ncols)));
            }
            if !value.is_finite() {
                return Err(Error::NonFinite { what: format!("{what}: entry ({row}, {col}) is {value}") });
            }
        }
        let coo =
            CooMatrix::try_from_triplets(self.nrows, self.ncols, self.rows.clone(), self.cols.clone(), self.values.clone()).map_err(|e| Error::internal(format!("{what}: {e}")))?;
        Ok(CsrMatrix::from(&coo))
    }
}

/// Checks that every stored entry is finite.
///
/// # Errors
/// `Error::NonFinite` naming the first bad entry's row and column.
pub fn check_finite(matrix: &CsrMatrix<f64>, what: &str) -> Result<()> {
    match matrix.triplet_iter().find(|(_, _, v)| !v.is_finite()) {
        Some((row, col, value)) => Err(Error::NonFinite { what: format!("{what}: matrix entry ({row}, {col}) is {value}") }),
        None => Ok(()),
    }
}

/// Checks that every value of a vector is finite.
///
/// # Errors
/// `Error::NonFinite` naming the first bad index.
pub fn check_finite_vector(values: &[f64], what: &str) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(Error::NonFinite { what: format!("{what}: entry {i} is {}", values[i]) }),
        None => Ok(()),
    }
}

/// `y = A x` for a CSR matrix; `x` has `A.ncols()` entries and `y` has `A.nrows()`.
///
/// Shapes are the caller's invariant (checked once when a solver is built, not in the hot loop).
pub fn mul_vector(matrix: &CsrMatrix<f64>, x: &[f64], y: &mut [f64]) {
    let (offsets, cols, values) = matrix.csr_data();
    for (row, out) in y.iter_mut().enumerate() {
        let range = offsets[row]..offsets[row + 1];
        let mut sum = 0.0;
        for (&col, &value) in cols[range.clone()].iter().zip(&values[range]) {
            sum += value * x[col];
        }
        *out = sum;
    }
}

/// `y_c = A x_c` for several vectors in one pass over the matrix (the pass is what costs: the matrix
/// is read from memory once instead of once per vector).
pub fn mul_vectors(matrix: &CsrMatrix<f64>, xs: &[&[f64]], ys: &mut [&mut [f64]]) {
    let (offsets, cols, values) = matrix.csr_data();
    for row in 0..matrix.nrows() {
        let range = offsets[row]..offsets[row + 1];
        let (row_cols, row_values) = (&cols[range.clone()], &values[range]);
        for (x, y) in xs.iter().zip(ys.iter_mut()) {
            let mut sum = 0.0;
            for (&col, &value) in row_cols.iter().zip(row_values) {
                sum += value * x[col];
            }
            y[row] = sum;
        }
    }
}

/// `A^T y` for a CSR matrix: `y` has `A.nrows()` entries, the result `A.ncols()`.
///
/// # Errors
/// `Error::Internal` when the lengths do not match.
pub fn transpose_mul_vector(matrix: &CsrMatrix<f64>, y: &[f64]) -> Result<Vec<f64>> {
    if y.len() != matrix.nrows() {
        return Err(Error::internal(format!("A^T y: y has {} entries, A has {} rows", y.len(), matrix.nrows())));
    }
    let mut out = vec![0.0; matrix.ncols()];
    for (row, lane) in matrix.row_iter().zip(y) {
        for (&col, &value) in row.col_indices().iter().zip(row.values()) {
            out[col] += value * lane;
        }
    }
    Ok(out)
}

/// The normal matrix `A^T W A` (`#cols x #cols`, symmetric) of a least-squares term `||W^1/2 (A x - b)||^2`
/// with one weight per row of `A`; `weights: None` means `W = I`.
///
/// # Errors
/// `Error::Internal` when `weights` does not have one entry per row.
pub fn normal_matrix(a: &CsrMatrix<f64>, weights: Option<&[f64]>) -> Result<CsrMatrix<f64>> {
    let weighted = scale_rows(a, weights)?;
    Ok(&a.transpose() * &weighted)
}

/// The right-hand side `A^T W b` that goes with `normal_matrix`; `b` has one entry per row of `A`.
///
/// # Errors
/// `Error::Internal` when `b` or `weights` does not have one entry per row.
pub fn normal_rhs(a: &CsrMatrix<f64>, weights: Option<&[f64]>, b: &[f64]) -> Result<Vec<f64>> {
    match weights {
        None => transpose_mul_vector(a, b),
        Some(w) => {
            if w.len() != b.len() {
                return Err(Error::internal(format!("A^T W b: {} weights for {} rows", w.len(), b.len())));
            }
            let weighted: Vec<f64> = w.iter().zip(b).map(|(w, b)| w * b).collect();
            transpose_mul_vector(a, &weighted)
        }
    }
}

/// `W A`: each row of `A` scaled by its weight (`None`: a copy of `A`).
fn scale_rows(a: &CsrMatrix<f64>, weights: Option<&[f64]>) -> Result<CsrMatrix<f64>> {
    let mut scaled = a.clone();
    if let Some(w) = weights {
        if w.len() != a.nrows() {
            return Err(Error::internal(format!("{} row weights for a matrix of {} rows", w.len(), a.nrows())));
        }
        for (mut row, &weight) in scaled.row_iter_mut().zip(w) {
            row.values_mut().iter_mut().for_each(|v| *v *= weight);
        }
    }
    Ok(scaled)
}

/// `alpha A + beta B` for two matrices of one shape.
///
/// # Errors
/// `Error::Internal` when the shapes differ.
pub fn linear_combination(alpha: f64, a: &CsrMatrix<f64>, beta: f64, b: &CsrMatrix<f64>) -> Result<CsrMatrix<f64>> {
    if a.nrows() != b.nrows() || a.ncols() != b.ncols() {
        return Err(Error::internal(format!("sum of a {} x {} and a {} x {} matrix", a.nrows(), a.ncols(), b.nrows(), b.ncols())));
    }
    Ok(&(a * alpha) + &(b * beta))
}

/// `A + diag(d)` for a square matrix, keeping every existing entry.
///
/// # Errors
/// `Error::Internal` when `A` is not square or `d` has the wrong length.
pub fn add_diagonal(a: &CsrMatrix<f64>, diagonal: &[f64]) -> Result<CsrMatrix<f64>> {
    if a.nrows() != a.ncols() || diagonal.len() != a.nrows() {
        return Err(Error::internal(format!("adding a diagonal of {} to a {} x {} matrix", diagonal.len(), a.nrows(), a.ncols())));
    }
    let mut triplets = Triplets::with_capacity(a.nrows(), a.ncols(), a.nnz() + diagonal.len());
    for (row, col, &value) in a.triplet_iter() {
        triplets.push(row, col, value);
    }
    for (i, &d) in diagonal.iter().enumerate() {
        triplets.push(i, i, d);
    }
    triplets.to_csr("A + diag(d)")
}

/// The diagonal of a square matrix (zero where no entry is stored).
pub fn diagonal(a: &CsrMatrix<f64>) -> Vec<f64> {
    let mut d = vec![0.0; a.nrows().min(a.ncols())];
    for (row, col, &value) in a.triplet_iter() {
        if row == col {
            d[row] = value;
        }
    }
    d
}

/// A square system split into free and fixed unknowns, as libigl's `min_quad_with_fixed` does:
/// minimising `x^T Q x / 2 - x^T b` with `x[fixed] = values` leaves `Q_ff x_f = b_f - Q_fk x_k`.
#[derive(Debug, Clone)]
pub struct FixedSplit {
    /// `#free x #free` block of the free unknowns.
    pub free_matrix: CsrMatrix<f64>,
    /// `#free x #fixed` coupling block; multiply by the fixed values and subtract from the rhs.
    pub coupling: CsrMatrix<f64>,
    /// `#free` original index of each free unknown, ascending.
    pub free: Vec<usize>,
    /// `#fixed` original index of each fixed unknown, in the order given.
    pub fixed: Vec<usize>,
}

impl FixedSplit {
    /// Splits `Q` (square) by the unknowns in `fixed`.
    ///
    /// # Errors
    /// `Error::Input` when a fixed index is out of range or repeated.
    pub fn new(q: &CsrMatrix<f64>, fixed: &[usize]) -> Result<Self> {
        let n = q.nrows();
        if q.ncols() != n {
            return Err(Error::internal(format!("fixed split of a {} x {} matrix", n, q.ncols())));
        }
        // slot[i]: Ok(position among free) or Err(position among fixed)
        let mut slot: Vec<std::result::Result<usize, usize>> = vec![Ok(usize::MAX); n];
        for (k, &i) in fixed.iter().enumerate() {
            match slot.get(i) {
                None => return Err(Error::input(format!("fixed unknown {i} is out of range (system has {n})"))),
                Some(Err(_)) => return Err(Error::input(format!("unknown {i} is fixed twice"))),
                Some(Ok(_)) => slot[i] = Err(k),
            }
        }
        let mut free = Vec::with_capacity(n - fixed.len());
        for (i, s) in slot.iter_mut().enumerate() {
            if s.is_ok() {
                *s = Ok(free.len());
                free.push(i);
            }
        }
        let mut free_triplets = Triplets::with_capacity(free.len(), free.len(), q.nnz());
        let mut coupling_triplets = Triplets::new(free.len(), fixed.len());
        for (row, col, &value) in q.triplet_iter() {
            if let Ok(r) = slot[row] {
                match slot[col] {
                    Ok(c) => free_triplets.push(r, c, value),
                    Err(c) => coupling_triplets.push(r, c, value),
                }
            }
        }
        Ok(Self { free_matrix: free_triplets.to_csr("free block")?, coupling: coupling_triplets.to_csr("coupling block")?, free, fixed: fixed.to_vec() })
    }

    /// The reduced right-hand side `b_f - Q_fk x_k` for a full rhs `b` (#n) and the fixed values (#fixed).
    ///
    /// # Errors
    /// `Error::Internal` when a length is wrong.
    pub fn reduced_rhs(&self, b: &[f64], fixed_values: &[f64]) -> Result<Vec<f64>> {
        if fixed_values.len() != self.fixed.len() || b.len() != self.free.len() + self.fixed.len() {
            return Err(Error::internal(format!(
                "reduced rhs: {} rhs entries and {} fixed values for {} free and {} fixed unknowns",
                b.len(),
                fixed_values.len(),
                self.free.len(),
                self.fixed.len()
            )));
        }
        let mut coupled = vec![0.0; self.free.len()];
        mul_vector(&self.coupling, fixed_values, &mut coupled);
        Ok(self.free.iter().zip(&coupled).map(|(&i, c)| b[i] - c).collect())
    }

    /// The full solution (#n) from the free solution (#free) and the fixed values (#fixed).
    pub fn expand(&self, free_values: &[f64], fixed_values: &[f64]) -> Vec<f64> {
        let mut full = vec![0.0; self.free.len() + self.fixed.len()];
        for (&i, &v) in self.free.iter().zip(free_values) {
            full[i] = v;
        }
        for (&i, &v) in self.fixed.iter().zip(fixed_values) {
            full[i] = v;
        }
        full
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn triplets_sum_duplicates() {
        let mut t = Triplets::new(2, 2);
        t.push(0, 0, 1.0);
        t.push(0, 0, 2.0);
        t.push(1, 0, 4.0);
        let m = t.to_csr("test").unwrap();
        assert_eq!(m.nnz(), 2);
        assert_eq!(m.get_entry(0, 0).map(|e| e.into_value()), Some(3.0));
        assert_eq!(m.get_entry(1, 0).map(|e| e.into_value()), Some(4.0));
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn non_finite_entry_is_named() {
        let mut t = Triplets::new(3, 3);
        t.push(2, 1, f64::NAN);
        match t.to_csr("test") {
            Err(Error::NonFinite { what }) => assert!(what.contains("(2, 1)"), "{what}"),
            other => panic!("expected NonFinite, got {other:?}"),
        }
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn normal_matrix_matches_dense_product() {
        // A = [[1, 2], [0, 3], [4, 0]], W = diag(1, 2, 3): A^T W A = [[49, 2], [2, 22]]
        let mut t = Triplets::new(3, 2);
        for (r, c, v) in [(0, 0, 1.0), (0, 1, 2.0), (1, 1, 3.0), (2, 0, 4.0)] {
            t.push(r, c, v);
        }
        let a = t.to_csr("A").unwrap();
        let n = normal_matrix(&a, Some(&[1.0, 2.0, 3.0])).unwrap();
        let get = |r, c| n.get_entry(r, c).map(|e| e.into_value()).unwrap_or(0.0);
        assert_eq!([get(0, 0), get(0, 1), get(1, 0), get(1, 1)], [49.0, 2.0, 2.0, 22.0]);
        let rhs = normal_rhs(&a, Some(&[1.0, 2.0, 3.0]), &[1.0, 1.0, 1.0]).unwrap();
        assert_eq!(rhs, vec![13.0, 8.0]);
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn fixed_split_moves_coupling_to_rhs() {
        // Q = [[2, -1, 0], [-1, 2, -1], [0, -1, 2]], x1 fixed at 5.
        let mut t = Triplets::new(3, 3);
        for (r, c, v) in [(0, 0, 2.0), (0, 1, -1.0), (1, 0, -1.0), (1, 1, 2.0), (1, 2, -1.0), (2, 1, -1.0), (2, 2, 2.0)] {
            t.push(r, c, v);
        }
        let q = t.to_csr("Q").unwrap();
        let split = FixedSplit::new(&q, &[1]).unwrap();
        assert_eq!(split.free, vec![0, 2]);
        assert_eq!(split.reduced_rhs(&[0.0, 0.0, 0.0], &[5.0]).unwrap(), vec![5.0, 5.0]);
        assert_eq!(split.expand(&[2.5, 2.5], &[5.0]), vec![2.5, 5.0, 2.5]);
        assert!(FixedSplit::new(&q, &[1, 1]).is_err());
        assert!(FixedSplit::new(&q, &[3]).is_err());
    }
}
