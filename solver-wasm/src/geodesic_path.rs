//! The shortest path on the surface between two surface points: a true polyhedral geodesic that
//! crosses faces, built per mesh (`GeodesicSolver::new`) and asked for many paths (`path`).
//!
//! # Method
//! 1. **Start**: an A* edge-graph path (Euclidean heuristic) from the corners of the first point's
//!    face to the corners of the second's, turned into the *strip* of edge-adjacent faces that runs
//!    along one side of it.
//! 2. **Straighten in the strip**: the strip is unfolded into the plane and the shortest path through
//!    it found by the funnel (string-pulling) algorithm of Lee and Preparata (1984), in its
//!    "simple stupid funnel" form: O(strip length).
//! 3. **Re-route at vertices**: the funnel path bends only at strip vertices. At a bend on vertex `v`
//!    the path leaves angle `theta` (>= pi, through the strip) on one side and `Theta(v) - theta` on the
//!    other, `Theta(v)` being `v`'s total corner angle. Where the other side is under pi the path is not
//!    locally shortest, and the strip's fan around `v` is swapped for the fan on the other side
//!    (Xin and Wang 2007, "Efficiently determining a locally exact shortest path on polyhedral
//!    surfaces"). The length strictly decreases at each swap, so it ends; at the end every bend is at
//!    a saddle or boundary vertex with at least pi on both sides: an exact polyhedral geodesic. A strip
//!    that visits a face twice is cut back (a shortest path crosses a face at most once: the chord is
//!    shorter), and its ends are trimmed to the last face holding the start point and the first
//!    holding the end point (a point on an edge or vertex lies in several faces).
//!
//! # Alternatives considered
//! - The edge-graph path itself overestimates by 2-6 % on regular meshes and 18 % on a low-poly body,
//!   differently at each resolution (`tests/it/geodesic.rs` prints it beside the geodesic), so the ratio
//!   of two loops drawn on meshes of different resolution would be off by several percent.
//! - One start or two: a bumpy body has several local geodesics between two far points (round either
//!   side of a bump); on 2,000 random pairs over makehuman_base, starting from `a` and from `b` gave
//!   different lengths in 47 % of pairs (by 0.01-1 %). `path` solves both ways and keeps the shorter:
//!   symmetric, and the longer local minimum is kept only when both starts lead to it.
//! - FlipOut (Sharp and Crane 2020) reaches the same kind of result, an exact polyhedral geodesic
//!   (locally shortest, in the start path's isotopy class), in milliseconds, by edge flips of an
//!   intrinsic triangulation; but it needs signposts and a trace through the input faces to give the
//!   path back as surface points. The strip method works on the input faces directly and yields the
//!   crossing of every face, which the scale field needs; here it already takes well under a
//!   millisecond per segment, so FlipOut's speed on huge meshes is not needed.
//! - The heat method or fast marching give distances with O(h) error and paths only by tracing a
//!   gradient, which zig-zags less but is still approximate, and costs a linear solve per source.

use std::collections::{BinaryHeap, HashMap};

use crate::nearest_first::NearestFirst;

use glam::{DVec2, DVec3};

use crate::error::{Error, Result};
use crate::geodesic_strip::{cross, funnel, unsigned_angle, Bend, Portal, Side, END_ID, START_ID};
use crate::mesh::{Mesh, SurfacePoint};
use crate::topology::Topology;

/// Below this a barycentric weight counts as zero (the point is on the opposite edge or a vertex).
const ON_EDGE: f64 = 1e-9;
/// A bend is re-routed when the angle on its far side is under pi by more than this (radians).
const ANGLE_SLACK: f64 = 1e-9;
const NONE: u32 = u32::MAX;

/// The part of a path inside one face, as barycentric coordinates of that face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPiece {
    pub face: u32,
    pub from: [f64; 3],
    pub to: [f64; 3],
    /// Length of the piece (same units as the mesh).
    pub length: f64,
}

/// A path on the surface: consecutive pieces, each inside one face, the end of one the start of the
/// next; zero-length pieces (where the path passes a vertex) are left out.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GeodesicPath {
    pub pieces: Vec<PathPiece>,
    pub length: f64,
}

/// Per-mesh data for shortest paths: face adjacency, vertex fans, total corner angles.
#[derive(Debug, Clone)]
pub struct GeodesicSolver {
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    neighbor_offsets: Vec<u32>,
    neighbors: Vec<u32>,
    /// #F x 3: the face across edge k (corners k, k+1), or NONE.
    face_neighbors: Vec<[u32; 3]>,
    vertex_face_offsets: Vec<u32>,
    vertex_faces: Vec<u32>,
    /// #V sum of the corner angles at each vertex (2 pi where the surface is flat).
    angle_sum: Vec<f64>,
    /// #V false on boundary and non-manifold vertices: a path is never routed around those.
    reroutable: Vec<bool>,
    /// #F connected component of each face.
    pub face_component: Vec<u32>,
    /// Bounding-box diagonal of the mesh.
    pub diagonal: f64,
}

/// Where a path end lies: its point, 3D position and every face that holds it.
#[derive(Debug, Clone)]
struct End {
    point: SurfacePoint,
    position: DVec3,
    vertex: Option<u32>,
    edge: Option<(u32, u32, f64)>,
    faces: Vec<u32>,
}

impl GeodesicSolver {
    /// Precomputes adjacency and corner angles of `mesh` (with its `topology`).
    pub fn new(mesh: &Mesh, topology: &Topology) -> GeodesicSolver {
        let vertex_count = mesh.vertex_count();
        let face_neighbors = mesh
            .triangles
            .iter()
            .enumerate()
            .map(|(f, _)| {
                topology.triangle_edges[f].map(|e| {
                    if e == NONE {
                        return NONE;
                    }
                    topology.edge_faces[e as usize].iter().copied().find(|&g| g != f as u32).unwrap_or(NONE)
                })
            })
            .collect();
        let mut counts = vec![0u32; vertex_count + 1];
        for tri in &mesh.triangles {
            for &v in tri {
                counts[v as usize + 1] += 1;
            }
        }
        for v in 0..vertex_count {
            counts[v + 1] += counts[v];
        }
        let mut fill = counts.clone();
        let mut vertex_faces = vec![0u32; counts[vertex_count] as usize];
        let mut angle_sum = vec![0.0; vertex_count];
        for (f, tri) in mesh.triangles.iter().enumerate() {
            let corners = mesh.triangle_positions(f);
            for k in 0..3 {
                let v = tri[k] as usize;
                vertex_faces[fill[v] as usize] = f as u32;
                fill[v] += 1;
                let (a, b) = (corners[(k + 1) % 3] - corners[k], corners[(k + 2) % 3] - corners[k]);
                if a.length_squared() > 0.0 && b.length_squared() > 0.0 {
                    angle_sum[v] += a.angle_between(b);
                }
            }
        }
        let mut reroutable = vec![true; vertex_count];
        for (e, faces) in topology.edge_faces.iter().enumerate() {
            if faces.len() != 2 {
                for v in topology.edges[e] {
                    reroutable[v as usize] = false;
                }
            }
        }
        GeodesicSolver {
            positions: mesh.positions.clone(),
            triangles: mesh.triangles.clone(),
            neighbor_offsets: topology.neighbor_offsets.clone(),
            neighbors: topology.neighbors.clone(),
            face_neighbors,
            vertex_face_offsets: counts,
            vertex_faces,
            angle_sum,
            reroutable,
            face_component: topology.face_component.clone(),
            diagonal: mesh.diagonal(),
        }
    }

    /// Number of faces of the mesh the solver was built for.
    pub fn face_count(&self) -> usize {
        self.triangles.len()
    }

    /// Number of vertices of the mesh the solver was built for.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// The three corners of `face`.
    pub fn face_vertices(&self, face: u32) -> [u32; 3] {
        self.triangles[face as usize]
    }

    /// The position of a surface point (its face must be in range).
    pub fn position(&self, point: &SurfacePoint) -> DVec3 {
        let tri = self.triangles[point.face as usize];
        (0..3).map(|k| self.positions[tri[k] as usize] * point.barycentric[k]).sum()
    }

    fn faces_of(&self, v: u32) -> &[u32] {
        let v = v as usize;
        &self.vertex_faces[self.vertex_face_offsets[v] as usize..self.vertex_face_offsets[v + 1] as usize]
    }

    fn end(&self, point: &SurfacePoint) -> End {
        let tri = self.triangles[point.face as usize];
        let zero: Vec<usize> = (0..3).filter(|&k| point.barycentric[k] < ON_EDGE).collect();
        let position = self.position(point);
        let mut end = End { point: *point, position, vertex: None, edge: None, faces: vec![point.face] };
        if zero.len() >= 2 {
            let k = (0..3).find(|k| !zero.contains(k)).unwrap_or(0);
            end.vertex = Some(tri[k]);
            end.faces = self.faces_of(tri[k]).to_vec();
        } else if zero.len() == 1 {
            let (p, q) = (tri[(zero[0] + 1) % 3], tri[(zero[0] + 2) % 3]);
            let (wp, wq) = (point.barycentric[(zero[0] + 1) % 3], point.barycentric[(zero[0] + 2) % 3]);
            end.edge = Some((p, q, wq / (wp + wq)));
            end.faces = self.faces_of(p).iter().copied().filter(|&g| self.triangles[g as usize].contains(&q)).collect();
        }
        end
    }

    /// Barycentric coordinates of `end` in `face`, one of `end.faces`.
    fn barycentric_in(&self, end: &End, face: u32) -> [f64; 3] {
        if face == end.point.face {
            return end.point.barycentric;
        }
        let tri = self.triangles[face as usize];
        let mut w = [0.0; 3];
        if let Some(v) = end.vertex {
            for k in 0..3 {
                if tri[k] == v {
                    w[k] = 1.0;
                }
            }
        } else if let Some((p, q, t)) = end.edge {
            for k in 0..3 {
                if tri[k] == p {
                    w[k] = 1.0 - t;
                } else if tri[k] == q {
                    w[k] = t;
                }
            }
        }
        w
    }

    /// The edge-graph shortest path from `a` to `b` (A* over edges, from `a`'s face corners to `b`'s):
    /// the vertices it visits and its length `|a - v1| + ... + |vk - b|`. `blocked` vertices (#V) are
    /// not entered, except as the end. `None` when `b` cannot be reached.
    pub fn edge_path(&self, a: &SurfacePoint, b: &SurfacePoint, blocked: Option<&[bool]>) -> Option<(Vec<u32>, f64)> {
        let (pa, pb) = (self.position(a), self.position(b));
        let targets = self.triangles[b.face as usize];
        let n = self.positions.len();
        let mut dist = vec![f64::INFINITY; n];
        let mut prev = vec![NONE; n];
        let mut heap = BinaryHeap::new();
        let h = |v: u32| (self.positions[v as usize] - pb).length();
        for v in self.triangles[a.face as usize] {
            let d = (self.positions[v as usize] - pa).length();
            if d < dist[v as usize] {
                dist[v as usize] = d;
                heap.push(NearestFirst(d + h(v), v));
            }
        }
        while let Some(NearestFirst(key, v)) = heap.pop() {
            if key > dist[v as usize] + h(v) {
                continue; // stale entry
            }
            if targets.contains(&v) {
                let mut path = vec![v];
                while prev[*path.last()? as usize] != NONE {
                    path.push(prev[*path.last()? as usize]);
                }
                path.reverse();
                return Some((path, dist[v as usize] + h(v)));
            }
            let (lo, hi) = (self.neighbor_offsets[v as usize] as usize, self.neighbor_offsets[v as usize + 1] as usize);
            for &w in &self.neighbors[lo..hi] {
                if blocked.is_some_and(|b| b[w as usize]) && !targets.contains(&w) {
                    continue;
                }
                let d = dist[v as usize] + (self.positions[w as usize] - self.positions[v as usize]).length();
                if d < dist[w as usize] {
                    dist[w as usize] = d;
                    prev[w as usize] = v;
                    heap.push(NearestFirst(d + h(w), w));
                }
            }
        }
        None
    }

    /// The shortest faces-only walk around vertex `v` from `from` (a face holding `v`) to a face for
    /// which `is_target` holds, `from` excluded.
    fn fan_walk(&self, v: u32, from: u32, is_target: &dyn Fn(u32) -> bool) -> Option<Vec<u32>> {
        if is_target(from) {
            return Some(Vec::new());
        }
        let mut came_from: HashMap<u32, u32> = HashMap::new();
        came_from.insert(from, NONE);
        let mut queue = std::collections::VecDeque::from([from]);
        while let Some(g) = queue.pop_front() {
            let tri = self.triangles[g as usize];
            for k in 0..3 {
                if tri[k] != v && tri[(k + 1) % 3] != v {
                    continue; // not an edge at v
                }
                let h = self.face_neighbors[g as usize][k];
                if h == NONE || came_from.contains_key(&h) || !self.triangles[h as usize].contains(&v) {
                    continue;
                }
                came_from.insert(h, g);
                if is_target(h) {
                    let mut walk = vec![h];
                    let mut at = g;
                    while at != from {
                        walk.push(at);
                        at = came_from[&at];
                    }
                    walk.reverse();
                    return Some(walk);
                }
                queue.push_back(h);
            }
        }
        None
    }

    /// The strip of faces along an edge path, from `a`'s face to `b`'s.
    fn strip_along(&self, vertices: &[u32], a: &End, b: &End) -> Option<Vec<u32>> {
        let mut strip = vec![a.point.face];
        for (i, &v) in vertices.iter().enumerate() {
            let at = *strip.last()?;
            let walk = match vertices.get(i + 1) {
                Some(&w) => self.fan_walk(v, at, &|g| self.triangles[g as usize].contains(&w))?,
                None => self.fan_walk(v, at, &|g| g == b.point.face)?,
            };
            strip.extend(walk);
        }
        Some(strip)
    }

    /// Cuts loops (a face visited twice) and trims the ends to the faces holding `a` and `b`.
    fn clean(&self, strip: &mut Vec<u32>, a: &End, b: &End) {
        let mut out: Vec<u32> = Vec::with_capacity(strip.len());
        let mut at: HashMap<u32, usize> = HashMap::with_capacity(strip.len());
        for &f in strip.iter() {
            if let Some(&p) = at.get(&f) {
                for g in out.drain(p + 1..) {
                    at.remove(&g);
                }
            } else {
                at.insert(f, out.len());
                out.push(f);
            }
        }
        if let Some(start) = out.iter().rposition(|f| a.faces.contains(f)) {
            out.drain(..start);
        }
        if let Some(end) = out.iter().position(|f| b.faces.contains(f)) {
            out.truncate(end + 1);
        }
        *strip = out;
    }

    /// Unfolds the strip into the plane: the portals (shared edges, left and right as seen walking
    /// from `a` to `b`) with `a` and `b` as the first and last, degenerate, portals.
    fn unfold(&self, strip: &[u32], a: &End, b: &End) -> Option<Vec<Portal>> {
        let tri0 = self.triangles[strip[0] as usize];
        let c = tri0.map(|v| self.positions[v as usize]);
        let e = c[1] - c[0];
        let len = e.length().max(f64::MIN_POSITIVE);
        let x = (c[2] - c[0]).dot(e) / len;
        let y = (c[2] - c[0]).cross(e).length() / len;
        let mut corners = [DVec2::ZERO, DVec2::new(len, 0.0), DVec2::new(x, y)];
        let mut tri = tri0;
        let wa = self.barycentric_in(a, strip[0]);
        let pa = corners[0] * wa[0] + corners[1] * wa[1] + corners[2] * wa[2];
        let mut portals = vec![Portal { left: pa, right: pa, left_vertex: START_ID, right_vertex: START_ID }];
        for &g in &strip[1..] {
            let next = self.triangles[g as usize];
            // The shared edge (p, q) and the vertex s behind it in the previous face.
            let shared: Vec<usize> = (0..3).filter(|&k| next.contains(&tri[k])).collect();
            if shared.len() != 2 {
                return None; // not edge-adjacent (cannot happen for a strip built here)
            }
            let behind = (0..3).find(|k| !shared.contains(k)).unwrap_or(0);
            let (kp, kq) = (shared[0], shared[1]);
            let (p2, q2, s2) = (corners[kp], corners[kq], corners[behind]);
            let (p, q) = (tri[kp], tri[kq]);
            let r = next.iter().copied().find(|v| *v != p && *v != q).unwrap_or(p);
            let (p3, q3, r3) = (self.positions[p as usize], self.positions[q as usize], self.positions[r as usize]);
            let e3 = q3 - p3;
            let len3 = e3.length().max(f64::MIN_POSITIVE);
            let (x, y) = ((r3 - p3).dot(e3) / len3, (r3 - p3).cross(e3).length() / len3);
            let e2 = q2 - p2;
            let u = e2 / e2.length().max(f64::MIN_POSITIVE);
            let w = DVec2::new(-u.y, u.x);
            let side = if cross(e2, s2 - p2) > 0.0 { -1.0 } else { 1.0 };
            let r2 = p2 + u * x + w * (side * y);
            let mut new_corners = [DVec2::ZERO; 3];
            for k in 0..3 {
                new_corners[k] = if next[k] == p {
                    p2
                } else if next[k] == q {
                    q2
                } else {
                    r2
                };
            }
            let portal = if cross(p2 - s2, q2 - s2) > 0.0 {
                Portal { left: q2, right: p2, left_vertex: q, right_vertex: p }
            } else {
                Portal { left: p2, right: q2, left_vertex: p, right_vertex: q }
            };
            portals.push(portal);
            corners = new_corners;
            tri = next;
        }
        let last = *strip.last().unwrap_or(&strip[0]);
        let wb = self.barycentric_in(b, last);
        let pb = corners[0] * wb[0] + corners[1] * wb[1] + corners[2] * wb[2];
        portals.push(Portal { left: pb, right: pb, left_vertex: END_ID, right_vertex: END_ID });
        Some(portals)
    }

    /// Bends of a path that is not locally shortest: `(first portal, last portal, vertex, side)` of
    /// each run of portals the path wraps at a vertex whose far side is under pi.
    fn violations(&self, portals: &[Portal], bends: &[Bend]) -> Vec<(usize, usize, u32, Side)> {
        let mut out = Vec::new();
        for t in 1..bends.len().saturating_sub(1) {
            let Some(side) = bends[t].side else { continue };
            let vertex_of = |k: usize| {
                if side == Side::Left {
                    portals[k].left_vertex
                } else {
                    portals[k].right_vertex
                }
            };
            let other_of = |k: usize| {
                if side == Side::Left {
                    portals[k].right
                } else {
                    portals[k].left
                }
            };
            let k = bends[t].portal;
            let v = vertex_of(k);
            if v >= END_ID || !self.reroutable[v as usize] {
                continue;
            }
            let (mut i, mut j) = (k, k);
            while i > 1 && vertex_of(i - 1) == v {
                i -= 1;
            }
            while j + 2 < portals.len() && vertex_of(j + 1) == v {
                j += 1;
            }
            let at = bends[t].point;
            let mut rays = vec![bends[t - 1].point - at];
            rays.extend((i..=j).map(|m| other_of(m) - at));
            rays.push(bends[t + 1].point - at);
            let strip_side: f64 = rays.windows(2).map(|r| unsigned_angle(r[0], r[1])).sum();
            if self.angle_sum[v as usize] - strip_side < std::f64::consts::PI - ANGLE_SLACK {
                out.push((i, j, v, side));
            }
        }
        out
    }

    /// The faces around `v` from `start` to `end` the other way round from the edge `(v, entered)`.
    fn fan_other_way(&self, v: u32, start: u32, entered: u32, end: u32) -> Option<Vec<u32>> {
        let (mut g, mut from, mut out) = (start, entered, Vec::new());
        for _ in 0..256 {
            let tri = self.triangles[g as usize];
            let k = (0..3).find(|&k| (tri[k] == v && tri[(k + 1) % 3] != from) || (tri[(k + 1) % 3] == v && tri[k] != from))?;
            let y = if tri[k] == v { tri[(k + 1) % 3] } else { tri[k] };
            let h = self.face_neighbors[g as usize][k];
            if h == NONE {
                return None;
            }
            if h == end {
                return Some(out);
            }
            out.push(h);
            (g, from) = (h, y);
        }
        None
    }

    /// The shortest path on the surface from `a` to `b` (see the file's note). `avoid`, when given, is
    /// a set of vertices (#V) the starting edge path must not cross, to start on another side.
    ///
    /// # Errors
    /// `Error::Input` when `b` cannot be reached from `a` (another connected component).
    pub fn path(&self, a: &SurfacePoint, b: &SurfacePoint, avoid: Option<&[bool]>) -> Result<GeodesicPath> {
        // On a bumpy surface two points can have several local geodesics (round either side of a
        // bump); the edge path's start picks one. Starting from each end and keeping the shorter halves
        // how often the longer one is kept, and makes the answer the same both ways.
        let there = self.path_one_way(a, b, avoid)?;
        if avoid.is_some() {
            return Ok(there);
        }
        let back = self.path_one_way(b, a, None)?;
        if back.length < there.length * (1.0 - 1e-12) {
            let pieces = back.pieces.iter().rev().map(|p| PathPiece { from: p.to, to: p.from, ..*p }).collect();
            return Ok(GeodesicPath { pieces, length: back.length });
        }
        Ok(there)
    }

    fn path_one_way(&self, a: &SurfacePoint, b: &SurfacePoint, avoid: Option<&[bool]>) -> Result<GeodesicPath> {
        let (ea, eb) = (self.end(a), self.end(b));
        if let Some(&f) = ea.faces.iter().find(|f| eb.faces.contains(f)) {
            let length = (ea.position - eb.position).length();
            let piece = PathPiece { face: f, from: self.barycentric_in(&ea, f), to: self.barycentric_in(&eb, f), length };
            return Ok(GeodesicPath { pieces: if length > 0.0 { vec![piece] } else { Vec::new() }, length });
        }
        let start = avoid.and_then(|blocked| self.edge_path(a, b, Some(blocked))).or_else(|| self.edge_path(a, b, None));
        let Some((vertices, _)) = start else {
            return Err(Error::input(format!("no path on the surface from face {} to face {}: they are not connected", a.face, b.face)));
        };
        let mut strip = self.strip_along(&vertices, &ea, &eb).ok_or_else(|| Error::internal(format!("could not walk the faces along the path {vertices:?}")))?;
        let max_rounds = 4 * strip.len() + 100;
        let mut round = 0;
        let (portals, bends) = loop {
            self.clean(&mut strip, &ea, &eb);
            let portals = self.unfold(&strip, &ea, &eb).ok_or_else(|| Error::internal(format!("faces {strip:?} are not a strip of edge-adjacent faces")))?;
            let bends = funnel(&portals);
            let wrong = self.violations(&portals, &bends);
            round += 1;
            if wrong.is_empty() || round > max_rounds {
                break (portals, bends);
            }
            let mut changed = false;
            let mut limit = usize::MAX;
            for &(i, j, v, side) in wrong.iter().rev() {
                if j >= limit {
                    continue; // overlaps a re-route already made this round
                }
                let entered = if side == Side::Left { portals[i].right_vertex } else { portals[i].left_vertex };
                if let Some(fan) = self.fan_other_way(v, strip[i - 1], entered, strip[j]) {
                    strip.splice(i..j, fan);
                    changed = true;
                    limit = i;
                }
            }
            if !changed {
                break (portals, bends);
            }
        };
        Ok(self.pieces(&strip, &portals, &bends, &ea, &eb))
    }

    /// The path's pieces, face by face, from the funnel's bends.
    fn pieces(&self, strip: &[u32], portals: &[Portal], bends: &[Bend], a: &End, b: &End) -> GeodesicPath {
        // Where the path crosses each portal: (left vertex, right vertex, share of the way to the right).
        let mut crossings = Vec::with_capacity(portals.len());
        let mut t = 0;
        for (k, portal) in portals.iter().enumerate().take(portals.len() - 1).skip(1) {
            while t + 1 < bends.len() && bends[t + 1].portal < k {
                t += 1;
            }
            let s = if bends[t].portal == k && bends[t].side.is_some() {
                if bends[t].side == Some(Side::Left) {
                    0.0
                } else {
                    1.0
                }
            } else if t + 1 < bends.len() && bends[t + 1].portal == k && bends[t + 1].side.is_some() {
                if bends[t + 1].side == Some(Side::Left) {
                    0.0
                } else {
                    1.0
                }
            } else {
                let (q0, q1) = (bends[t].point, bends[(t + 1).min(bends.len() - 1)].point);
                let d = q1 - q0;
                let denominator = cross(portal.right - portal.left, d);
                if denominator.abs() > 0.0 {
                    (cross(q0 - portal.left, d) / denominator).clamp(0.0, 1.0)
                } else {
                    0.5
                }
            };
            crossings.push((portal.left_vertex, portal.right_vertex, s));
        }
        let in_face = |f: u32, (l, r, s): (u32, u32, f64)| {
            let tri = self.triangles[f as usize];
            tri.map(|v| {
                if v == l {
                    1.0 - s
                } else if v == r {
                    s
                } else {
                    0.0
                }
            })
        };
        let mut path = GeodesicPath::default();
        for (k, &f) in strip.iter().enumerate() {
            let from = if k == 0 { self.barycentric_in(a, f) } else { in_face(f, crossings[k - 1]) };
            let to = if k + 1 == strip.len() { self.barycentric_in(b, f) } else { in_face(f, crossings[k]) };
            let (p, q) = (self.position(&SurfacePoint { face: f, barycentric: from }), self.position(&SurfacePoint { face: f, barycentric: to }));
            let length = (q - p).length();
            if length > 0.0 {
                path.pieces.push(PathPiece { face: f, from, to, length });
                path.length += length;
            }
        }
        path
    }
}
