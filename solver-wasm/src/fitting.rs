//! Fitting (paper eq. 3): restores the garment's clearance on the target, keeps its openings' design,
//! and leaves no vertex inside the body or inside an inner garment.
//!
//! Each iteration (default 5) finds, for every garment vertex `y_i`, the closest point `b_i` and
//! outward normal `n_i` of the collision surface (normal-compatible: among faces facing the way the
//! garment does, when one lies near), and solves the linear least squares
//!
//! `sum_i (n_i^T (y_i - b_i) - t_i)^2 + lambda1 sum_i ||y_i - yhat_i||^2
//!  + lambda2 sum_hems sum_{i in H} ||y_i - (yhat_i + (g_H d_src_i - d_trg_i) n_H)||^2
//!  + mu sum_edges ||(y_a - y_b) - (yhat_a - yhat_b)||^2`
//!
//! with `t_i = max(s_i eps_i, margin)` (the scaled source clearance, never less than `min_clearance`
//! times the target's diagonal, so a vertex that sat inside the source body is brought out), `yhat` the
//! shape-transferred garment, and every boundary loop of the garment a hem with its best-fit plane
//! (`n_H`, distances `d`) on the source garment and on `yhat`, and `g_H` the opening's growth (its mean
//! radius on `yhat` over that on the source; the paper has `s_i`, see `fit`). Changes to the paper,
//! measured:
//! - the hem term acts along `n_H` only (`lambda2 (n_H^T (y_i - goal_i))^2`): the paper's full 3D pull
//!   to `goal_i` also holds the opening's in-plane size at the shape-transferred one, fighting the
//!   clearance term at every opening (nested tubes: a hem fitted to clearance 0.3 stopped at 0.244, the
//!   rest of the tube at 0.293); along the normal alone it keeps the opening exactly as flat;
//! - the last term is ours:
//!   the paper's terms are all per vertex, so each vertex would snap on its own and neighbours whose
//!   closest points fall on different body parts (armpits, crotch) would crumple; `mu` keeps the
//!   correction smooth (0 gives eq. 3 exactly).
//!
//! The clearance rows couple x, y and z through `n n^T`, so the unknowns are interleaved (`3 i + c`)
//! and solved as one `3 #V` system. Its pattern never changes (every vertex block is stored full), so
//! the values are rewritten in place each iteration and `SpdSolver::refactor` reuses the Cholesky's
//! symbolic analysis.
//!
//! **Penetration.** After the iterations, every vertex still inside (signed distance < 0: the closest
//! point's outward normal points away from it) gets its clearance row weighted `push_out_weight` (a
//! hard-ish constraint to `b + margin n`, the vertex may still slide along the surface) and the system
//! is re-solved, up to `push_out_rounds` times, so neighbours follow smoothly; vertices once pushed stay
//! weighted. Whatever is still inside after that is projected out along its normal.
//!
//! **Layers.** `CollisionSurface::with_layers` takes the body and the already-fitted inner garments. Each
//! layer keeps its own BVH (not one merged BVH): "inside" an open garment shell means between it and
//! the body, which a merged nearest point cannot tell when the body is the nearer surface. A vertex is
//! inside when it is inside any layer (for a garment layer, only where its closest point is not on the
//! garment's boundary); otherwise its nearest layer gives the clearance. Inner garments are oriented
//! outward (flipped if most of their normals face the body).

use std::rc::Rc;

use glam::DVec3;
use nalgebra_sparse::CsrMatrix;
use serde::{Deserialize, Serialize};

use crate::bvh::Bvh;
use crate::error::{Error, Result};
use crate::mesh::{vertex_normals, Mesh, SurfacePoint};
use crate::pcg::{PcgOptions, SolveRoute, SpdSolver};
use crate::preconditioner::PreconditionerKind;
use crate::shape_transfer::surface_normal;
use crate::solve_context::SolveContext;
use crate::sparse::Triplets;
use crate::topology::Topology;

/// Options of `Fitting`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FittingOptions {
    /// Closest-point / least-squares rounds. Default 5 (the clearance error stops changing after 3-4
    /// on the shirt).
    pub iterations: usize,
    /// `lambda1`, damping toward the shape-transferred garment, relative to the clearance weight 1.
    /// Default 0.05: the clearance reaches ~95% of its target per round, the shape barely drifts.
    pub damping: f64,
    /// `lambda2`, the hem term. Default 10: every preset's openings end within 1.3 of the source's
    /// planarity (at 1 the fox's collar was 2.6 and the female shirt's hem 2.0). An outer garment's
    /// stiff hem lying over trousers stays outside them because an inner garment only counts as
    /// enclosing a point that lies within its shell band (`GARMENT_SHELL_DEPTH`).
    pub hem_weight: f64,
    /// `mu`, smoothness of the correction along garment edges. Default 1.
    pub smoothness: f64,
    /// Least clearance, relative to the collision surface's `extent`. Default 1e-3.
    pub min_clearance: f64,
    /// Re-solves with inside vertices constrained. Default 3.
    pub push_out_rounds: usize,
    /// Weight of a constrained vertex's clearance row. Default 100.
    pub push_out_weight: f64,
    /// Extra local/global sweeps per round of the drape (see the module notes), each one more local
    /// step and one more solve with the round's factor (no factorization). 0 keeps the rounds' own
    /// sweep only. Default 2, chosen on the 35 zoo characters (tests/it/support/zoo.rs, shirt): 0, 2
    /// and 6 left 2, 15 and 13 of them with `garment_turned` <= 1% (median 1.51%, 1.18%, 1.24%) and
    /// 23, 28 and 29 with every hem within 1.5.
    pub drape_sweeps: usize,
    /// The drape's local step on (default): the edge term's targets are the triangles' own shapes
    /// turned to fit (and to face their side of the body). Off, they are the shape-transferred edges
    /// `yhat_a - yhat_b` of eq. 3 as the paper has it, and `drape_sweeps` is ignored.
    pub drape: bool,
    /// Rings of vertices around the fitted garment's triangles turned over against the body that the
    /// untangling over the body (`garment_untangle`) moves with them; 0 turns it off. Default 0
    /// (off). The rings to ask for, 2, were chosen on the 35 zoo characters alone: 1, 2 and 3 rings
    /// left 24, 32 and 34 of them with `garment_turned` <= 1% (15 without) and the print's worst
    /// anisotropy at 1.75, 1.58 and 1.81. No preset chose a number here; it stays off because, where
    /// a print is brushed over an untangled crumple, the spread material shears it past the texture
    /// issue's 1.05 (its test, a chest dab on the cow, 1.047 -> 1.068); the zoo has no brushed
    /// print, so that is measured on the one case that has. The figures are in `garment_untangle`'s
    /// note.
    pub untangle_rings: usize,
}

impl Default for FittingOptions {
    fn default() -> Self {
        Self {
            iterations: 5,
            damping: 0.05,
            hem_weight: 10.0,
            smoothness: 1.0,
            min_clearance: 1e-3,
            push_out_rounds: 3,
            push_out_weight: 100.0,
            drape_sweeps: 2,
            drape: true,
            untangle_rings: 0,
        }
    }
}

impl FittingOptions {
    /// `Err` names the first key out of range and what it takes (the job reports it as
    /// `options.fitting.<key> ...`).
    pub fn check(&self) -> std::result::Result<(), String> {
        let weights = [
            ("damping", self.damping),
            ("hem_weight", self.hem_weight),
            ("smoothness", self.smoothness),
            ("min_clearance", self.min_clearance),
            ("push_out_weight", self.push_out_weight),
        ];
        for (key, value) in weights {
            if !(value.is_finite() && value >= 0.0) {
                return Err(format!("{key} is {value}: it takes a finite number >= 0"));
            }
        }
        if !(self.damping > 0.0) {
            return Err("damping is 0: it is what keeps the fitting's system definite; give it a weight > 0".into());
        }
        if self.untangle_rings > 8 {
            return Err(format!("untangle_rings is {}: it takes 0 (off) to 8 rings around the turned triangles", self.untangle_rings));
        }
        if self.drape_sweeps > 20 {
            return Err(format!("drape_sweeps is {}: it takes 0 to 20 (each is one more solve per round)", self.drape_sweeps));
        }
        Ok(())
    }
}

/// How deep beneath an inner garment a point still counts as inside it, relative to the body's
/// extent: a few times a garment's clearance over the body.
pub const GARMENT_SHELL_DEPTH: f64 = 0.02;

/// A closest point on a collision surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceHit {
    /// 0 = the body, k = the k-th inner garment.
    pub layer: usize,
    pub point: SurfacePoint,
    pub position: DVec3,
    /// Unit outward normal at the point.
    pub normal: DVec3,
    /// `(query - position) . normal`-signed distance: negative inside.
    pub signed_distance: f64,
}

#[derive(Debug, Clone)]
struct Layer {
    triangles: Vec<[u32; 3]>,
    bvh: Bvh,
    face_normals: Vec<DVec3>,
    vertex_normals: Vec<DVec3>,
    /// Per face, whether edge k (corners k, k + 1) is a boundary edge; empty for the body.
    boundary_edges: Vec<[bool; 3]>,
}

/// The surfaces a garment must stay outside: the target body and the already-fitted inner garments.
#[derive(Debug, Clone)]
pub struct CollisionSurface {
    layers: Vec<Layer>,
    extent: f64,
}

impl CollisionSurface {
    /// The body alone: `positions` (#V), `triangles` (#F, counter-clockwise seen from outside).
    ///
    /// # Errors
    /// `Error::Input` for an empty mesh, a bad index or a non-finite position.
    pub fn new(positions: &[DVec3], triangles: &[[u32; 3]]) -> Result<Self> {
        Self::with_layers((positions, triangles), &[])
    }

    /// The body and inner garments (each `(positions, triangles)`), inner first.
    ///
    /// # Errors
    /// As `new`, for any layer.
    pub fn with_layers(body: (&[DVec3], &[[u32; 3]]), garments: &[(&[DVec3], &[[u32; 3]])]) -> Result<Self> {
        let body_layer = layer(body.0, body.1, false, "collision body")?;
        let mut surface = Self { layers: vec![body_layer], extent: extent(body.0) };
        for (k, (positions, triangles)) in garments.iter().enumerate() {
            let mut garment = layer(positions, triangles, true, &format!("inner garment {k}"))?;
            // Orient outward: most vertex normals should agree with the body's normal below them.
            let agreement: f64 = positions.iter().zip(&garment.vertex_normals).filter_map(|(&p, &n)| surface.closest_on(0, p, None, None).map(|hit| n.dot(hit.normal))).sum();
            if agreement < 0.0 {
                let flipped: Vec<[u32; 3]> = triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
                garment = layer(positions, &flipped, true, &format!("inner garment {k}"))?;
            }
            surface.layers.push(garment);
        }
        Ok(surface)
    }

    /// Surfaces: the body and each inner garment.
    pub fn layer_count(&self) -> usize {
        self.layers.len()
    }

    /// The body's size: twice the largest distance of its vertices from their centroid. The stand-in
    /// for SPEC's `D` (bounding-box diagonal, about as large) in the solver's relative lengths, because
    /// unlike a bounding box it does not change when the inputs are rotated.
    pub fn extent(&self) -> f64 {
        self.extent
    }

    /// The collision point for `query`: the most inside layer if it is inside any, else the nearest.
    /// `facing` (the garment's outward normal there), if given, prefers faces facing the same way.
    pub fn closest(&self, query: DVec3, facing: Option<DVec3>) -> Option<SurfaceHit> {
        self.closest_hinted(query, facing, None)
    }

    /// `closest`, the body's search started from face `hint` (the body face this query's point hit
    /// last round): the same answer (on a tie, the hint's), the tree pruned from the start. The
    /// fitting's queries move little from round to round, so most of each search is skipped.
    pub fn closest_hinted(&self, query: DVec3, facing: Option<DVec3>, hint: Option<u32>) -> Option<SurfaceHit> {
        let mut inside: Option<SurfaceHit> = None;
        let mut nearest: Option<SurfaceHit> = None;
        for k in 0..self.layers.len() {
            let Some(hit) = self.closest_on(k, query, facing, if k == 0 { hint } else { None }) else { continue };
            // A garment is a thin shell: a point is inside it when it lies just beneath it, not when
            // it is far away on the side its normals turn from (a shirt's chest above the trousers'
            // waistband, a sleeve beside a leg). Hits on its edge, or deeper than the shell band, do
            // not count.
            if k > 0 && (self.on_boundary(k, &hit.point) || hit.signed_distance < -GARMENT_SHELL_DEPTH * self.extent) {
                continue;
            }
            if hit.signed_distance < 0.0 && inside.is_none_or(|h| hit.signed_distance < h.signed_distance) {
                inside = Some(hit);
            }
            if nearest.is_none_or(|h| hit.signed_distance.abs() < h.signed_distance.abs()) {
                nearest = Some(hit);
            }
        }
        inside.or(nearest)
    }

    /// Signed distances (#P) of `points` to layer `k` alone (0 the body, k the k-th inner garment),
    /// negative beneath it; `None` where the nearest point is on a garment layer's edge (beside the
    /// garment, neither over nor under it) or the layer is missing.
    pub fn layer_sides(&self, k: usize, points: &[DVec3]) -> Vec<Option<f64>> {
        points
            .iter()
            .map(|&p| {
                let hit = (k < self.layers.len()).then(|| self.closest_on(k, p, None, None)).flatten()?;
                (k == 0 || !self.on_boundary(k, &hit.point)).then_some(hit.signed_distance)
            })
            .collect()
    }

    /// Signed distances (#P) of `points` to the surface, negative inside.
    pub fn signed_distances(&self, points: &[DVec3]) -> Vec<f64> {
        points.iter().map(|&p| self.closest(p, None).map_or(f64::INFINITY, |h| h.signed_distance)).collect()
    }

    fn closest_on(&self, k: usize, query: DVec3, facing: Option<DVec3>, hint: Option<u32>) -> Option<SurfaceHit> {
        let layer = &self.layers[k];
        let found = match hint {
            Some(face) => layer.bvh.closest_point_near(query, face),
            None => layer.bvh.closest_point(query),
        };
        let nearest = self.hit(k, query, found?);
        // Inside or outside is the nearest point's call; the facing filter only picks the clearance's
        // reference among outside points (a compatible face not much farther than the nearest one).
        let Some(facing) = facing else { return Some(nearest) };
        if nearest.signed_distance < 0.0 || layer.face_normals[nearest.point.face as usize].dot(facing) > 0.0 {
            return Some(nearest);
        }
        let reach = 2.0 * nearest.signed_distance + 0.01 * self.extent;
        let accept = |f: u32| layer.face_normals[f as usize].dot(facing) > 0.0;
        let filtered = match hint {
            Some(face) => layer.bvh.closest_point_filtered_near(query, reach, &accept, face),
            None => layer.bvh.closest_point_filtered(query, reach, &accept),
        };
        match filtered {
            Some(found) => {
                let compatible = self.hit(k, query, found);
                Some(if compatible.signed_distance >= 0.0 { compatible } else { nearest })
            }
            None => Some(nearest),
        }
    }

    fn hit(&self, k: usize, query: DVec3, found: crate::bvh::ClosestPoint) -> SurfaceHit {
        let layer = &self.layers[k];
        let tri = layer.triangles[found.point.face as usize];
        let normal = surface_normal(layer.face_normals[found.point.face as usize], tri.map(|v| layer.vertex_normals[v as usize]), found.point.barycentric);
        let signed_distance = if (query - found.position).dot(normal) < 0.0 { -found.distance } else { found.distance };
        SurfaceHit { layer: k, point: found.point, position: found.position, normal, signed_distance }
    }

    fn on_boundary(&self, k: usize, point: &SurfacePoint) -> bool {
        let edges = self.layers[k].boundary_edges[point.face as usize];
        // The point lies on edge e (corners e, e + 1) when the opposite corner's weight is zero.
        (0..3).any(|e| edges[e] && point.barycentric[(e + 2) % 3] <= 1e-12)
    }
}

fn extent(positions: &[DVec3]) -> f64 {
    if positions.is_empty() {
        return 0.0;
    }
    let centroid = positions.iter().copied().sum::<DVec3>() / positions.len() as f64;
    2.0 * positions.iter().map(|p| p.distance(centroid)).fold(0.0, f64::max)
}

fn layer(positions: &[DVec3], triangles: &[[u32; 3]], with_boundary: bool, name: &str) -> Result<Layer> {
    let mesh = plain_mesh(name, positions, triangles);
    mesh.validate()?;
    if triangles.is_empty() {
        return Err(Error::input(format!("{name}: a collision surface needs triangles")));
    }
    let boundary_edges = if with_boundary {
        let topology = Topology::new(&mesh);
        topology.triangle_edges.iter().map(|te| te.map(|e| e != u32::MAX && topology.edge_faces[e as usize].len() == 1)).collect()
    } else {
        Vec::new()
    };
    Ok(Layer { bvh: Bvh::new(&mesh), face_normals: mesh.face_normals(), vertex_normals: mesh.vertex_normals(), triangles: triangles.to_vec(), boundary_edges })
}

/// A `Mesh` with positions and triangles only (for `Bvh` and `Topology`).
pub(crate) fn plain_mesh(name: &str, positions: &[DVec3], triangles: &[[u32; 3]]) -> Mesh {
    Mesh {
        name: name.to_string(),
        positions: positions.to_vec(),
        triangles: triangles.to_vec(),
        uvs: Vec::new(),
        uv_vertex: Vec::new(),
        triangle_uvs: Vec::new(),
        file_vertex_to_vertex: Vec::new(),
        texture: None,
        material_name: None,
        warnings: Vec::new(),
    }
}

/// A hem: a boundary loop with its source plane distances.
#[derive(Debug, Clone)]
struct Hem {
    vertices: Vec<u32>,
    /// Per loop vertex, signed distance to the loop's best-fit plane on the source garment.
    source_distances: Vec<f64>,
    /// Mean distance of the loop's vertices from their centroid on the source garment.
    source_radius: f64,
}

/// The fitted garment.
#[derive(Debug, Clone)]
pub struct FittedGarment {
    /// #Vg positions.
    pub positions: Vec<DVec3>,
    /// Least-squares solves done (iterations + push-out rounds).
    pub solves: usize,
    /// PCG iterations of each solve.
    pub pcg_iterations: Vec<usize>,
    /// Final relative residual of each solve.
    pub pcg_residuals: Vec<f64>,
    /// Vertices constrained by a push-out round.
    pub pushed_out: usize,
    /// Vertices projected out at the end.
    pub projected: usize,
}

/// The eq. 3 system of one garment: its edges, hems and matrix pattern, factored once and refactored
/// per iteration; reused across target bodies.
#[derive(Debug, Clone)]
pub struct Fitting {
    options: FittingOptions,
    vertex_count: usize,
    triangles: Vec<[u32; 3]>,
    edges: Vec<[u32; 2]>,
    /// #Fg x 3 edge index of each triangle's corners k, k + 1 (`u32::MAX` for a collapsed edge).
    triangle_edges: Vec<[u32; 3]>,
    /// #Fg, per triangle the side of the body it faces on the source: +1 outside, -1 inside, 0 neither
    /// clearly (`with_source_facing`); empty: no orientation is imposed.
    source_facing: Vec<f64>,
    hems: Vec<Hem>,
    /// #Vg hem weight of each vertex (lambda2 on hem vertices, else 0).
    hem_weights: Vec<f64>,
    /// The constant part of the matrix (damping, hem, smoothness), in the fixed pattern.
    base: CsrMatrix<f64>,
    /// Per vertex, the value indices of its 3 x 3 diagonal block (row-major).
    blocks: Vec<[usize; 9]>,
    solver: Option<SpdSolver>,
    /// Where the solver's solves go first (`routed`); none: the CPU PCG.
    route: Option<Rc<dyn SolveRoute>>,
}

impl Fitting {
    /// Prepares the fitting of the garment `source_positions` (#Vg) / `triangles` (#Fg); its boundary
    /// loops are its hems.
    ///
    /// # Errors
    /// `Error::Input` for a bad index, a non-finite position or a negative weight.
    pub fn new(source_positions: &[DVec3], triangles: &[[u32; 3]], options: &FittingOptions) -> Result<Self> {
        options.check().map_err(|why| Error::input(format!("fitting: {why}")))?;
        let mesh = plain_mesh("garment", source_positions, triangles);
        mesh.validate()?;
        let topology = Topology::new(&mesh);
        let vertex_count = source_positions.len();
        let mut hems = Vec::new();
        let mut hem_weights = vec![0.0; vertex_count];
        for cycle in topology.boundary_loops.iter().filter(|c| c.len() >= 3) {
            let points: Vec<DVec3> = cycle.iter().map(|&v| source_positions[v as usize]).collect();
            let (centroid, normal) = best_fit_plane(&points);
            let source_radius = points.iter().map(|p| p.distance(centroid)).sum::<f64>() / points.len() as f64;
            hems.push(Hem { vertices: cycle.clone(), source_distances: points.iter().map(|p| (*p - centroid).dot(normal)).collect(), source_radius });
            for &v in cycle {
                hem_weights[v as usize] = options.hem_weight;
            }
        }

        // Fixed pattern: full 3 x 3 vertex blocks and the diagonal couplings of every edge.
        let n = 3 * vertex_count;
        let mut pattern = Triplets::with_capacity(n, n, 9 * vertex_count + 6 * topology.edges.len());
        for v in 0..vertex_count {
            for a in 0..3 {
                for b in 0..3 {
                    pattern.push(3 * v + a, 3 * v + b, 1.0);
                }
            }
        }
        for [a, b] in &topology.edges {
            for c in 0..3 {
                pattern.push(3 * *a as usize + c, 3 * *b as usize + c, 1.0);
                pattern.push(3 * *b as usize + c, 3 * *a as usize + c, 1.0);
            }
        }
        let mut base = pattern.to_csr("fitting pattern")?;
        base.values_mut().iter_mut().for_each(|v| *v = 0.0);
        let index_of = |m: &CsrMatrix<f64>, row: usize, col: usize| -> Result<usize> {
            let offsets = m.row_offsets();
            let cols = &m.col_indices()[offsets[row]..offsets[row + 1]];
            cols.binary_search(&col).map(|k| offsets[row] + k).map_err(|_| Error::internal(format!("fitting: entry ({row}, {col}) missing from the pattern")))
        };
        let mut blocks = Vec::with_capacity(vertex_count);
        for v in 0..vertex_count {
            let mut block = [0usize; 9];
            for a in 0..3 {
                for b in 0..3 {
                    block[3 * a + b] = index_of(&base, 3 * v + a, 3 * v + b)?;
                }
            }
            blocks.push(block);
        }
        let mut edge_entries = Vec::with_capacity(topology.edges.len());
        for [a, b] in &topology.edges {
            let mut entries = [0usize; 6];
            for c in 0..3 {
                entries[2 * c] = index_of(&base, 3 * *a as usize + c, 3 * *b as usize + c)?;
                entries[2 * c + 1] = index_of(&base, 3 * *b as usize + c, 3 * *a as usize + c)?;
            }
            edge_entries.push(entries);
        }
        let values = base.values_mut();
        for v in 0..vertex_count {
            for c in 0..3 {
                values[blocks[v][4 * c]] += options.damping;
            }
        }
        for ([a, b], entries) in topology.edges.iter().zip(&edge_entries) {
            for c in 0..3 {
                values[blocks[*a as usize][4 * c]] += options.smoothness;
                values[blocks[*b as usize][4 * c]] += options.smoothness;
                values[entries[2 * c]] -= options.smoothness;
                values[entries[2 * c + 1]] -= options.smoothness;
            }
        }
        Ok(Self {
            options: options.clone(),
            vertex_count,
            triangles: triangles.to_vec(),
            edges: topology.edges.clone(),
            triangle_edges: topology.triangle_edges.clone(),
            source_facing: Vec::new(),
            hems,
            hem_weights,
            base,
            blocks,
            solver: None,
            route: None,
        })
    }

    /// Solves through `context`'s route (the GPU, where the job's backend chose it).
    pub fn routed(mut self, context: &SolveContext) -> Self {
        self.route = context.route();
        self
    }

    /// The side of the body each garment triangle faces on the source: `cosines` (#Fg) between each
    /// triangle's normal and the source body's under it (`garment_metrics::body_cosines`). A triangle
    /// whose cosine is beyond +-0.5 (SPEC section 5's threshold for facing a side) keeps facing that
    /// side in the drape; the others keep whatever side they face.
    ///
    /// # Errors
    /// `Error::Input` when there is not one cosine per triangle.
    pub fn with_source_facing(mut self, cosines: &[f64]) -> Result<Self> {
        if cosines.len() != self.triangles.len() {
            return Err(Error::input(format!("fitting: {} facing cosines for {} garment triangles", cosines.len(), self.triangles.len())));
        }
        self.source_facing = cosines
            .iter()
            .map(|&c| {
                if c > 0.5 {
                    1.0
                } else if c < -0.5 {
                    -1.0
                } else {
                    0.0
                }
            })
            .collect();
        Ok(self)
    }

    /// Number of hems (boundary loops of three or more vertices).
    pub fn hem_count(&self) -> usize {
        self.hems.len()
    }

    /// Fits `transferred` (#Vg, `yhat`) onto `surface`.
    /// - `clearances` (#Vg): `s_i eps_i`, the target clearance of each vertex (the scale field at its
    ///   closest source-body point times its signed source clearance);
    ///
    /// # Errors
    /// `Error::Input` when the sizes differ or an input is not finite; solver errors.
    pub fn fit(&mut self, transferred: &[DVec3], clearances: &[f64], surface: &CollisionSurface) -> Result<FittedGarment> {
        let n = self.vertex_count;
        if transferred.len() != n || clearances.len() != n {
            return Err(Error::input(format!("fitting: {} positions and {} clearances for a garment of {n} vertices", transferred.len(), clearances.len())));
        }
        if let Some(v) = clearances.iter().position(|x| !x.is_finite()) {
            return Err(Error::input(format!("fitting: garment vertex {v} has clearance {}", clearances[v])));
        }
        if let Some(v) = transferred.iter().position(|p| !p.is_finite()) {
            return Err(Error::input(format!("fitting: transferred vertex {v} is {:?}", transferred[v])));
        }
        let options = self.options.clone();
        let margin = options.min_clearance * surface.extent();
        let targets: Vec<f64> = clearances.iter().map(|c| c.max(margin)).collect();

        // Constant right-hand side: damping, hems, smoothness (L yhat).
        let mut base_rhs = vec![0.0; 3 * n];
        for i in 0..n {
            let pull = transferred[i] * options.damping;
            for c in 0..3 {
                base_rhs[3 * i + c] += pull[c];
            }
        }
        // Hem rows: along the hem's plane normal only (see the module notes).
        let mut hem_rows: Vec<(usize, DVec3, f64)> = Vec::new();
        for hem in &self.hems {
            let points: Vec<DVec3> = hem.vertices.iter().map(|&v| transferred[v as usize]).collect();
            let (centroid, normal) = best_fit_plane(&points);
            // The opening's own growth (its radius now over its radius on the source), not the body's
            // scale s_i: an opening that the shape transfer widened or narrowed more than s says stays
            // as flat as it was for its size, which is what hem_planarity measures (on the cow the
            // collar came out 3.2x less flat with s_i).
            let radius = points.iter().map(|p| p.distance(centroid)).sum::<f64>() / points.len() as f64;
            let growth = if hem.source_radius > 0.0 { radius / hem.source_radius } else { 1.0 };
            for (k, &v) in hem.vertices.iter().enumerate() {
                let v = v as usize;
                let target_distance = (points[k] - centroid).dot(normal);
                let goal = points[k] + normal * (growth * hem.source_distances[k] - target_distance);
                hem_rows.push((v, normal, normal.dot(goal)));
                let pull = normal * (self.hem_weights[v] * normal.dot(goal));
                for c in 0..3 {
                    base_rhs[3 * v + c] += pull[c];
                }
            }
        }
        let drape = Drape::new(transferred, &self.triangles, &self.edges);

        let facing_sign = facing_sign(transferred, &self.triangles, surface);

        let mut y = transferred.to_vec();
        // the body faces each vertex, and each triangle's centroid, hit last: the next round's
        // searches start there (the same answers, sooner)
        let mut vertex_hints: Vec<Option<u32>> = vec![None; n];
        let mut triangle_hints: Vec<Option<u32>> = vec![None; self.triangles.len()];
        let mut constrained = vec![false; n];
        let mut pcg_iterations = Vec::new();
        let mut pcg_residuals = Vec::new();
        let rounds = options.iterations + options.push_out_rounds;
        for round in 0..rounds {
            let hits = garment_hits(&y, &self.triangles, facing_sign, surface, &mut vertex_hints)?;
            if round >= options.iterations {
                let mut any = false;
                for (i, hit) in hits.iter().enumerate() {
                    if hit.signed_distance < 0.0 && !constrained[i] {
                        constrained[i] = true;
                        any = true;
                    }
                }
                if !any && hits.iter().all(|h| h.signed_distance >= 0.0) {
                    break;
                }
            }
            let mut matrix = self.base.clone();
            let mut rhs = base_rhs.clone();
            {
                let values = matrix.values_mut();
                for &(v, normal, _) in &hem_rows {
                    for a in 0..3 {
                        for b in 0..3 {
                            values[self.blocks[v][3 * a + b]] += self.hem_weights[v] * normal[a] * normal[b];
                        }
                    }
                }
                for (i, hit) in hits.iter().enumerate() {
                    let weight = if constrained[i] { options.push_out_weight } else { 1.0 };
                    let target = targets[i];
                    let nrm = hit.normal;
                    for a in 0..3 {
                        for b in 0..3 {
                            values[self.blocks[i][3 * a + b]] += weight * nrm[a] * nrm[b];
                        }
                    }
                    let along = weight * (target + nrm.dot(hit.position));
                    for c in 0..3 {
                        rhs[3 * i + c] += along * nrm[c];
                    }
                }
            }
            let solver = match self.solver.take() {
                Some(mut solver) => {
                    solver.refactor(matrix)?;
                    solver
                }
                None => {
                    let solver = SpdSolver::new(matrix, PreconditionerKind::Cholesky)?.named("fitting").with_options(PcgOptions { tolerance: 1e-10, max_iterations: 2_000 });
                    match &self.route {
                        Some(route) => solver.routed(route.clone()),
                        None => solver,
                    }
                }
            };
            // Local/global sweeps of the drape with this round's factor: the edge targets are the
            // triangles' shapes turned to fit the current garment (and to face the side of the body
            // they faced on the source).
            let sweeps = if options.drape { options.drape_sweeps } else { 0 };
            for _ in 0..=sweeps {
                let edge_targets = if options.drape {
                    drape.edge_targets(&y, surface, &self.source_facing, &self.triangles, &self.triangle_edges, &mut triangle_hints)
                } else {
                    drape.fallback.clone()
                };
                let mut rhs = rhs.clone();
                for ([a, b], d) in self.edges.iter().zip(&edge_targets) {
                    let d = *d * options.smoothness;
                    for c in 0..3 {
                        rhs[3 * *a as usize + c] += d[c];
                        rhs[3 * *b as usize + c] -= d[c];
                    }
                }
                let warm: Vec<f64> = y.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
                let solution = solver.solve(&rhs, Some(&warm));
                let solution = match solution {
                    Ok(solution) => solution,
                    Err(error) => {
                        self.solver = Some(solver);
                        return Err(error);
                    }
                };
                pcg_iterations.push(solution.iterations);
                pcg_residuals.push(solution.relative_residual);
                for i in 0..n {
                    y[i] = DVec3::new(solution.x[3 * i], solution.x[3 * i + 1], solution.x[3 * i + 2]);
                }
            }
            self.solver = Some(solver);
        }

        // Last resort: project what is still inside out along its normal; again, twice as far out,
        // where that left a vertex inside (a fold of an inner garment whose interpolated normal
        // leads back under it) or put it inside another layer, a few times.
        let mut projected = 0;
        for round in 0..6 {
            let hits = garment_hits(&y, &self.triangles, facing_sign, surface, &mut vertex_hints)?;
            let mut any = false;
            for (i, hit) in hits.iter().enumerate() {
                if hit.signed_distance < 0.0 {
                    y[i] = hit.position + hit.normal * (margin * f64::from(1u32 << round));
                    projected += 1;
                    any = true;
                }
            }
            if !any {
                break;
            }
        }
        if let Some(v) = y.iter().position(|p| !p.is_finite()) {
            return Err(Error::NonFinite { what: format!("fitting: garment vertex {v} is {:?}", y[v]) });
        }
        Ok(FittedGarment { positions: y, solves: pcg_iterations.len(), pcg_iterations, pcg_residuals, pushed_out: constrained.iter().filter(|c| **c).count(), projected })
    }
}

/// The drape's local step (as-rigid-as-possible, Sorkine and Alexa 2007, in the manner of projective
/// dynamics, Bouaziz et al. 2014): each garment triangle keeps the shape it has after the shape
/// transfer, turned by the rotation that best fits it to the current garment in the plane of the side
/// it must face. A triangle that faced the body's outside on the source (or its inside) and now faces
/// the other way is fitted in its mirror plane (its normal reflected across the body's tangent plane),
/// so its target faces the right way again with the same tilt; the global step (the fitting's edge
/// term) then pulls the crumple out instead of keeping it.
struct Drape {
    /// #Fg rest shapes: the edges corner 0 -> 1 and 0 -> 2 in the triangle's own 2D frame, as the
    /// columns `[[p00, p01], [p10, p11]]`; `None` for a triangle of (nearly) zero area.
    rest: Vec<Option<[[f64; 2]; 2]>>,
    /// #E `yhat_a - yhat_b`: the target of an edge none of whose triangles has a rest shape.
    fallback: Vec<DVec3>,
}

impl Drape {
    fn new(positions: &[DVec3], triangles: &[[u32; 3]], edges: &[[u32; 2]]) -> Self {
        let rest = triangles
            .iter()
            .map(|tri| {
                let [a, b, c] = tri.map(|v| positions[v as usize]);
                let (e1, e2) = (b - a, c - a);
                let length = e1.length();
                let normal = e1.cross(e2);
                // zero area against the edges' own lengths (scale-free)
                if !(length > 0.0) || normal.length() <= 1e-12 * (length * length + e2.length_squared()) {
                    return None;
                }
                let u = e1 / length;
                let v = normal.normalize().cross(u);
                Some([[length, e2.dot(u)], [0.0, e2.dot(v)]])
            })
            .collect();
        let fallback = edges.iter().map(|&[a, b]| positions[a as usize] - positions[b as usize]).collect();
        Self { rest, fallback }
    }

    /// Per garment edge (#E, `[a, b]`), the target of `y_a - y_b`: the mean over the edge's triangles
    /// of its rest edge turned by the triangle's fitted rotation. `surface` gives the body's side
    /// (its outward normal nearest to each triangle); `facing` is `Fitting`'s
    /// `source_facing` (empty: no side imposed); `triangles` and `triangle_edges` the garment's;
    /// `hints` (#F) the body face each triangle's centroid hit last (searches start there; updated).
    fn edge_targets(&self, y: &[DVec3], surface: &CollisionSurface, facing: &[f64], triangles: &[[u32; 3]], triangle_edges: &[[u32; 3]], hints: &mut [Option<u32>]) -> Vec<DVec3> {
        let edge_count = self.fallback.len();
        let mut sum = vec![DVec3::ZERO; edge_count];
        let mut count = vec![0u32; edge_count];
        for (f, rest) in self.rest.iter().enumerate() {
            let tri = triangles[f];
            let Some(rest) = *rest else { continue };
            if triangle_edges[f].contains(&u32::MAX) {
                continue;
            }
            let [a, b, c] = tri.map(|v| y[v as usize]);
            let (f1, f2) = (b - a, c - a);
            let current = (f1.cross(f2) + (c - b).cross(a - b) + (a - c).cross(b - c)).normalize_or_zero();
            let side = facing.get(f).copied().unwrap_or(0.0);
            // the side is judged as SPEC's `garment_turned` judges it: against the surface nearest
            // to the triangle's centroid, whichever way that faces
            let body = match (side != 0.0).then(|| surface.closest_hinted((a + b + c) / 3.0, None, hints[f])).flatten() {
                Some(hit) => {
                    if hit.layer == 0 {
                        hints[f] = Some(hit.point.face);
                    }
                    hit.normal
                }
                None => DVec3::ZERO,
            };
            let mut normal = current;
            if side != 0.0 && side * current.dot(body) < 0.0 {
                normal = current - 2.0 * current.dot(body) * body;
            }
            if normal == DVec3::ZERO {
                normal = if side != 0.0 { side * body } else { continue };
            }
            let t1 = normal.any_orthonormal_vector();
            let t2 = normal.cross(t1);
            // The best rotation of the rest edges onto the current ones in the plane's frame,
            // R = argmin sum_k ||R p_k - q_k||^2 over the three edges (corner k -> k + 1, so the fit
            // does not depend on which corner comes first): in 2D, the angle of the rotation part of
            // S = sum_k q_k p_k^T.
            let rest_edges = [[rest[0][0], rest[1][0]], [rest[0][1] - rest[0][0], rest[1][1] - rest[1][0]], [-rest[0][1], -rest[1][1]]];
            let current_edges = [f1, f2 - f1, -f2].map(|e| [e.dot(t1), e.dot(t2)]);
            let (mut s00, mut s01, mut s10, mut s11) = (0.0, 0.0, 0.0, 0.0);
            for (p, q) in rest_edges.iter().zip(&current_edges) {
                s00 += q[0] * p[0];
                s01 += q[0] * p[1];
                s10 += q[1] * p[0];
                s11 += q[1] * p[1];
            }
            let angle = (s10 - s01).atan2(s00 + s11);
            let (sin, cos) = angle.sin_cos();
            let corner_edges = rest_edges.map(|p| t1 * (cos * p[0] - sin * p[1]) + t2 * (sin * p[0] + cos * p[1]));
            for k in 0..3 {
                let e = triangle_edges[f][k] as usize;
                let (from, to) = (tri[k], tri[(k + 1) % 3]);
                // the edge target is for y_a - y_b with a < b
                sum[e] += if from < to { -corner_edges[k] } else { corner_edges[k] };
                count[e] += 1;
            }
        }
        sum.iter().zip(&count).zip(&self.fallback).map(|((s, &c), fallback)| if c > 0 { *s / c as f64 } else { *fallback }).collect()
    }
}

/// The signed clearance (#V) of each vertex of a garment (`positions` #V, `triangles`) to `surface`,
/// measured as `Fitting::fit` measures it (normal-compatible closest points): the `eps` of the source
/// garment on the source surface.
///
/// # Errors
/// `Error::Input` for an empty surface.
pub fn garment_clearances(positions: &[DVec3], triangles: &[[u32; 3]], surface: &CollisionSurface) -> Result<Vec<f64>> {
    let sign = facing_sign(positions, triangles, surface);
    Ok(garment_hits(positions, triangles, sign, surface, &mut vec![None; positions.len()])?.iter().map(|h| h.signed_distance).collect())
}

/// Which way a garment faces relative to the surface: +1 when its vertex normals mostly agree with
/// the surface's outward normals, -1 when the garment was modelled inside out.
fn facing_sign(positions: &[DVec3], triangles: &[[u32; 3]], surface: &CollisionSurface) -> f64 {
    let normals = vertex_normals(positions, triangles);
    let agreement: f64 = positions.iter().zip(&normals).filter_map(|(&p, &n)| surface.closest(p, None).map(|h| h.normal.dot(n))).sum();
    if agreement < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// Per garment vertex its hit on the collision surface; `hints` (#V) holds the body face each
/// vertex hit last (searches start there) and is updated.
fn garment_hits(y: &[DVec3], triangles: &[[u32; 3]], facing_sign: f64, surface: &CollisionSurface, hints: &mut [Option<u32>]) -> Result<Vec<SurfaceHit>> {
    let normals = vertex_normals(y, triangles);
    y.iter()
        .zip(&normals)
        .zip(hints.iter_mut())
        .map(|((&p, &n), hint)| {
            let facing = if n == DVec3::ZERO { None } else { Some(n * facing_sign) };
            let hit = surface.closest_hinted(p, facing, *hint).ok_or_else(|| Error::input("fitting: the collision surface is empty"))?;
            if hit.layer == 0 {
                *hint = Some(hit.point.face);
            }
            Ok(hit)
        })
        .collect()
}

/// The best-fit plane of `points` (a loop, in order): `(centroid, unit normal)`, the normal the
/// least-variance direction, oriented along the loop's Newell normal (right-hand rule over its order).
pub fn best_fit_plane(points: &[DVec3]) -> (DVec3, DVec3) {
    if points.is_empty() {
        return (DVec3::ZERO, DVec3::Z);
    }
    let centroid = points.iter().copied().sum::<DVec3>() / points.len() as f64;
    let mut covariance = [[0.0; 3]; 3];
    for p in points {
        let d = *p - centroid;
        for a in 0..3 {
            for b in 0..3 {
                covariance[a][b] += d[a] * d[b];
            }
        }
    }
    let normal = smallest_eigenvector(covariance);
    let mut newell = DVec3::ZERO;
    for k in 0..points.len() {
        let (a, b) = (points[k] - centroid, points[(k + 1) % points.len()] - centroid);
        newell += a.cross(b);
    }
    (centroid, if normal.dot(newell) < 0.0 { -normal } else { normal })
}

/// Unit eigenvector of the smallest eigenvalue of a symmetric 3 x 3 matrix, by cyclic Jacobi rotations.
fn smallest_eigenvector(mut a: [[f64; 3]; 3]) -> DVec3 {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..32 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        let scale = a[0][0].abs() + a[1][1].abs() + a[2][2].abs();
        if off <= 1e-15 * scale || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() <= f64::MIN_POSITIVE {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let k = (0..3).min_by(|&i, &j| a[i][i].total_cmp(&a[j][j])).unwrap_or(2);
    DVec3::new(v[0][k], v[1][k], v[2][k]).normalize_or(DVec3::Z)
}
