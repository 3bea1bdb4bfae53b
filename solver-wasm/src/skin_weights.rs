//! Skin weights of a transferred garment from the skinned target body it was fitted on.
//!
//! Method (after Abdrashitov et al. 2023, "Robust Skin Weights Transfer via Weight Inpainting"):
//! 1. Closest point: each garment vertex takes the barycentric blend of the body's weights at its
//!    closest body surface point. Where the garment hugs the body this is exactly right: the garment
//!    then moves as the skin under it does.
//! 2. Reliability: the closest point is not trusted where
//!    - the vertex is far from the body (`distance_relative` of the body's diagonal: loose parts);
//!    - its normal disagrees with the body's at that point by more than `normal_angle_deg` (either
//!      orientation counts, garments are often single-sided and inconsistently wound);
//!    - the closest-point map jumps: an edge whose two closest points are more than `jump_ratio`
//!      times farther apart than the edge is long. Outside a concave crease (armpits, between the
//!      legs, under the chin) the closest point of an offset surface jumps from one side to the other
//!      (the garment crosses the body's medial axis), so one vertex follows the arm and its neighbour
//!      the chest; both ends of such an edge are marked.
//! 3. Inpainting: the unreliable vertices' weights solve `(-L) w = 0` with the reliable ones fixed, per
//!    joint column, `L` the uniform graph Laplacian of the garment (one sparse Cholesky-preconditioned
//!    PCG system for all columns). Why harmonic and uniform: harmonic interpolation obeys the maximum
//!    principle, so every inpainted weight stays in [0, 1] and the columns still sum to 1 (the
//!    constant 1 is harmonic) with no clamping; the squared Laplacian of the paper is smoother but
//!    overshoots below 0 near the fixed border, which then needs clamping and renormalising that moves
//!    the weights off the solve. The uniform Laplacian never fails on the slivers that fitting may
//!    leave (the cotangent one refuses zero-area triangles) and the garments here are near-uniformly
//!    meshed, so the two differ little. A component with no reliable vertex keeps its closest vertex's
//!    closest-point weights as its one fixed value.
//! 4. At most 4 influences: the 4 largest weights, renormalised.

use glam::DVec3;

use crate::bvh::Bvh;
use crate::error::{Error, Result};
use crate::laplacian::unique_edges;
use crate::mesh::{vertex_normals, Mesh};
use crate::pcg::SpdSolver;
use crate::preconditioner::PreconditionerKind;
use crate::shape_transfer::surface_normal;
use crate::skin::VertexSkin;
use crate::sparse::{FixedSplit, Triplets};

/// Thresholds of the reliability test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GarmentSkinOptions {
    /// A vertex farther from the body than this share of the body's diagonal is unreliable. Default 0.05
    /// (the paper's default).
    pub distance_relative: f64,
    /// A vertex whose normal is farther than this from the body's at its closest point is unreliable.
    /// Default 60 degrees (the paper uses 30 on smooth bodies; the low-poly fox's facets turn by 30
    /// degrees from one triangle to the next).
    pub normal_angle_deg: f64,
    /// Closest points of an edge's ends farther apart than this many edge lengths mark a jump. Default 3.
    pub jump_ratio: f64,
}

impl Default for GarmentSkinOptions {
    fn default() -> Self {
        GarmentSkinOptions { distance_relative: 0.05, normal_angle_deg: 60.0, jump_ratio: 3.0 }
    }
}

/// The garment's weights and why some were inpainted.
#[derive(Debug, Clone)]
pub struct GarmentSkin {
    /// #Vg weights (joints index the body's skin joints).
    pub skin: VertexSkin,
    /// #Vg true where the weights were inpainted.
    pub inpainted: Vec<bool>,
    /// Vertices too far from the body.
    pub far: usize,
    /// Vertices whose normal disagrees with the body's.
    pub normal_disagrees: usize,
    /// Vertices at an end of a jump in the closest-point map.
    pub jumps: usize,
    /// PCG iterations of the inpainting solve (0 when nothing was inpainted).
    pub iterations: usize,
}

/// Weights for the garment `positions` (#Vg) / `triangles` (#Fg) fitted on `body` (with its `bvh`
/// and #Vb `body_skin`).
///
/// # Errors
/// `Error::Input` when `body_skin` does not match the body or the garment is empty or has an
/// out-of-range index; solver errors naming "garment skin weights".
pub fn garment_skin(body: &Mesh, bvh: &Bvh, body_skin: &VertexSkin, positions: &[DVec3], triangles: &[[u32; 3]], options: &GarmentSkinOptions) -> Result<GarmentSkin> {
    if body_skin.len() != body.vertex_count() {
        return Err(Error::input(format!("{}: {} skin weights for {} vertices", body.name, body_skin.len(), body.vertex_count())));
    }
    let n = positions.len();
    if n == 0 || triangles.is_empty() {
        return Err(Error::input("garment skin weights: the garment is empty"));
    }
    if let Some(v) = positions.iter().position(|p| !p.is_finite()) {
        return Err(Error::NonFinite { what: format!("garment skin weights: garment vertex {v} is {:?}", positions[v]) });
    }
    let edges = unique_edges(n, triangles)?;

    // Dense columns over the joints the body uses.
    let mut column_of = std::collections::HashMap::new();
    let mut column_joint: Vec<u16> = Vec::new();
    for (j, w) in body_skin.joints.iter().zip(&body_skin.weights) {
        for k in 0..4 {
            if w[k] > 0.0 {
                column_of.entry(j[k]).or_insert_with(|| {
                    column_joint.push(j[k]);
                    column_joint.len() - 1
                });
            }
        }
    }
    let columns = column_joint.len();
    if columns == 0 {
        return Err(Error::input(format!("{}: the body's skin has no positive weight", body.name)));
    }

    // 1. closest points
    let face_normals = body.face_normals();
    let body_normals = body.vertex_normals();
    let garment_normals = vertex_normals(positions, triangles);
    let mut weights = vec![vec![0.0; columns]; n];
    let mut closest = Vec::with_capacity(n);
    let mut distance = Vec::with_capacity(n);
    let mut normal_ok = Vec::with_capacity(n);
    let cos_limit = options.normal_angle_deg.to_radians().cos();
    for (v, &p) in positions.iter().enumerate() {
        let hit = bvh.closest_point(p).ok_or_else(|| Error::input(format!("{}: the body has no triangles", body.name)))?;
        let tri = body.triangles[hit.point.face as usize];
        for (corner, &b) in tri.iter().zip(&hit.point.barycentric) {
            let (j, w) = (body_skin.joints[*corner as usize], body_skin.weights[*corner as usize]);
            for k in 0..4 {
                if w[k] > 0.0 {
                    weights[v][column_of[&j[k]]] += b * w[k] as f64;
                }
            }
        }
        let body_normal = surface_normal(face_normals[hit.point.face as usize], tri.map(|c| body_normals[c as usize]), hit.point.barycentric);
        let g = garment_normals[v];
        normal_ok.push(g == DVec3::ZERO || body_normal == DVec3::ZERO || g.dot(body_normal).abs() >= cos_limit);
        closest.push(hit.position);
        distance.push(hit.distance);
    }

    // 2. reliability
    let far_limit = options.distance_relative * body.diagonal();
    let mut reliable: Vec<bool> = (0..n).map(|v| distance[v] <= far_limit && normal_ok[v]).collect();
    let far = distance.iter().filter(|&&d| d > far_limit).count();
    let normal_disagrees = normal_ok.iter().filter(|&&ok| !ok).count();
    let mut at_jump = vec![false; n];
    let floor = 1e-9 * body.diagonal();
    for &(a, b) in &edges {
        let (a, b) = (a as usize, b as usize);
        if closest[a].distance(closest[b]) > options.jump_ratio * positions[a].distance(positions[b]) + floor {
            at_jump[a] = true;
            at_jump[b] = true;
        }
    }
    let jumps = at_jump.iter().filter(|&&j| j).count();
    for v in 0..n {
        reliable[v] &= !at_jump[v];
    }
    // A component without a reliable vertex keeps its closest vertex's weights.
    let component = components(n, &edges);
    let mut best: std::collections::HashMap<usize, usize> = std::collections::HashMap::new();
    let mut has_reliable = std::collections::HashSet::new();
    for v in 0..n {
        if reliable[v] {
            has_reliable.insert(component[v]);
        }
        let slot = best.entry(component[v]).or_insert(v);
        if distance[v] < distance[*slot] {
            *slot = v;
        }
    }
    for (c, &v) in &best {
        if !has_reliable.contains(c) {
            reliable[v] = true;
        }
    }

    // 3. inpainting
    let inpainted: Vec<bool> = reliable.iter().map(|r| !r).collect();
    let mut iterations = 0;
    if inpainted.iter().any(|&i| i) {
        let mut q = Triplets::with_capacity(n, n, n + 4 * edges.len());
        for &(a, b) in &edges {
            let (a, b) = (a as usize, b as usize);
            q.push(a, b, -1.0);
            q.push(b, a, -1.0);
            q.push(a, a, 1.0);
            q.push(b, b, 1.0);
        }
        let q = q.to_csr("garment skin weights")?;
        let fixed: Vec<usize> = (0..n).filter(|&v| reliable[v]).collect();
        let split = FixedSplit::new(&q, &fixed)?;
        let solver = SpdSolver::new(split.free_matrix.clone(), PreconditionerKind::Cholesky)?.named("garment skin weights");
        let zero = vec![0.0; n];
        let mut rhs = Vec::with_capacity(columns);
        let mut fixed_values = Vec::with_capacity(columns);
        for c in 0..columns {
            let values: Vec<f64> = fixed.iter().map(|&v| weights[v][c]).collect();
            rhs.push(split.reduced_rhs(&zero, &values)?);
            fixed_values.push(values);
        }
        let solutions = solver.solve_many(&rhs, None)?;
        for (c, solution) in solutions.iter().enumerate() {
            iterations = iterations.max(solution.iterations);
            let full = split.expand(&solution.x, &fixed_values[c]);
            for v in 0..n {
                weights[v][c] = full[v];
            }
        }
    }

    // 4. four influences
    let mut skin = VertexSkin::default();
    for (v, row) in weights.iter().enumerate() {
        let mut influences: Vec<(u16, f64)> = row.iter().enumerate().map(|(c, &w)| (column_joint[c], w)).collect();
        let (joints, w) =
            VertexSkin::strongest_four(&mut influences).ok_or_else(|| Error::NonFinite { what: format!("garment skin weights: vertex {v} has no positive weight ({row:?})") })?;
        skin.joints.push(joints);
        skin.weights.push(w);
    }
    Ok(GarmentSkin { skin, inpainted, far, normal_disagrees, jumps, iterations })
}

/// Connected component of each of `n` vertices over `edges` (union-find; labels are root vertices).
fn components(n: usize, edges: &[(u32, u32)]) -> Vec<usize> {
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut v: usize) -> usize {
        while parent[v] != v {
            parent[v] = parent[parent[v]];
            v = parent[v];
        }
        v
    }
    for &(a, b) in edges {
        let (ra, rb) = (root(&mut parent, a as usize), root(&mut parent, b as usize));
        if ra != rb {
            parent[ra.max(rb)] = ra.min(rb);
        }
    }
    (0..n).map(|v| root(&mut parent, v)).collect()
}
