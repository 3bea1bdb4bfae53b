//! Discrete Laplacians of a triangle mesh and its barycentric mass.
//!
//! Convention (libigl's `cotmatrix`): `L` is symmetric negative semi-definite, off-diagonal entries
//! are the (positive) edge weights and the diagonal is minus the sum of the row, so `L 1 = 0`. An
//! energy uses `-L` (harmonic: `x^T (-L) x`) or `L^T L` (biharmonic-like smoothness).
//!
//! Inputs are `positions: #V x 3` and `triangles: #F x 3` vertex indices, so any stage can pass a
//! `Mesh`'s fields or a sub-mesh of its own.

use glam::DVec3;
use nalgebra_sparse::CsrMatrix;

use crate::error::{Error, Result};
use crate::sparse::Triplets;

/// The sorted unique undirected edges `(a, b)`, `a < b`, of a triangle list.
///
/// # Errors
/// `Error::Input` naming a triangle with an index `>= vertex_count`.
pub fn unique_edges(vertex_count: usize, triangles: &[[u32; 3]]) -> Result<Vec<(u32, u32)>> {
    let mut edges = Vec::with_capacity(triangles.len() * 3);
    for (f, t) in triangles.iter().enumerate() {
        if t.iter().any(|&v| v as usize >= vertex_count) {
            return Err(Error::input(format!("triangle {f} refers to vertex {t:?}, but there are {vertex_count}")));
        }
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a != b {
                edges.push((a.min(b), a.max(b)));
            }
        }
    }
    edges.sort_unstable();
    edges.dedup();
    Ok(edges)
}

/// Uniform (graph) Laplacian `#V x #V`: `L_ij = 1` for each edge, `L_ii = -degree(i)`.
///
/// # Errors
/// As `unique_edges`.
pub fn uniform_laplacian(vertex_count: usize, triangles: &[[u32; 3]]) -> Result<CsrMatrix<f64>> {
    graph_laplacian(vertex_count, &unique_edges(vertex_count, triangles)?)
}

/// Graph Laplacian `#n x #n` of an edge list (`L_ij = 1` per edge, diagonal minus the row sum);
/// repeated edges count once each, so pass unique edges for the uniform Laplacian.
///
/// # Errors
/// `Error::Input` naming an edge with an index `>= node_count`.
pub fn graph_laplacian(node_count: usize, edges: &[(u32, u32)]) -> Result<CsrMatrix<f64>> {
    let mut t = Triplets::with_capacity(node_count, node_count, 4 * edges.len());
    for (e, &(a, b)) in edges.iter().enumerate() {
        let (a, b) = (a as usize, b as usize);
        if a >= node_count || b >= node_count {
            return Err(Error::input(format!("edge {e} ({a}, {b}) is out of range for {node_count} nodes")));
        }
        t.push(a, b, 1.0);
        t.push(b, a, 1.0);
        t.push(a, a, -1.0);
        t.push(b, b, -1.0);
    }
    t.to_csr("graph Laplacian")
}

/// The umbrella operator `#V x #V`: row i maps `s` to `s_i - mean_{j in N(i)} s_j` (diagonal 1,
/// neighbours `-1/degree`; an isolated vertex gets an all-zero row). `U^T U` is the scale-field energy
/// of eq. 1.
///
/// # Errors
/// As `unique_edges`.
pub fn umbrella_operator(vertex_count: usize, triangles: &[[u32; 3]]) -> Result<CsrMatrix<f64>> {
    let edges = unique_edges(vertex_count, triangles)?;
    let mut degree = vec![0u32; vertex_count];
    for &(a, b) in &edges {
        degree[a as usize] += 1;
        degree[b as usize] += 1;
    }
    let mut t = Triplets::with_capacity(vertex_count, vertex_count, 2 * edges.len() + vertex_count);
    for &(a, b) in &edges {
        let (a, b) = (a as usize, b as usize);
        t.push(a, b, -1.0 / f64::from(degree[a]));
        t.push(b, a, -1.0 / f64::from(degree[b]));
    }
    for (i, &d) in degree.iter().enumerate() {
        if d > 0 {
            t.push(i, i, 1.0);
        }
    }
    t.to_csr("umbrella operator")
}

/// Cotangent Laplacian `#V x #V`: `L_ij = (cot alpha_ij + cot beta_ij) / 2` over the angles opposite
/// edge ij, diagonal minus the sum of the row (libigl `cotmatrix`).
///
/// # Errors
/// `Error::Input` naming a triangle with an out-of-range index or zero area (its cotangents are
/// infinite), `Error::NonFinite` naming a vertex with a non-finite position.
pub fn cotangent_laplacian(positions: &[DVec3], triangles: &[[u32; 3]]) -> Result<CsrMatrix<f64>> {
    let n = positions.len();
    let mut t = Triplets::with_capacity(n, n, 12 * triangles.len());
    for (f, tri) in triangles.iter().enumerate() {
        let corners = triangle_corners(positions, tri, f)?;
        let double_area = (corners[1] - corners[0]).cross(corners[2] - corners[0]).length();
        if !double_area.is_finite() || double_area <= 0.0 {
            return Err(Error::input(format!("triangle {f} {tri:?} has zero area; its cotangent weights are infinite")));
        }
        for k in 0..3 {
            // angle at corner k, opposite the edge (k+1, k+2)
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            let u = corners[i] - corners[k];
            let v = corners[j] - corners[k];
            let half_cot = 0.5 * u.dot(v) / double_area;
            let (a, b) = (tri[i] as usize, tri[j] as usize);
            t.push(a, b, half_cot);
            t.push(b, a, half_cot);
            t.push(a, a, -half_cot);
            t.push(b, b, -half_cot);
        }
    }
    t.to_csr("cotangent Laplacian")
}

/// Barycentric mass `#V`: a third of the area of every incident triangle (the diagonal of libigl's
/// `massmatrix(..., BARYCENTRIC)`).
///
/// # Errors
/// `Error::Input` for an out-of-range index, `Error::NonFinite` for a non-finite position.
pub fn barycentric_mass(positions: &[DVec3], triangles: &[[u32; 3]]) -> Result<Vec<f64>> {
    let mut mass = vec![0.0; positions.len()];
    for (f, tri) in triangles.iter().enumerate() {
        let [a, b, c] = triangle_corners(positions, tri, f)?;
        let third = (b - a).cross(c - a).length() / 6.0;
        for &v in tri {
            mass[v as usize] += third;
        }
    }
    Ok(mass)
}

fn triangle_corners(positions: &[DVec3], tri: &[u32; 3], f: usize) -> Result<[DVec3; 3]> {
    let mut corners = [DVec3::ZERO; 3];
    for (corner, &v) in corners.iter_mut().zip(tri) {
        let p = positions.get(v as usize).ok_or_else(|| Error::input(format!("triangle {f} refers to vertex {v}, but there are {}", positions.len())))?;
        if !p.is_finite() {
            return Err(Error::NonFinite { what: format!("vertex {v} has position {p:?}") });
        }
        *corner = *p;
    }
    Ok(corners)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::sparse::mul_vector;

    /// A flat `n x n` vertex grid on z = 0 with jittered interior vertices, split into triangles
    /// alternating diagonals; returns (positions, triangles).
    pub(crate) fn flat_grid(n: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let mut positions = Vec::new();
        for y in 0..n {
            for x in 0..n {
                let interior = x > 0 && y > 0 && x + 1 < n && y + 1 < n;
                let jitter = if interior { 0.2 * (((x * 7 + y * 13) % 5) as f64 / 5.0 - 0.4) } else { 0.0 };
                positions.push(DVec3::new(x as f64 + jitter, y as f64 - 0.5 * jitter, 0.0));
            }
        }
        let mut triangles = Vec::new();
        let id = |x: usize, y: usize| (y * n + x) as u32;
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                let (a, b, c, d) = (id(x, y), id(x + 1, y), id(x + 1, y + 1), id(x, y + 1));
                if (x + y) % 2 == 0 {
                    triangles.push([a, b, c]);
                    triangles.push([a, c, d]);
                } else {
                    triangles.push([a, b, d]);
                    triangles.push([b, c, d]);
                }
            }
        }
        (positions, triangles)
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn laplacians_kill_constants_and_are_symmetric() {
        let (positions, triangles) = flat_grid(6);
        let ones = vec![1.0; positions.len()];
        let mut out = vec![0.0; positions.len()];
        for l in [cotangent_laplacian(&positions, &triangles).unwrap(), uniform_laplacian(36, &triangles).unwrap()] {
            mul_vector(&l, &ones, &mut out);
            assert!(out.iter().all(|v| v.abs() < 1e-12), "{out:?}");
            for (r, c, v) in l.triplet_iter() {
                let mirror = l.get_entry(c, r).map(|e| e.into_value()).unwrap_or(f64::NAN);
                assert!((v - mirror).abs() < 1e-12);
            }
        }
        let u = umbrella_operator(36, &triangles).unwrap();
        mul_vector(&u, &ones, &mut out);
        assert!(out.iter().all(|v| v.abs() < 1e-12));
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn cotangent_laplacian_reproduces_linear_functions_inside_a_flat_grid() {
        let n = 7;
        let (positions, triangles) = flat_grid(n);
        let l = cotangent_laplacian(&positions, &triangles).unwrap();
        let f: Vec<f64> = positions.iter().map(|p| 2.0 * p.x - 3.0 * p.y + 0.5).collect();
        let mut out = vec![0.0; f.len()];
        mul_vector(&l, &f, &mut out);
        let mut interior = 0;
        for y in 1..n - 1 {
            for x in 1..n - 1 {
                assert!(out[y * n + x].abs() < 1e-12, "vertex ({x}, {y}): {}", out[y * n + x]);
                interior += 1;
            }
        }
        assert_eq!(interior, 25);
        // but the uniform Laplacian does not, on the jittered grid
        let u = uniform_laplacian(positions.len(), &triangles).unwrap();
        mul_vector(&u, &f, &mut out);
        assert!((1..n - 1).any(|y| (1..n - 1).any(|x| out[y * n + x].abs() > 1e-3)));
    }

    #[wasm_bindgen_test::wasm_bindgen_test(unsupported = test)]
    fn mass_sums_to_area_and_degenerate_triangles_are_named() {
        let (positions, triangles) = flat_grid(5);
        let mass = barycentric_mass(&positions, &triangles).unwrap();
        assert!((mass.iter().sum::<f64>() - 16.0).abs() < 1e-12);
        let flat = vec![DVec3::ZERO, DVec3::X, DVec3::X * 2.0];
        match cotangent_laplacian(&flat, &[[0, 1, 2]]) {
            Err(e) => assert!(e.to_string().contains("triangle 0"), "{e}"),
            Ok(_) => panic!("a zero-area triangle must be refused"),
        }
        assert!(uniform_laplacian(2, &[[0, 1, 2]]).is_err());
    }
}
