//! The tape-measure reading of a loop (`LoopMeasure::Tape`): the girth of the plane section through
//! the loop's points, as a tailor's tape reads it.
//!
//! The plane is the least-squares fit of the points (centroid, and the covariance's eigenvector of the
//! smallest eigenvalue, by Jacobi rotations). The mesh is cut by it (a vertex exactly on the plane
//! counts as above it, so every crossing is on an edge with its ends strictly apart and each cut face
//! has exactly two); the cut segments are chained into polylines through shared edges, the polyline
//! passing nearest the points is kept (least sum of point-to-polyline distances: a waist plane also
//! cuts the arms), and the length is the perimeter of its convex hull in the plane (Andrew's
//! monotone chain): a tape bridges the hollows of a section, it does not follow them.

use std::collections::HashMap;

use glam::{DVec2, DVec3};

use crate::error::{Error, Result};
use crate::geodesic::{checked_points, LoopMeasure, SurfaceLoop, ZERO_LENGTH_RELATIVE};
use crate::geodesic_path::{GeodesicSolver, PathPiece};
use crate::mesh::{Mesh, SurfacePoint};
use crate::topology::Topology;

/// The tape-measure girth of the loop through `points` (see the file's note). `path` is the section
/// polyline the tape wraps; `length` the perimeter of its convex hull.
///
/// # Errors
/// `Error::Input` naming the loop: the checks of `geodesic::LoopPath::new`, points that all lie on one
/// line (no plane through them), a plane that cuts no face.
pub fn tape_loop(mesh: &Mesh, topology: &Topology, loop_name: &str, points: &[SurfacePoint]) -> Result<SurfaceLoop> {
    let solver = GeodesicSolver::new(mesh, topology);
    let points = checked_points(&solver, loop_name, points)?;
    let positions: Vec<DVec3> = points.iter().map(|p| p.position(mesh)).collect();
    let centroid = positions.iter().copied().sum::<DVec3>() / positions.len() as f64;
    let mut covariance = [[0.0; 3]; 3];
    for p in &positions {
        let d = (*p - centroid).to_array();
        for r in 0..3 {
            for c in 0..3 {
                covariance[r][c] += d[r] * d[c];
            }
        }
    }
    let (values, vectors) = symmetric_eigen(covariance);
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    if values[order[1]] <= 1e-12 * values[order[2]].max(f64::MIN_POSITIVE) {
        return Err(Error::input(format!("loop '{loop_name}': the tape measure needs 3 points not on one line; these {} points are", points.len())));
    }
    let normal = DVec3::from_array(vectors[order[0]]).normalize();
    let (axis_u, axis_v) = (DVec3::from_array(vectors[order[2]]).normalize(), normal.cross(DVec3::from_array(vectors[order[2]])).normalize());

    let height: Vec<f64> = mesh.positions.iter().map(|p| (*p - centroid).dot(normal)).collect();
    let above = |v: u32| height[v as usize] >= 0.0;
    // Crossing of each cut edge: (share t of the way from edges[e][0] to edges[e][1], position).
    let mut crossing: HashMap<u32, (f64, DVec3)> = HashMap::new();
    for (e, &[a, b]) in topology.edges.iter().enumerate() {
        if above(a) != above(b) {
            let (ha, hb) = (height[a as usize], height[b as usize]);
            let t = ha / (ha - hb);
            crossing.insert(e as u32, (t, mesh.positions[a as usize].lerp(mesh.positions[b as usize], t)));
        }
    }
    // Each cut face joins its two cut edges.
    let mut links: HashMap<u32, Vec<(u32, u32)>> = HashMap::new(); // edge -> [(face, other edge)]
    for (f, edges) in topology.triangle_edges.iter().enumerate() {
        let cut: Vec<u32> = edges.iter().copied().filter(|e| *e != u32::MAX && crossing.contains_key(e)).collect();
        if cut.len() == 2 {
            links.entry(cut[0]).or_default().push((f as u32, cut[1]));
            links.entry(cut[1]).or_default().push((f as u32, cut[0]));
        }
    }
    let chains = chains(&links);
    let distance_to = |chain: &Vec<(u32, u32)>| -> f64 { positions.iter().map(|p| chain.iter().map(|&(_, e)| (crossing[&e].1 - *p).length()).fold(f64::INFINITY, f64::min)).sum() };
    let best = chains
        .iter()
        .map(|c| (distance_to(c), c))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c)
        .ok_or_else(|| Error::input(format!("loop '{loop_name}': the plane through its points does not cut {}", mesh.name)))?;

    // Pieces: the face of entry k + 1 runs from entry k's crossing to entry k + 1's.
    let in_face = |f: u32, e: u32| {
        let [a, b] = topology.edges[e as usize];
        let t = crossing[&e].0;
        mesh.triangles[f as usize].map(|v| {
            if v == a {
                1.0 - t
            } else if v == b {
                t
            } else {
                0.0
            }
        })
    };
    let mut pieces = Vec::with_capacity(best.len());
    for pair in best.windows(2) {
        let ((_, from), (face, to)) = (pair[0], pair[1]);
        let length = (crossing[&to].1 - crossing[&from].1).length();
        pieces.push(PathPiece { face, from: in_face(face, from), to: in_face(face, to), length });
    }
    let planar: Vec<DVec2> = best
        .iter()
        .map(|&(_, e)| {
            let d = crossing[&e].1 - centroid;
            DVec2::new(d.dot(axis_u), d.dot(axis_v))
        })
        .collect();
    let length = hull_perimeter(&planar);
    if length.is_nan() || length <= ZERO_LENGTH_RELATIVE * mesh.diagonal() {
        return Err(Error::input(format!("loop '{loop_name}' has zero length ({length:e}) as a tape measure")));
    }
    Ok(SurfaceLoop::from_pieces(points, pieces, length, LoopMeasure::Tape))
}

/// Chains of cut edges: each a list of `(face reached through, edge)`, the first entry's face
/// `u32::MAX`; a closed chain repeats its first edge at the end.
fn chains(links: &HashMap<u32, Vec<(u32, u32)>>) -> Vec<Vec<(u32, u32)>> {
    let mut used_faces = std::collections::HashSet::new();
    let mut seen = std::collections::HashSet::new();
    let mut starts: Vec<u32> = links.keys().copied().collect();
    starts.sort_unstable();
    // Open chains first, from an end, so that each is walked in one piece.
    starts.sort_by_key(|e| links[e].len() != 1);
    let mut out = Vec::new();
    for start in starts {
        if seen.contains(&start) {
            continue;
        }
        seen.insert(start);
        let mut chain = vec![(u32::MAX, start)];
        let mut at = start;
        while let Some(&(face, next)) = links[&at].iter().find(|(f, _)| !used_faces.contains(f)) {
            used_faces.insert(face);
            chain.push((face, next));
            if seen.contains(&next) {
                break; // closed
            }
            seen.insert(next);
            at = next;
        }
        out.push(chain);
    }
    out
}

/// Perimeter of the convex hull of 2D points (Andrew's monotone chain).
pub fn hull_perimeter(points: &[DVec2]) -> f64 {
    let mut sorted: Vec<DVec2> = points.to_vec();
    sorted.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    sorted.dedup();
    if sorted.len() < 2 {
        return 0.0;
    }
    let turn = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * sorted.len());
    for pass in 0..2 {
        let floor = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 { Box::new(sorted.iter()) } else { Box::new(sorted.iter().rev()) };
        for &p in iter {
            while hull.len() >= floor + 2 && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop(); // the last point starts the other half
    }
    (0..hull.len()).map(|i| (hull[(i + 1) % hull.len()] - hull[i]).length()).sum()
}

/// Eigenvalues and eigenvectors (rows) of a symmetric 3 x 3 matrix, by cyclic Jacobi rotations.
pub(crate) fn symmetric_eigen(mut a: [[f64; 3]; 3]) -> ([f64; 3], [[f64; 3]; 3]) {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..64 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        let scale = a[0][0].powi(2) + a[1][1].powi(2) + a[2][2].powi(2);
        if off <= 1e-30 * scale.max(f64::MIN_POSITIVE) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // a <- J^T a J with J the rotation in the (p, q) plane.
            for row in &mut a {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (row_p, row_q) = (a[p], a[q]);
            for k in 0..3 {
                a[p][k] = c * row_p[k] - s * row_q[k];
                a[q][k] = s * row_p[k] + c * row_q[k];
            }
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    // Column k of v is the eigenvector of a[k][k]; return them as rows.
    let vectors = [0, 1, 2].map(|k| [v[0][k], v[1][k], v[2][k]]);
    ([a[0][0], a[1][1], a[2][2]], vectors)
}

/// Measures a loop the chosen way (`LoopMeasure::Geodesic` or `Tape`).
///
/// # Errors
/// As `geodesic::geodesic_loop` or `tape_loop`.
pub fn measure_loop(mesh: &Mesh, topology: &Topology, loop_name: &str, points: &[SurfacePoint], measure: LoopMeasure) -> Result<SurfaceLoop> {
    match measure {
        LoopMeasure::Geodesic => crate::geodesic::geodesic_loop(mesh, topology, loop_name, points),
        LoopMeasure::Tape => tape_loop(mesh, topology, loop_name, points),
    }
}
