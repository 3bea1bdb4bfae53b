//! Live marker editing (issue 18): while the user drags a marker's target, the deformed body is
//! previewed from the last correspondence by one small factored solve instead of the whole schedule.
//!
//! The preview moves the last deformed body by a displacement field `d` that minimises the
//! correspondence's own markers-only energy on the displacement, `w_s sum ||D_i - D_j||^2 + w_i sum
//! ||D_j||^2` (SP04's smoothness and identity terms on its gradients `D`), equal to the marker's move
//! at each moved marker and to zero at every other marker and outside the moved marker's region: the
//! source-body vertices nearer (along its edges, at rest) to it than to any other marker, its cell
//! (`REGION_NEIGHBOURS`); the body beyond keeps its exact place, as it is pinned there in a
//! retopology tool. The bound was chosen by measurement (`tests/it/marker_preview.rs`, every marker
//! of the cow preset, a zoo dog walking and a zoo giraffe with its head turned, each moved 2% of D):
//! with the cell, the previewed shirt came nearer the full transfer of the moved job than the unmoved
//! result on 12 of 16, 11 of 16 and 12 of 17 of the markers whose preview moves it (summed distances
//! 0.041 against 0.043 D, 0.044 against 0.050 D, 0.099 against 0.103 D); bounded by the third-nearest
//! other marker instead (three pins round a point of the surface), on the cow on 12 of 24, 0.054
//! against 0.051 D: a wider region slides a limb's whole sleeve where the full correspondence, which
//! re-matches the limb's surface, moves it less.
//!
//! The moved vertices are then put back on the target's surface (closest point,
//! accepted only where the face looks the way the vertex does, as the schedule's matches are).
//!
//! Why not the field on the whole body: measured on the shirt-to-cow preset, a marker moved 4% D,
//! the markers-only field with only the markers pinned displaced all 13,353 vertices and the body
//! half a diagonal away by 0.002-0.004 D, in other directions than the full transfer's. Why not the
//! schedule's last system: its closest-point terms hold every vertex to its old match with weight
//! up to 1000 against a smoothness of 1, so the moved marker would pull a spike out of the body.
//!
//! The region's system is factored at the first preview of a drag and kept for the next ones (same
//! markers moved). What a preview is not: the schedule's matches and the fold relaxation, untangling
//! and crease repair are not run again, so it may fold where a drag is large; the full correspondence
//! runs when the drag ends (the app's final result, the same as `transfer` on the saved job). Only
//! marker *targets* may move: a new source vertex changes which unknowns are fixed.

use std::cell::RefCell;

use glam::{DMat3, DVec3};
use nalgebra_sparse::CsrMatrix;

use crate::bvh::Bvh;
use crate::error::{Error, Result};
use crate::mesh::vertex_normals;
use crate::pcg::{PcgOptions, SpdSolver};
use crate::preconditioner::{CholeskyLayout, Preconditioner, SparseCholesky};
use crate::sparse::FixedSplit;
use crate::topology::Topology;

/// The moved marker's region ends at the distance to its this-nearest other marker (the module note).
const REGION_NEIGHBOURS: usize = 1;

/// Displacements smaller than this share of the target's size (work units) count as none: such a
/// vertex keeps its place exactly.
const STILL: f64 = 1e-9;

/// The work frame of a correspondence: target coordinates `p` map to `rotation^T (p - centre) / unit`.
#[derive(Debug, Clone, Copy)]
pub(super) struct WorkFrame {
    pub rotation: DMat3,
    pub centre: DVec3,
    pub unit: f64,
}

impl WorkFrame {
    fn work_of(&self, p: DVec3) -> DVec3 {
        self.rotation.transpose() * ((p - self.centre) / self.unit)
    }

    fn world_of(&self, p: DVec3) -> DVec3 {
        self.rotation * p * self.unit + self.centre
    }
}

/// What a correspondence keeps for previews of marker moves: its markers-only system factored, its
/// result and its target, all in its work frame. A few times the body's factor in memory, so it is
/// kept only where edits are expected (the app's transfer worker), not in batch runs.
#[derive(Debug, Clone)]
pub struct MarkerEdit {
    /// The markers-only matrix over every unknown (#V vertices, then #F fourth vertices).
    pub(super) base: CsrMatrix<f64>,
    /// The source body at rest (work frame) and its edges: the regions' distances run along them.
    pub(super) rest: Vec<DVec3>,
    pub(super) topology: Topology,
    pub(super) marker_vertices: Vec<u32>,
    /// The markers' targets the result was solved for (work frame).
    pub(super) targets: Vec<DVec3>,
    /// The result, source-body vertices only (work frame).
    pub(super) positions: Vec<DVec3>,
    pub(super) triangles: Vec<[u32; 3]>,
    pub(super) frame: WorkFrame,
    pub(super) target_bvh: Bvh,
    pub(super) target_normals: Vec<DVec3>,
    /// As `CorrespondenceOptions::match_normal_cosine`.
    pub(super) match_normal_cosine: f64,
    /// A marker's target farther than this from the target's surface is refused (work units).
    pub(super) snap_limit: f64,
    /// The last region's factored system, for the markers it was made for.
    pub(super) region: RefCell<Option<Region>>,
}

/// The free unknowns of a drag and their system, factored.
#[derive(Debug, Clone)]
pub(super) struct Region {
    moved: Vec<usize>,
    split: FixedSplit,
    /// Per fixed unknown (`split.fixed` order), the marker it is the vertex of, if any.
    fixed_markers: Vec<Option<usize>>,
    solver: SpdSolver,
    vertices: usize,
}

/// A previewed deformed body.
#[derive(Debug, Clone)]
pub struct MarkerPreview {
    /// #V source-body vertices in the target's shape (target coordinates).
    pub positions: Vec<DVec3>,
    /// The markers (by index) whose target moved.
    pub moved: Vec<usize>,
    /// Vertices the field moved, and of those how many were put back on the target's surface.
    pub displaced: usize,
    pub projected: usize,
    /// Largest final relative residual of the three coordinate solves, and their PCG iterations.
    pub relative_residual: f64,
    pub pcg_iterations: usize,
    /// The free vertices of the moved markers' region, and whether its system was factored for
    /// this preview (the drag's first; the next ones reuse it).
    pub region_vertices: usize,
    pub factored: bool,
}

impl MarkerEdit {
    /// The deformed body with the markers' targets moved to `targets` (target coordinates, one per
    /// marker in the order the correspondence was given; `None` where a marker stays, each moved one
    /// snapped to the target's surface).
    ///
    /// # Errors
    /// `Error::Input` when the marker count differs from the correspondence's, or a target is off the
    /// target's surface; solver errors as `SpdSolver`.
    pub fn preview(&self, targets: &[Option<DVec3>]) -> Result<MarkerPreview> {
        if targets.len() != self.targets.len() {
            return Err(Error::input(format!(
                "a preview moves the markers of the last transfer ({} of them), not {}: transfer again after adding or removing one",
                self.targets.len(),
                targets.len()
            )));
        }
        let mut moves = vec![DVec3::ZERO; targets.len()];
        let mut moved = Vec::new();
        for (k, (wanted, &was)) in targets.iter().zip(&self.targets).enumerate() {
            let Some(wanted) = *wanted else { continue };
            let hit = self.target_bvh.closest_point(self.frame.work_of(wanted)).ok_or_else(|| Error::input("the target body is empty"))?;
            if hit.distance > self.snap_limit {
                return Err(Error::input(format!(
                    "marker {k}: the target point {:?} is {:.3} from the target body, off its surface (limit {:.3})",
                    wanted.to_array(),
                    hit.distance * self.frame.unit,
                    self.snap_limit * self.frame.unit
                )));
            }
            moved.push(k);
            moves[k] = hit.position - was;
        }
        if moved.is_empty() {
            let positions = self.positions.iter().map(|&p| self.frame.world_of(p)).collect();
            return Ok(MarkerPreview { positions, moved, displaced: 0, projected: 0, relative_residual: 0.0, pcg_iterations: 0, region_vertices: 0, factored: false });
        }
        let factored = self.region.borrow().as_ref().is_none_or(|r| r.moved != moved);
        if factored {
            *self.region.borrow_mut() = Some(self.region_of(&moved)?);
        }
        let region = self.region.borrow();
        let region = region.as_ref().ok_or_else(|| Error::internal("marker preview: no region"))?;
        // A_ff d_f = -A_fc d_c: the homogeneous markers-only system, the moves as fixed values and
        // zero at every other fixed unknown.
        let fixed: [Vec<f64>; 3] = std::array::from_fn(|r| region.fixed_markers.iter().map(|m| m.map_or(0.0, |k| moves[k][r])).collect());
        let zero = vec![0.0; self.base.nrows()];
        let reduced: Vec<Vec<f64>> = (0..3).map(|r| region.split.reduced_rhs(&zero, &fixed[r])).collect::<Result<_>>()?;
        let solutions = region.solver.solve_many(&reduced, None)?;
        let full: Vec<Vec<f64>> = (0..3).map(|r| region.split.expand(&solutions[r].x, &fixed[r])).collect();
        let n = self.positions.len();
        let mut positions = self.positions.clone();
        let mut displaced = vec![false; n];
        for (i, p) in positions.iter_mut().enumerate() {
            let d = DVec3::new(full[0][i], full[1][i], full[2][i]);
            if !d.is_finite() {
                return Err(Error::NonFinite { what: format!("marker preview, source vertex {i}") });
            }
            if d.length() > STILL {
                *p += d;
                displaced[i] = true;
            }
        }
        // Back onto the target's surface, where the face found looks the vertex's way.
        let normals = vertex_normals(&positions, &self.triangles);
        let mut is_marker = vec![false; n];
        for &v in &self.marker_vertices {
            is_marker[v as usize] = true;
        }
        let mut projected = 0;
        for i in (0..n).filter(|&i| displaced[i] && !is_marker[i]) {
            let Some(hit) = self.target_bvh.closest_point(positions[i]) else { continue };
            if self.target_normals[hit.point.face as usize].dot(normals[i]) > self.match_normal_cosine {
                positions[i] = hit.position;
                projected += 1;
            }
        }
        Ok(MarkerPreview {
            positions: positions.iter().map(|&p| self.frame.world_of(p)).collect(),
            moved,
            displaced: displaced.iter().filter(|&&d| d).count(),
            projected,
            relative_residual: solutions.iter().map(|s| s.relative_residual).fold(0.0, f64::max),
            pcg_iterations: solutions.iter().map(|s| s.iterations).max().unwrap_or(0),
            region_vertices: region.vertices,
            factored,
        })
    }

    /// The region the markers `moved` drag (see the module note) and its system, factored.
    fn region_of(&self, moved: &[usize]) -> Result<Region> {
        let n = self.positions.len();
        let mut free = vec![false; n];
        for &k in moved {
            let from = self.marker_vertices[k];
            let distances = self.topology.edge_distances(&self.rest, &[from as usize], f64::INFINITY);
            let mut others: Vec<f64> = self.marker_vertices.iter().filter(|&&v| v != from).map(|&v| distances[v as usize]).collect();
            others.sort_by(f64::total_cmp);
            let radius = others.get(REGION_NEIGHBOURS - 1).or(others.last()).copied().unwrap_or(f64::INFINITY);
            for (i, d) in distances.iter().enumerate() {
                free[i] |= *d < radius;
            }
        }
        for &v in &self.marker_vertices {
            free[v as usize] = false;
        }
        let vertices = free.iter().filter(|&&f| f).count();
        // a triangle's fourth vertex is free where its three corners are
        let fixed: Vec<usize> =
            (0..n).filter(|&i| !free[i]).chain((0..self.triangles.len()).filter(|&f| !self.triangles[f].iter().all(|&v| free[v as usize])).map(|f| n + f)).collect();
        let split = FixedSplit::new(&self.base, &fixed)?;
        let fixed_markers = split.fixed.iter().map(|&i| self.marker_vertices.iter().position(|&v| v as usize == i)).collect();
        let options = PcgOptions { tolerance: super::SOLVE_TOLERANCE, ..Default::default() };
        let factor = |m: &CsrMatrix<f64>| Ok(Preconditioner::Cholesky(SparseCholesky::with_layout(m, CholeskyLayout::Chosen)?));
        let solver = SpdSolver::with_preconditioner(split.free_matrix.clone(), &factor)?.named("marker preview").with_options(options);
        Ok(Region { moved: moved.to_vec(), split, fixed_markers, solver, vertices })
    }
}
