//! The per-triangle deformation gradient operator of Sumner and Popovic, "Deformation Transfer for
//! Triangle Meshes" (SIGGRAPH 2004).
//!
//! Each triangle (v1, v2, v3) gets a fourth vertex off its plane, `v4 = v1 + n / sqrt(|n|)` with
//! `n = (v2 - v1) x (v3 - v1)`, so that `V = [v2 - v1, v3 - v1, v4 - v1]` is invertible. The gradient
//! of a deformed triangle is `T = V' V^-1`; it is linear in the deformed corners, the unknowns being
//! `#V + #F` points: the `#V` vertices, then one fourth vertex per triangle (index `#V + f`).
//!
//! Layout of the operator `G` (`3 #F x (#V + #F)`, the same for the x, y and z columns of the
//! unknowns `X` (`(#V + #F) x 3`)): row `3 f + s` gives column s of `T_f`, so
//! `(G X)[3 f + s][r] = T_f[r][s]`, i.e. block f of `G X` is `T_f` transposed, and `G x_r` (one
//! coordinate column) lists the rows r of every `T_f`. Stages assemble from it:
//! - identity / targets: `||G X - S||^2` with `S` from `gradient_targets`;
//! - smoothness: `||(G_i - G_j) X||^2` over adjacent triangle pairs, from `smoothness_operator`.

use glam::{DMat3, DVec3};
use nalgebra_sparse::CsrMatrix;

use crate::error::{Error, Result};
use crate::sparse::{mul_vector, Triplets};

/// The fourth vertex `v1 + n / sqrt(|n|)` of a triangle (equal to v1 for a degenerate one).
pub fn fourth_vertex(v1: DVec3, v2: DVec3, v3: DVec3) -> DVec3 {
    let n = (v2 - v1).cross(v3 - v1);
    let length = n.length();
    if length > 0.0 {
        v1 + n / length.sqrt()
    } else {
        v1
    }
}

/// The `#V + #F` unknowns' rest positions: the vertices, then each triangle's fourth vertex.
///
/// # Errors
/// `Error::Input` naming a triangle with an out-of-range index.
pub fn positions_with_fourth_vertices(positions: &[DVec3], triangles: &[[u32; 3]]) -> Result<Vec<DVec3>> {
    let mut all = positions.to_vec();
    all.reserve(triangles.len());
    for (f, tri) in triangles.iter().enumerate() {
        let [a, b, c] = corners(positions, tri, f)?;
        all.push(fourth_vertex(a, b, c));
    }
    Ok(all)
}

/// The operator `G` (`3 #F x (#V + #F)`) of the rest mesh; see the module notes for its layout.
///
/// # Errors
/// `Error::Input` naming a triangle with an out-of-range index or zero area (its `V` is singular);
/// `Error::NonFinite` naming a vertex with a non-finite position.
pub fn deformation_gradient_operator(positions: &[DVec3], triangles: &[[u32; 3]]) -> Result<CsrMatrix<f64>> {
    let vertex_count = positions.len();
    let unknowns = vertex_count + triangles.len();
    let mut t = Triplets::with_capacity(3 * triangles.len(), unknowns, 12 * triangles.len());
    for (f, tri) in triangles.iter().enumerate() {
        let [v1, v2, v3] = corners(positions, tri, f)?;
        let rest = DMat3::from_cols(v2 - v1, v3 - v1, fourth_vertex(v1, v2, v3) - v1);
        let determinant = rest.determinant();
        if !determinant.is_finite() || determinant == 0.0 {
            return Err(Error::input(format!("triangle {f} {tri:?} has zero area; its deformation gradient is undefined")));
        }
        let inverse = rest.inverse();
        let columns = [tri[0] as usize, tri[1] as usize, tri[2] as usize, vertex_count + f];
        for s in 0..3 {
            // T[r][s] = sum_k (x_{k+1} - x_1)[r] inverse[k][s]
            let c = inverse.col(s);
            let row = 3 * f + s;
            t.push(row, columns[0], -(c.x + c.y + c.z));
            t.push(row, columns[1], c.x);
            t.push(row, columns[2], c.y);
            t.push(row, columns[3], c.z);
        }
    }
    t.to_csr("deformation gradient operator")
}

/// The gradients `T_f` (#F) of deformed unknowns `x` (`#V + #F` points) under the operator `G`.
///
/// # Errors
/// `Error::Internal` when `x` does not have one point per column of `G`.
pub fn deformation_gradients(operator: &CsrMatrix<f64>, x: &[DVec3]) -> Result<Vec<DMat3>> {
    if x.len() != operator.ncols() || !operator.nrows().is_multiple_of(3) {
        return Err(Error::internal(format!("deformation gradients of {} points with a {} x {} operator", x.len(), operator.nrows(), operator.ncols())));
    }
    let mut rows = [vec![0.0; operator.nrows()], vec![0.0; operator.nrows()], vec![0.0; operator.nrows()]];
    for (r, out) in rows.iter_mut().enumerate() {
        let coordinate: Vec<f64> = x.iter().map(|p| p[r]).collect();
        mul_vector(operator, &coordinate, out);
    }
    Ok((0..operator.nrows() / 3)
        .map(|f| {
            let column = |s: usize| DVec3::new(rows[0][3 * f + s], rows[1][3 * f + s], rows[2][3 * f + s]);
            DMat3::from_cols(column(0), column(1), column(2))
        })
        .collect())
}

/// The right-hand sides `[b_x, b_y, b_z]` (each `3 #F`) of `||G X - S||^2` for per-triangle targets
/// `S_f`: `b_r[3 f + s] = S_f[r][s]`.
pub fn gradient_targets(targets: &[DMat3]) -> [Vec<f64>; 3] {
    let mut b = [Vec::with_capacity(3 * targets.len()), Vec::with_capacity(3 * targets.len()), Vec::with_capacity(3 * targets.len())];
    for target in targets {
        for s in 0..3 {
            let column = target.col(s);
            for (r, b) in b.iter_mut().enumerate() {
                b.push(column[r]);
            }
        }
    }
    b
}

/// The smoothness operator (`3 #pairs x (#V + #F)`): rows `3 p + s` are `G_i - G_j` for pair
/// `p = (i, j)`, so `||S X||^2 = sum_p ||T_i - T_j||^2`.
///
/// # Errors
/// `Error::Input` naming a pair with a triangle index out of range.
pub fn smoothness_operator(operator: &CsrMatrix<f64>, pairs: &[(u32, u32)]) -> Result<CsrMatrix<f64>> {
    let triangle_count = operator.nrows() / 3;
    let mut t = Triplets::with_capacity(3 * pairs.len(), operator.ncols(), 24 * pairs.len());
    for (p, &(i, j)) in pairs.iter().enumerate() {
        if i as usize >= triangle_count || j as usize >= triangle_count {
            return Err(Error::input(format!("triangle pair {p} ({i}, {j}): the mesh has {triangle_count} triangles")));
        }
        for s in 0..3 {
            for (triangle, sign) in [(i as usize, 1.0), (j as usize, -1.0)] {
                let row = operator.row(3 * triangle + s);
                for (&col, &value) in row.col_indices().iter().zip(row.values()) {
                    t.push(3 * p + s, col, sign * value);
                }
            }
        }
    }
    t.to_csr("deformation smoothness operator")
}

/// Pairs `(i, j)`, `i < j`, of triangles sharing an edge; a non-manifold edge pairs all its triangles.
pub fn edge_adjacent_triangle_pairs(triangles: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let mut edge_faces: Vec<((u32, u32), u32)> = Vec::with_capacity(3 * triangles.len());
    for (f, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edge_faces.push(((a.min(b), a.max(b)), f as u32));
        }
    }
    edge_faces.sort_unstable();
    let mut pairs = Vec::with_capacity(3 * triangles.len() / 2);
    for group in edge_faces.chunk_by(|x, y| x.0 == y.0) {
        for (k, &(_, i)) in group.iter().enumerate() {
            for &(_, j) in &group[k + 1..] {
                if i != j {
                    pairs.push((i.min(j), i.max(j)));
                }
            }
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

fn corners(positions: &[DVec3], tri: &[u32; 3], f: usize) -> Result<[DVec3; 3]> {
    let mut out = [DVec3::ZERO; 3];
    for (corner, &v) in out.iter_mut().zip(tri) {
        let p = positions.get(v as usize).ok_or_else(|| Error::input(format!("triangle {f} refers to vertex {v}, but there are {}", positions.len())))?;
        if !p.is_finite() {
            return Err(Error::NonFinite { what: format!("vertex {v} has position {p:?}") });
        }
        *corner = *p;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pcg::SpdSolver;
    use crate::preconditioner::PreconditionerKind;
    use crate::sparse::{normal_matrix, normal_rhs, FixedSplit};

    /// A bumpy open grid surface (not planar, so the fourth vertices matter).
    fn bumpy_grid(n: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let (mut positions, triangles) = crate::laplacian::tests::flat_grid(n);
        for p in &mut positions {
            p.z = 0.3 * (0.9 * p.x).sin() * (0.7 * p.y).cos();
        }
        (positions, triangles)
    }

    fn affine() -> (DMat3, DVec3) {
        let a = DMat3::from_cols(DVec3::new(1.2, 0.3, -0.1), DVec3::new(-0.2, 0.9, 0.4), DVec3::new(0.1, -0.3, 1.5));
        (a, DVec3::new(0.5, -2.0, 3.0))
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn affine_deformation_gives_its_matrix_on_every_triangle() {
        let (positions, triangles) = bumpy_grid(6);
        let g = deformation_gradient_operator(&positions, &triangles).unwrap();
        assert_eq!((g.nrows(), g.ncols()), (3 * triangles.len(), positions.len() + triangles.len()));
        let (a, offset) = affine();
        let deformed: Vec<DVec3> = positions_with_fourth_vertices(&positions, &triangles).unwrap().iter().map(|&p| a * p + offset).collect();
        let gradients = deformation_gradients(&g, &deformed).unwrap();
        for (f, t) in gradients.iter().enumerate() {
            assert!((*t - a).abs().to_cols_array().iter().all(|e| *e < 1e-12), "triangle {f}: {t:?}");
        }
        // the rest mesh has identity gradients
        let rest = positions_with_fourth_vertices(&positions, &triangles).unwrap();
        for t in deformation_gradients(&g, &rest).unwrap() {
            assert!((t - DMat3::IDENTITY).abs().to_cols_array().iter().all(|e| *e < 1e-12));
        }
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn least_squares_with_affine_targets_reproduces_the_affine_mesh() {
        let (positions, triangles) = bumpy_grid(7);
        let g = deformation_gradient_operator(&positions, &triangles).unwrap();
        let (a, offset) = affine();
        let targets = gradient_targets(&vec![a; triangles.len()]);
        let q = normal_matrix(&g, None).unwrap();
        let split = FixedSplit::new(&q, &[0]).unwrap();
        let solver = SpdSolver::new(split.free_matrix.clone(), PreconditionerKind::Cholesky).unwrap();
        let anchor = a * positions[0] + offset;
        for r in 0..3 {
            let b = normal_rhs(&g, None, &targets[r]).unwrap();
            let reduced = split.reduced_rhs(&b, &[anchor[r]]).unwrap();
            let solution = solver.solve(&reduced, None).unwrap();
            let full = split.expand(&solution.x, &[anchor[r]]);
            for (v, p) in positions.iter().enumerate() {
                let expected = (a * *p + offset)[r];
                assert!((full[v] - expected).abs() < 1e-9, "vertex {v} coordinate {r}: {} vs {expected}", full[v]);
            }
        }
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn smoothness_vanishes_on_an_affine_map_and_pairs_share_edges() {
        let (positions, triangles) = bumpy_grid(5);
        let pairs = edge_adjacent_triangle_pairs(&triangles);
        // interior edges of a 4 x 4 quad grid with diagonals: 2*4*3 grid edges + 16 diagonals
        assert_eq!(pairs.len(), 24 + 16);
        let g = deformation_gradient_operator(&positions, &triangles).unwrap();
        let smooth = smoothness_operator(&g, &pairs).unwrap();
        let (a, offset) = affine();
        let deformed: Vec<DVec3> = positions_with_fourth_vertices(&positions, &triangles).unwrap().iter().map(|&p| a * p + offset).collect();
        let mut out = vec![0.0; smooth.nrows()];
        for r in 0..3 {
            let x: Vec<f64> = deformed.iter().map(|p| p[r]).collect();
            mul_vector(&smooth, &x, &mut out);
            assert!(out.iter().all(|v| v.abs() < 1e-12));
        }
        let degenerate = [DVec3::ZERO, DVec3::X, DVec3::X * 2.0];
        assert!(deformation_gradient_operator(&degenerate, &[[0, 1, 2]]).is_err());
    }
}
