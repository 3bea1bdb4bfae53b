//! Shape transfer (paper eq. 2): the garment follows the deformation of the body it sits on.
//!
//! Each garment triangle takes a target deformation gradient `S_j` read off the source body at the
//! closest point of the triangle's centroid, and the garment's vertices (with one fourth vertex per
//! triangle, as SP04 does; `deformation_gradient.rs`) solve `min sum_j ||T_j - S_j||_F^2` plus a weak
//! anchor. The matrix depends on the garment alone, so `ShapeTransfer` factors it once and every body
//! pair (`BodyBinding` + a deformed body) is three back-substitutions (x, y, z).
//!
//! Design notes:
//! - **Body gradients.** `BodyGradients::Face` is the paper's choice: the SP04 gradient of the body
//!   triangle under the centroid (fourth vertex from the deformed triangle's own normal). Its normal
//!   column is `n' sqrt(area'/area)`, exact for similarities only (an affine map with shear: 4.5e-3 D
//!   off on the shirt), and it jumps from body triangle to body triangle, printing the body's
//!   tessellation on the garment. `BodyGradients::VertexBlend` (default) fits one gradient per body
//!   vertex over its one-ring edges with the SP04 normal as a pseudo-edge as heavy as the ring
//!   (`J = (sum e' e^T + w m' m^T)(sum e e^T + w m m^T)^-1`, `m = l n`, `m' = l sqrt(area'/area) n'`)
//!   and blends the corners' gradients with the closest point's barycentric weights, so the target
//!   field is continuous. With `normal_tolerance > 0` the pure ring fit `(sum e' e^T)(sum e e^T)^-1` is
//!   used wherever the ring is not flat and its normal column lies within that relative distance of
//!   the SP04 normal: exact for any affine map (1e-14 D on the shirt), but on a non-affine map it reads
//!   curvature change as normal stretch and adds roughness. Measured on the shirt over the base body
//!   bent 40 degrees (test `bent_body_fits_without_penetration_and_vertex_blend_reduces_creases`), RMS
//!   change of the shirt's dihedral angles: Face 2.28 deg, VertexBlend 2.03 deg (default,
//!   `normal_tolerance` 0), VertexBlend with `normal_tolerance` 0.5: 2.43 deg. Hence the defaults.
//! - **Translation.** `sum ||T - S||^2` does not see translation (and barely sees the lowest bending
//!   modes), so every garment vertex is weakly pulled to where the deformed body carries it: the
//!   closest source-body point's barycentric coordinates evaluated on the deformed body, plus the
//!   source offset mapped by the body gradient there (`b' + S (y - b)`; exact for affine maps, unlike a
//!   plain offset along the new normal). Its weight is `anchor_weight` times the mean diagonal of
//!   `G^T G` over the vertices, dimensionless, so scaling every input scales the output.
//! - **Unknowns are displacements from the rest garment**: the identity gives a zero right-hand side
//!   and the garment back to the last bit, and far-from-origin inputs lose no digits.

use glam::{DMat3, DVec3};
use nalgebra_sparse::CsrMatrix;
use serde::{Deserialize, Serialize};

use crate::bvh::Bvh;
use crate::deformation_gradient::{deformation_gradient_operator, fourth_vertex, gradient_targets, positions_with_fourth_vertices};
use crate::error::{Error, Result};
use crate::mesh::{triangle_area, vertex_normals, Mesh, SurfacePoint};
use crate::pcg::{PcgOptions, SpdSolver};
use crate::preconditioner::PreconditionerKind;
use crate::solve_context::SolveContext;
use crate::sparse::{add_diagonal, diagonal, mul_vector, normal_matrix, transpose_mul_vector};

/// Where a garment triangle reads its target gradient on the source body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BodyGradients {
    /// SP04 gradient of the closest body triangle (the paper).
    Face,
    /// Barycentric blend of per-vertex least-squares gradients at the closest point (default).
    VertexBlend,
}

/// Options of `ShapeTransfer`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ShapeTransferOptions {
    /// Default `VertexBlend`.
    pub gradients: BodyGradients,
    /// Anchor weight relative to the mean vertex diagonal of `G^T G`. Default 1e-3: it fixes the
    /// translation and keeps long sleeves with their limbs without overriding the gradients.
    pub anchor_weight: f64,
    /// `VertexBlend`: largest accepted `|J n - sqrt(area'/area) n'| / sqrt(area'/area)` of a pure ring
    /// fit (exact for affine maps) before falling back to the SP04 normal. Default 0: always the SP04
    /// normal (smoothest on non-affine maps; see the module notes); 0.5 makes affine maps exact.
    pub normal_tolerance: f64,
}

impl Default for ShapeTransferOptions {
    fn default() -> Self {
        Self { gradients: BodyGradients::VertexBlend, anchor_weight: 1e-3, normal_tolerance: 0.0 }
    }
}

/// Where a garment sits on its source body: computed once per (garment, source body).
#[derive(Debug, Clone)]
pub struct BodyBinding {
    /// #Vg closest source-body point of each garment vertex.
    pub vertex_points: Vec<SurfacePoint>,
    /// #Vg garment vertex minus its closest body point (source space).
    pub vertex_offsets: Vec<DVec3>,
    /// #Vg signed distance of each garment vertex to the source body (positive outside, by the normal
    /// at the closest point).
    pub signed_distances: Vec<f64>,
    /// #Fg closest source-body point of each garment triangle's centroid.
    pub triangle_points: Vec<SurfacePoint>,
    body_positions: Vec<DVec3>,
    body_triangles: Vec<[u32; 3]>,
    /// #Vb slot of each body vertex among those the garment uses, `u32::MAX` if unused.
    slot: Vec<u32>,
    /// Used body vertices, and their one-ring neighbours and incident faces (CSR by slot).
    used: Vec<u32>,
    ring_offsets: Vec<u32>,
    ring: Vec<u32>,
    face_offsets: Vec<u32>,
    faces: Vec<u32>,
}

impl BodyBinding {
    /// Binds `garment_positions` (#Vg) / `garment_triangles` (#Fg) to `source_body` through its `bvh`.
    ///
    /// # Errors
    /// `Error::Input` for an empty body, an out-of-range index or a non-finite position.
    pub fn new(garment_positions: &[DVec3], garment_triangles: &[[u32; 3]], source_body: &Mesh, bvh: &Bvh) -> Result<Self> {
        source_body.validate()?;
        check_garment(garment_positions, garment_triangles)?;
        let body_normals = vertex_normals(&source_body.positions, &source_body.triangles);
        let face_normals = source_body.face_normals();
        let closest = |p: DVec3| bvh.closest_point(p).ok_or_else(|| Error::input(format!("{}: the source body has no triangles", source_body.name)));
        let (mut vertex_points, mut vertex_offsets, mut signed_distances) = (Vec::new(), Vec::new(), Vec::new());
        for &p in garment_positions {
            let hit = closest(p)?;
            let tri = source_body.triangles[hit.point.face as usize];
            let normal = surface_normal(face_normals[hit.point.face as usize], tri.map(|v| body_normals[v as usize]), hit.point.barycentric);
            vertex_points.push(hit.point);
            vertex_offsets.push(p - hit.position);
            signed_distances.push(if (p - hit.position).dot(normal) < 0.0 { -hit.distance } else { hit.distance });
        }
        let mut triangle_points = Vec::with_capacity(garment_triangles.len());
        for t in garment_triangles {
            let centroid = (garment_positions[t[0] as usize] + garment_positions[t[1] as usize] + garment_positions[t[2] as usize]) / 3.0;
            triangle_points.push(closest(centroid)?.point);
        }

        // The body vertices whose gradients the garment reads, with their rings and faces.
        let body_vertex_count = source_body.vertex_count();
        let mut slot = vec![u32::MAX; body_vertex_count];
        let mut used = Vec::new();
        for point in vertex_points.iter().chain(&triangle_points) {
            for v in source_body.triangles[point.face as usize] {
                if slot[v as usize] == u32::MAX {
                    slot[v as usize] = used.len() as u32;
                    used.push(v);
                }
            }
        }
        let mut rings: Vec<Vec<u32>> = vec![Vec::new(); used.len()];
        let mut incident: Vec<Vec<u32>> = vec![Vec::new(); used.len()];
        for (f, tri) in source_body.triangles.iter().enumerate() {
            for k in 0..3 {
                let s = slot[tri[k] as usize];
                if s != u32::MAX {
                    incident[s as usize].push(f as u32);
                    for other in [tri[(k + 1) % 3], tri[(k + 2) % 3]] {
                        if other != tri[k] && !rings[s as usize].contains(&other) {
                            rings[s as usize].push(other);
                        }
                    }
                }
            }
        }
        let (ring_offsets, ring) = flatten(rings);
        let (face_offsets, faces) = flatten(incident);
        Ok(Self {
            vertex_points,
            vertex_offsets,
            signed_distances,
            triangle_points,
            body_positions: source_body.positions.clone(),
            body_triangles: source_body.triangles.clone(),
            slot,
            used,
            ring_offsets,
            ring,
            face_offsets,
            faces,
        })
    }

    /// Per garment vertex (#Vg), a per-body-vertex field (#Vb, e.g. the scale field `s`) interpolated
    /// at the vertex's closest source-body point.
    ///
    /// # Errors
    /// `Error::Input` when `field` does not have one value per body vertex.
    pub fn vertex_field(&self, field: &[f64]) -> Result<Vec<f64>> {
        if field.len() != self.body_positions.len() {
            return Err(Error::input(format!("a field of {} values for a body of {} vertices", field.len(), self.body_positions.len())));
        }
        Ok(self
            .vertex_points
            .iter()
            .map(|p| {
                let tri = self.body_triangles[p.face as usize];
                (0..3).map(|k| p.barycentric[k] * field[tri[k] as usize]).sum()
            })
            .collect())
    }

    /// Per-vertex gradients (by slot) of the body deformation `deformed` (#Vb).
    fn vertex_gradients(&self, deformed: &[DVec3], normal_tolerance: f64) -> Vec<DMat3> {
        let source_normals = vertex_normals(&self.body_positions, &self.body_triangles);
        let deformed_normals = vertex_normals(deformed, &self.body_triangles);
        (0..self.used.len())
            .map(|s| {
                let v = self.used[s] as usize;
                let ring = &self.ring[self.ring_offsets[s] as usize..self.ring_offsets[s + 1] as usize];
                let faces = &self.faces[self.face_offsets[s] as usize..self.face_offsets[s + 1] as usize];
                let (mut c, mut b) = (DMat3::ZERO, DMat3::ZERO);
                for &u in ring {
                    let e = self.body_positions[u as usize] - self.body_positions[v];
                    let e_deformed = deformed[u as usize] - deformed[v];
                    c += outer(e, e);
                    b += outer(e_deformed, e);
                }
                let area = |positions: &[DVec3]| -> f64 { faces.iter().map(|&f| triangle_area(self.body_triangles[f as usize].map(|i| positions[i as usize]))).sum() };
                let (a_source, a_deformed) = (area(&self.body_positions), area(deformed));
                let normal_stretch = if a_source > 0.0 { (a_deformed / a_source).sqrt() } else { 1.0 };
                let (n, n_deformed) = (source_normals[v], deformed_normals[v]);
                let trace = c.x_axis.x + c.y_axis.y + c.z_axis.z;
                if !(trace > 0.0) {
                    return DMat3::IDENTITY;
                }
                let determinant = c.determinant();
                if normal_tolerance > 0.0 && determinant > RING_FLATNESS * (trace / 3.0).powi(3) {
                    let fit = b * c.inverse();
                    if (fit * n - n_deformed * normal_stretch).length() <= normal_tolerance * normal_stretch {
                        return fit;
                    }
                }
                // The SP04 normal as a pseudo-edge as heavy as the whole ring.
                let length = (trace / ring.len() as f64).sqrt();
                let weight = ring.len() as f64;
                let (m, m_deformed) = (n * length, n_deformed * length * normal_stretch);
                let c = c + outer(m, m) * weight;
                let b = b + outer(m_deformed, m) * weight;
                if c.determinant().abs() > 0.0 {
                    b * c.inverse()
                } else {
                    DMat3::IDENTITY
                }
            })
            .collect()
    }

    fn blend(&self, gradients: &[DMat3], point: &SurfacePoint) -> DMat3 {
        let tri = self.body_triangles[point.face as usize];
        let mut out = DMat3::ZERO;
        for k in 0..3 {
            out += gradients[self.slot[tri[k] as usize] as usize] * point.barycentric[k];
        }
        out
    }
}

/// Below this `det(C) / (tr(C) / 3)^3` of a ring's edge covariance, the ring is too flat to fit the
/// normal column (about a 1e-5 eigenvalue ratio).
const RING_FLATNESS: f64 = 3e-5;

/// The shape-transferred garment.
#[derive(Debug, Clone)]
pub struct TransferredGarment {
    /// #Vg positions.
    pub positions: Vec<DVec3>,
    /// PCG iterations per coordinate column.
    pub iterations: [usize; 3],
    /// Largest final relative residual of the three columns.
    pub relative_residual: f64,
}

/// The factored eq. 2 system of one garment.
#[derive(Debug, Clone)]
pub struct ShapeTransfer {
    options: ShapeTransferOptions,
    vertex_count: usize,
    /// Indices (into the garment's triangles) of the triangles in the system (non-degenerate ones).
    kept: Vec<u32>,
    /// #Vg + #kept rest unknowns: vertices, then fourth vertices.
    rest: Vec<DVec3>,
    operator: CsrMatrix<f64>,
    /// `G rest`, per coordinate (the rest gradients, identity up to rounding).
    rest_gradients: [Vec<f64>; 3],
    anchor_weight: f64,
    solver: SpdSolver,
}

impl ShapeTransfer {
    /// Assembles and factors the system of `garment_positions` (#Vg) / `garment_triangles` (#Fg).
    /// Zero-area triangles are left out of the gradient term (their vertices follow the others).
    ///
    /// # Errors
    /// `Error::Input` for an out-of-range index, a non-finite position or a non-positive option.
    pub fn new(garment_positions: &[DVec3], garment_triangles: &[[u32; 3]], options: &ShapeTransferOptions) -> Result<Self> {
        check_garment(garment_positions, garment_triangles)?;
        if !(options.anchor_weight > 0.0) || !options.anchor_weight.is_finite() {
            return Err(Error::input(format!("shape transfer: anchor_weight {} must be positive", options.anchor_weight)));
        }
        let kept: Vec<u32> = (0..garment_triangles.len() as u32)
            .filter(|&f| {
                let [a, b, c] = garment_triangles[f as usize].map(|v| garment_positions[v as usize]);
                let v = DMat3::from_cols(b - a, c - a, fourth_vertex(a, b, c) - a);
                v.determinant().abs() > 0.0 && triangle_area([a, b, c]) > 0.0
            })
            .collect();
        let triangles: Vec<[u32; 3]> = kept.iter().map(|&f| garment_triangles[f as usize]).collect();
        let operator = deformation_gradient_operator(garment_positions, &triangles)?;
        let rest = positions_with_fourth_vertices(garment_positions, &triangles)?;
        let q = normal_matrix(&operator, None)?;
        let vertex_count = garment_positions.len();
        let q_diagonal = diagonal(&q);
        let mean = {
            let used: Vec<f64> = q_diagonal[..vertex_count].iter().copied().filter(|d| *d > 0.0).collect();
            if used.is_empty() {
                1.0
            } else {
                used.iter().sum::<f64>() / used.len() as f64
            }
        };
        let anchor_weight = options.anchor_weight * mean;
        let mut added = vec![0.0; q.nrows()];
        added[..vertex_count].iter_mut().for_each(|d| *d = anchor_weight);
        let matrix = add_diagonal(&q, &added)?;
        let solver = SpdSolver::new(matrix, PreconditionerKind::Cholesky)?.named("shape transfer").with_options(PcgOptions { tolerance: 1e-12, max_iterations: 2_000 });
        let rest_gradients = [0, 1, 2].map(|r| {
            let coordinate: Vec<f64> = rest.iter().map(|p| p[r]).collect();
            let mut out = vec![0.0; operator.nrows()];
            mul_vector(&operator, &coordinate, &mut out);
            out
        });
        Ok(Self { options: options.clone(), vertex_count, kept, rest, operator, rest_gradients, anchor_weight, solver })
    }

    /// Solves through `context`'s route (the GPU, where the job's backend chose it).
    pub fn routed(mut self, context: &SolveContext) -> Self {
        self.solver = context.adopt(self.solver);
        self
    }

    /// Moves the garment with the body deformation `deformed_body` (#Vb: the source body's vertices in
    /// the target's shape, same connectivity) through `binding` (made for this garment).
    ///
    /// # Errors
    /// `Error::Input` when the sizes do not match or a deformed position is not finite; solver errors.
    pub fn transfer(&self, binding: &BodyBinding, deformed_body: &[DVec3]) -> Result<TransferredGarment> {
        if deformed_body.len() != binding.body_positions.len() {
            return Err(Error::input(format!("shape transfer: the deformed body has {} vertices, the source body {}", deformed_body.len(), binding.body_positions.len())));
        }
        if let Some(v) = deformed_body.iter().position(|p| !p.is_finite()) {
            return Err(Error::input(format!("shape transfer: deformed body vertex {v} is {:?}", deformed_body[v])));
        }
        if binding.vertex_points.len() != self.vertex_count {
            return Err(Error::input(format!("shape transfer: a binding of {} vertices for a garment of {}", binding.vertex_points.len(), self.vertex_count)));
        }
        let gradient_at: Box<dyn Fn(&SurfacePoint) -> DMat3> = match self.options.gradients {
            BodyGradients::VertexBlend => {
                let gradients = binding.vertex_gradients(deformed_body, self.options.normal_tolerance);
                Box::new(move |p| binding.blend(&gradients, p))
            }
            BodyGradients::Face => Box::new(|p| face_gradient(&binding.body_positions, deformed_body, binding.body_triangles[p.face as usize])),
        };
        let targets: Vec<DMat3> = self.kept.iter().map(|&f| gradient_at(&binding.triangle_points[f as usize])).collect();
        let target_columns = gradient_targets(&targets);
        let mut rhs = Vec::with_capacity(3);
        for r in 0..3 {
            let difference: Vec<f64> = target_columns[r].iter().zip(&self.rest_gradients[r]).map(|(t, g)| t - g).collect();
            rhs.push(transpose_mul_vector(&self.operator, &difference)?);
        }
        for (i, point) in binding.vertex_points.iter().enumerate() {
            let tri = binding.body_triangles[point.face as usize];
            let carried = (0..3).map(|k| deformed_body[tri[k] as usize] * point.barycentric[k]).sum::<DVec3>();
            let anchor = carried + gradient_at(point) * binding.vertex_offsets[i];
            let pull = (anchor - self.rest[i]) * self.anchor_weight;
            for r in 0..3 {
                rhs[r][i] += pull[r];
            }
        }
        let solutions = self.solver.solve_many(&rhs, None)?;
        let positions: Vec<DVec3> = (0..self.vertex_count).map(|i| self.rest[i] + DVec3::new(solutions[0].x[i], solutions[1].x[i], solutions[2].x[i])).collect();
        if let Some(v) = positions.iter().position(|p| !p.is_finite()) {
            return Err(Error::NonFinite { what: format!("shape transfer: garment vertex {v} is {:?}", positions[v]) });
        }
        Ok(TransferredGarment {
            positions,
            iterations: [solutions[0].iterations, solutions[1].iterations, solutions[2].iterations],
            relative_residual: solutions.iter().map(|s| s.relative_residual).fold(0.0, f64::max),
        })
    }
}

/// SP04 gradient of one body triangle from `source` to `deformed` (identity for a degenerate one).
fn face_gradient(source: &[DVec3], deformed: &[DVec3], tri: [u32; 3]) -> DMat3 {
    let [a, b, c] = tri.map(|v| source[v as usize]);
    let [a2, b2, c2] = tri.map(|v| deformed[v as usize]);
    let rest = DMat3::from_cols(b - a, c - a, fourth_vertex(a, b, c) - a);
    let moved = DMat3::from_cols(b2 - a2, c2 - a2, fourth_vertex(a2, b2, c2) - a2);
    if rest.determinant().abs() > 0.0 {
        moved * rest.inverse()
    } else {
        DMat3::IDENTITY
    }
}

/// The outward normal at a closest point: the face normal inside the face, the blend of the corners'
/// vertex normals on an edge or corner (where several faces meet and the face normal alone can give
/// the wrong side).
pub fn surface_normal(face_normal: DVec3, corner_normals: [DVec3; 3], barycentric: [f64; 3]) -> DVec3 {
    if barycentric.iter().all(|w| *w > 1e-9) {
        return face_normal;
    }
    let blended = (0..3).map(|k| corner_normals[k] * barycentric[k]).sum::<DVec3>();
    let blended = blended.normalize_or_zero();
    if blended == DVec3::ZERO {
        face_normal
    } else {
        blended
    }
}

/// `a b^T`.
fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

fn flatten(lists: Vec<Vec<u32>>) -> (Vec<u32>, Vec<u32>) {
    let mut offsets = Vec::with_capacity(lists.len() + 1);
    offsets.push(0);
    let mut flat = Vec::new();
    for list in lists {
        flat.extend(list);
        offsets.push(flat.len() as u32);
    }
    (offsets, flat)
}

fn check_garment(positions: &[DVec3], triangles: &[[u32; 3]]) -> Result<()> {
    if let Some(v) = positions.iter().position(|p| !p.is_finite()) {
        return Err(Error::input(format!("garment vertex {v} has a non-finite position {:?}", positions[v])));
    }
    if let Some(f) = triangles.iter().position(|t| t.iter().any(|&v| v as usize >= positions.len())) {
        return Err(Error::input(format!("garment triangle {f} {:?} refers past its {} vertices", triangles[f], positions.len())));
    }
    Ok(())
}
