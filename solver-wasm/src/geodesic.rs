//! Closed loops drawn on a surface and their lengths: the scale stage's measurements (SPEC section 1).
//!
//! A loop is an ordered list of surface points (where the user clicked); its geodesic measure is the
//! closed path through them, in order, that is shortest on the surface: one exact polyhedral geodesic
//! per pair of consecutive points (`geodesic_path`: an edge-graph start straightened by unfolding the
//! strip of faces it crosses and pulling it taut, re-routed around vertices until locally shortest).
//! The tape measure (`girth`) reads the plane section through the points as a tailor's tape would.
//!
//! # Measured (tests/it/geodesic.rs, release build, native; the same cases pass under wasm-pack --node)
//! - Jittered cylinders with random diagonals, 32 x 12, 64 x 24 and 128 x 48 quads, a 4-point loop at
//!   one height: geodesic -0.185 %, -0.048 %, -0.011 % from 2 pi r (the inscribed polygon's chord
//!   error, pi^2 / 6n^2); the edge-graph (Dijkstra) loop through the same points +2.9 %, +3.4 %,
//!   +2.2 %: too long, and by a different amount at each resolution, which is why it is only the start.
//! - Three points of a great circle of an icosphere (5,120 faces): -0.061 % (Dijkstra +5.7 %).
//! - The waist of makehuman_base (4 points of the horizontal slice at y = 2.4): 6.789; the same
//!   surface subdivided 1-to-4: identical to 1e-6 % (Dijkstra +2.1 % and +2.6 %); makehuman_proxy1591,
//!   a low-poly body of the same shape: -0.80 % (Dijkstra +18 %).
//! - Speed on makehuman_base (26,756 triangles): `GeodesicSolver::new` 5-15 ms once per mesh; a whole
//!   4-point waist 0.15 ms (up to 4 ms cold); `LoopPath::move_point` (the two segments next to the
//!   dragged point) 0.06 ms.
//! - Tape measure: a 96-sided jittered cylinder -0.021 % (chord error); a peanut-shaped extrusion reads
//!   its section's convex-hull perimeter, 3.6 % under the section's own perimeter.

use glam::DVec3;

use crate::bvh::Bvh;
use crate::error::{Error, Result};
use crate::geodesic_path::{GeodesicPath, GeodesicSolver, PathPiece};
use crate::mesh::{Mesh, SurfacePoint};
use crate::topology::Topology;

/// How a loop's length is read (job key `measure`: "geodesic" or "tape").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LoopMeasure {
    /// The shortest closed path on the surface through the points, in order (the default).
    #[default]
    Geodesic,
    /// The convex-hull perimeter of the plane section through the points (a tailor's tape).
    Tape,
}

/// A point farther than this share of the bounding-box diagonal from the surface is not on it.
pub const SNAP_DISTANCE_RELATIVE: f64 = 0.05;
/// A loop shorter than this share of the diagonal has zero length.
pub const ZERO_LENGTH_RELATIVE: f64 = 1e-9;

/// A measured loop.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceLoop {
    /// The points the loop passes through, in order.
    pub points: Vec<SurfacePoint>,
    /// The closed polyline on the surface (geodesic: the path itself; tape: the plane section the
    /// tape wraps), first point not repeated; consecutive points share a face.
    pub path: Vec<SurfacePoint>,
    /// The loop's length (tape: the section's convex-hull perimeter), in mesh units.
    pub length: f64,
    pub measure: LoopMeasure,
    /// The polyline's pieces, one per face crossed, in order.
    pub pieces: Vec<PathPiece>,
}

/// A face the loop's polyline crosses, for the scale field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrossedFace {
    pub face: u32,
    /// Length of the polyline inside the face.
    pub length: f64,
    /// Weights of the face's corners (summing to 1): the barycentric centre of the part inside it.
    pub weights: [f64; 3],
}

impl SurfaceLoop {
    /// Builds a loop from its pieces (the path is each piece's start).
    pub(crate) fn from_pieces(points: Vec<SurfacePoint>, pieces: Vec<PathPiece>, length: f64, measure: LoopMeasure) -> SurfaceLoop {
        let path = pieces.iter().map(|p| SurfacePoint { face: p.face, barycentric: p.from }).collect();
        SurfaceLoop { points, path, length, measure, pieces }
    }

    /// Length of the polyline `path` (for the geodesic measure, equal to `length`).
    pub fn path_length(&self) -> f64 {
        self.pieces.iter().map(|p| p.length).sum()
    }

    /// The faces the polyline crosses, each once, in order of first crossing, with the length inside
    /// and the length-weighted barycentric centre of what is inside.
    pub fn crossed_faces(&self) -> Vec<CrossedFace> {
        let mut out: Vec<CrossedFace> = Vec::new();
        let mut index = std::collections::HashMap::new();
        for piece in &self.pieces {
            let at = *index.entry(piece.face).or_insert_with(|| {
                out.push(CrossedFace { face: piece.face, length: 0.0, weights: [0.0; 3] });
                out.len() - 1
            });
            let entry = &mut out[at];
            entry.length += piece.length;
            for k in 0..3 {
                entry.weights[k] += piece.length * 0.5 * (piece.from[k] + piece.to[k]);
            }
        }
        for entry in &mut out {
            if entry.length > 0.0 {
                entry.weights = entry.weights.map(|w| w / entry.length);
            }
        }
        out
    }
}

/// Snaps 3D positions to their nearest surface points.
///
/// # Errors
/// `Error::Input` naming the loop and the point when a position is not finite or is farther than
/// `SNAP_DISTANCE_RELATIVE` of the bounding-box diagonal from the surface.
pub fn snap_points(mesh: &Mesh, bvh: &Bvh, positions: &[DVec3], loop_name: &str) -> Result<Vec<SurfacePoint>> {
    let limit = SNAP_DISTANCE_RELATIVE * mesh.diagonal();
    positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if !p.is_finite() {
                return Err(Error::input(format!("loop '{loop_name}': point {i} has a non-finite position")));
            }
            match bvh.closest_point(*p) {
                Some(hit) if hit.distance <= limit => Ok(hit.point),
                Some(hit) => Err(Error::input(format!(
                    "loop '{loop_name}': point {i} at ({:.4}, {:.4}, {:.4}) is not on {}: it is {:.4} from its surface, farther than {:.4} ({}% of the body's size). Was the loop drawn on another body? Draw it again on this one, or delete it",
                    p.x,
                    p.y,
                    p.z,
                    mesh.name,
                    hit.distance,
                    limit,
                    SNAP_DISTANCE_RELATIVE * 100.0
                ))),
                None => Err(Error::input(format!("loop '{loop_name}': {} has no triangles to put point {i} on", mesh.name))),
            }
        })
        .collect()
}

/// Checks a loop's points against the mesh: faces in range, barycentric coordinates valid (they are
/// renormalised), at least two distinct points, all on one connected component (that of most points).
pub(crate) fn checked_points(solver: &GeodesicSolver, loop_name: &str, points: &[SurfacePoint]) -> Result<Vec<SurfacePoint>> {
    let mut out = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        if p.face as usize >= solver.face_count() {
            return Err(Error::input(format!("loop '{loop_name}': point {i} is on face {}, but the mesh has {} faces", p.face, solver.face_count())));
        }
        let sum: f64 = p.barycentric.iter().sum();
        if p.barycentric.iter().any(|w| !w.is_finite() || *w < -1e-6) || (sum - 1.0).abs() > 1e-6 {
            return Err(Error::input(format!("loop '{loop_name}': point {i} has barycentric coordinates {:?}, not non-negative weights summing to 1", p.barycentric)));
        }
        let w = p.barycentric.map(|w| w.max(0.0));
        let sum: f64 = w.iter().sum();
        out.push(SurfacePoint { face: p.face, barycentric: w.map(|x| x / sum) });
    }
    let positions: Vec<DVec3> = out.iter().map(|p| solver.position(p)).collect();
    if !positions.iter().any(|p| *p != positions[0]) {
        return Err(Error::input(format!("loop '{loop_name}' needs at least 2 distinct points; it has {} point(s), all at one place", points.len())));
    }
    let components: Vec<u32> = out.iter().map(|p| solver.face_component[p.face as usize]).collect();
    let count = |c: u32| components.iter().filter(|&&x| x == c).count();
    let main = components.iter().copied().fold(components[0], |best, c| if count(c) > count(best) { c } else { best });
    if let Some(i) = components.iter().position(|&c| c != main) {
        return Err(Error::input(format!("loop '{loop_name}': point {i} (face {}) is on another connected part of the mesh than the rest of the loop", out[i].face)));
    }
    Ok(out)
}

fn check_length(solver: &GeodesicSolver, loop_name: &str, length: f64) -> Result<()> {
    if length.is_nan() || length <= ZERO_LENGTH_RELATIVE * solver.diagonal {
        return Err(Error::input(format!("loop '{loop_name}' has zero length ({length:e}): its points all but coincide")));
    }
    Ok(())
}

/// A loop being edited: one geodesic per pair of consecutive points, so that moving a point
/// re-solves only its two segments (for live redraw while dragging).
#[derive(Debug, Clone)]
pub struct LoopPath {
    pub name: String,
    pub points: Vec<SurfacePoint>,
    /// #points: segment `i` runs from point `i` to point `i + 1` (the last back to point 0).
    pub segments: Vec<GeodesicPath>,
}

impl LoopPath {
    /// Solves every segment of the loop through `points`.
    ///
    /// # Errors
    /// `Error::Input` naming the loop and the point: a face out of range, bad barycentric
    /// coordinates, fewer than 2 distinct points, a point on another connected component, zero length.
    pub fn new(solver: &GeodesicSolver, name: &str, points: &[SurfacePoint]) -> Result<LoopPath> {
        let points = checked_points(solver, name, points)?;
        let mut path = LoopPath { name: name.to_owned(), segments: vec![GeodesicPath::default(); points.len()], points };
        for i in 0..path.points.len() {
            path.solve_segment(solver, i)?;
        }
        check_length(solver, name, path.length())?;
        Ok(path)
    }

    /// Moves point `index` to `point` and re-solves its two segments (all of them for 2 points).
    ///
    /// # Errors
    /// As `new`; on error the loop is left as it was.
    pub fn move_point(&mut self, solver: &GeodesicSolver, index: usize, point: SurfacePoint) -> Result<()> {
        let n = self.points.len();
        if index >= n {
            return Err(Error::input(format!("loop '{}' has {n} points; there is no point {index}", self.name)));
        }
        let mut moved = self.points.clone();
        moved[index] = point;
        let checked = checked_points(solver, &self.name, &moved)?;
        let mut next = LoopPath { name: self.name.clone(), points: checked, segments: self.segments.clone() };
        if n <= 2 {
            for i in 0..n {
                next.solve_segment(solver, i)?;
            }
        } else {
            next.solve_segment(solver, (index + n - 1) % n)?;
            next.solve_segment(solver, index)?;
        }
        check_length(solver, &self.name, next.length())?;
        *self = next;
        Ok(())
    }

    fn solve_segment(&mut self, solver: &GeodesicSolver, i: usize) -> Result<()> {
        let n = self.points.len();
        let (a, b) = (self.points[i], self.points[(i + 1) % n]);
        // With two points the way back must go round the other side: start it off the way there.
        let avoid = (n == 2 && i == 1).then(|| {
            let mut blocked = vec![false; solver.vertex_count()];
            for piece in &self.segments[0].pieces {
                for v in solver.face_vertices(piece.face) {
                    blocked[v as usize] = true;
                }
            }
            blocked
        });
        let segment = solver.path(&a, &b, avoid.as_deref()).map_err(|e| Error::input(format!("loop '{}': from point {i} to point {}: {e}", self.name, (i + 1) % n)))?;
        self.segments[i] = segment;
        Ok(())
    }

    /// Total length of the loop.
    pub fn length(&self) -> f64 {
        self.segments.iter().map(|s| s.length).sum()
    }

    /// The loop as a `SurfaceLoop`.
    pub fn to_surface_loop(&self) -> SurfaceLoop {
        let pieces: Vec<PathPiece> = self.segments.iter().flat_map(|s| s.pieces.iter().copied()).collect();
        SurfaceLoop::from_pieces(self.points.clone(), pieces, self.length(), LoopMeasure::Geodesic)
    }
}

/// The shortest closed path on `mesh` through `points` in order, and its length (a one-off: build a
/// `GeodesicSolver` and a `LoopPath` to measure many loops or edit one).
///
/// # Errors
/// As `LoopPath::new`.
pub fn geodesic_loop(mesh: &Mesh, topology: &Topology, loop_name: &str, points: &[SurfacePoint]) -> Result<SurfaceLoop> {
    let solver = GeodesicSolver::new(mesh, topology);
    Ok(LoopPath::new(&solver, loop_name, points)?.to_surface_loop())
}
