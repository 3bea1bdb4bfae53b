//! Seams the user marks on a garment (the job's `garments[i].seams`): each a polyline of points in
//! the garment's own coordinates, snapped to the nearest garment vertex (as a marker's `source` is),
//! consecutive points joined by the shortest path along the garment's edges (Dijkstra, edge lengths
//! in 3D). The pattern cuts along these paths as it does along its UV chart boundaries
//! (`PatternOptions::seams`). Positions rather than vertex indices, so a seam survives a re-export or
//! a re-welding of the same garment.

use std::collections::{BinaryHeap, HashMap, HashSet};

use crate::nearest_first::NearestFirst;

use glam::DVec3;

use crate::error::{Error, Result};
use crate::mesh::Mesh;

/// Garment edges cut open: the user's seams, as vertex pairs (smaller first).
pub(super) type Cuts = HashSet<(u32, u32)>;

/// Whether the edge between wedges `a` and `b` of `garment` is one of the user's cuts.
pub(super) fn is_cut(garment: &Mesh, cuts: &Cuts, a: u32, b: u32) -> bool {
    let (x, y) = (garment.uv_vertex[a as usize], garment.uv_vertex[b as usize]);
    !cuts.is_empty() && cuts.contains(&(x.min(y), x.max(y)))
}

/// Per corner of `faces`, which side of the user's `cuts` it is on: 0 for a wedge that touches no
/// cut; for one that does, one number per fan of its corners joined across edges that are not cut
/// (a slit's two banks get two numbers, its end one: the cut opens up to there).
pub(super) fn corner_sides(garment: &Mesh, faces: &[u32], cuts: &Cuts) -> Vec<[u32; 3]> {
    let mut sides = vec![[0u32; 3]; faces.len()];
    if cuts.is_empty() {
        return sides;
    }
    let on_cut: HashSet<u32> = cuts.iter().flat_map(|&(a, b)| [a, b]).collect();
    let mut parent: Vec<u32> = (0..3 * faces.len() as u32).collect();
    fn find(parent: &mut [u32], mut a: u32) -> u32 {
        while parent[a as usize] != a {
            parent[a as usize] = parent[parent[a as usize] as usize];
            a = parent[a as usize];
        }
        a
    }
    // an uncut edge (as its two wedges) seen from two triangles joins their corners at both ends
    let mut seen: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
    for (i, &f) in faces.iter().enumerate() {
        let w = garment.triangle_uvs[f as usize];
        for k in 0..3 {
            let (a, b) = (w[k], w[(k + 1) % 3]);
            if is_cut(garment, cuts, a, b) {
                continue;
            }
            let corner_a = 3 * i as u32 + k as u32;
            let corner_b = 3 * i as u32 + ((k + 1) % 3) as u32;
            let (low, high) = if a < b { (corner_a, corner_b) } else { (corner_b, corner_a) };
            match seen.get(&(a.min(b), a.max(b))) {
                Some(&(other_low, other_high)) => {
                    for (x, y) in [(low, other_low), (high, other_high)] {
                        let (rx, ry) = (find(&mut parent, x), find(&mut parent, y));
                        parent[rx as usize] = ry;
                    }
                }
                None => {
                    seen.insert((a.min(b), a.max(b)), (low, high));
                }
            }
        }
    }
    for (i, &f) in faces.iter().enumerate() {
        let w = garment.triangle_uvs[f as usize];
        for k in 0..3 {
            if on_cut.contains(&garment.uv_vertex[w[k] as usize]) {
                sides[i][k] = find(&mut parent, 3 * i as u32 + k as u32) + 1;
            }
        }
    }
    sides
}

/// A seam point further than this share of the garment's bounding-box diagonal from every vertex is
/// off the garment.
pub const OFF_GARMENT: f64 = 0.01;

/// The user seams `seams` of garment `garment_index` (points at `positions`, #V of `garment`, model
/// units) as garment vertex paths, each consecutive pair joined by a garment edge.
///
/// # Errors
/// `Error::Input` naming the garment, the seam and the point where a seam has fewer than two
/// points, a point lies off the garment, its points snap to one vertex only, or two consecutive
/// points are not joined by any path (different pieces of the garment).
pub fn seam_paths(garment: &Mesh, positions: &[DVec3], garment_index: usize, seams: &[Vec<[f64; 3]>]) -> Result<Vec<Vec<u32>>> {
    let (low, high) = bounds(positions);
    let tolerance = OFF_GARMENT * (high - low).length();
    let neighbours = edges(garment, positions);
    let mut paths = Vec::with_capacity(seams.len());
    for (k, seam) in seams.iter().enumerate() {
        let what = || format!("garment {garment_index} ({}) seam {k}", garment.name);
        if seam.len() < 2 {
            return Err(Error::input(format!("{}: has {} point(s); a seam needs at least 2", what(), seam.len())));
        }
        let mut snapped: Vec<u32> = Vec::with_capacity(seam.len());
        for (p, point) in seam.iter().enumerate() {
            let point = DVec3::from_array(*point);
            let nearest = (0..positions.len()).min_by(|&a, &b| positions[a].distance_squared(point).total_cmp(&positions[b].distance_squared(point)));
            let Some(v) = nearest.filter(|&v| point.is_finite() && positions[v].distance(point) <= tolerance) else {
                return Err(Error::input(format!("{}: point {p} ({:.4}, {:.4}, {:.4}) is off the garment (no vertex within {tolerance:.4})", what(), point.x, point.y, point.z)));
            };
            if snapped.last() != Some(&(v as u32)) {
                snapped.push(v as u32);
            }
        }
        if snapped.len() < 2 {
            return Err(Error::input(format!("{}: its points all snap to vertex {}; a seam needs two different vertices", what(), snapped[0])));
        }
        let mut path = vec![snapped[0]];
        for (p, pair) in snapped.windows(2).enumerate() {
            let Some(leg) = shortest_path(&neighbours, pair[0], pair[1]) else {
                return Err(Error::input(format!("{}: points {p} and {} are not joined by any path on the garment (different pieces)", what(), p + 1)));
            };
            path.extend_from_slice(&leg[1..]);
        }
        paths.push(path);
    }
    Ok(paths)
}

/// The garment edges of `paths` (vertex pairs, smaller first).
///
/// # Errors
/// `Error::Input` where a path names a vertex past the garment or two consecutive vertices that no
/// garment edge joins.
pub(super) fn cut_edges(garment: &Mesh, paths: &[Vec<u32>]) -> Result<HashSet<(u32, u32)>> {
    let mut mesh_edges: HashSet<(u32, u32)> = HashSet::new();
    for t in &garment.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            mesh_edges.insert((a.min(b), a.max(b)));
        }
    }
    let mut cut = HashSet::new();
    for (k, path) in paths.iter().enumerate() {
        for w in path.windows(2) {
            let edge = (w[0].min(w[1]), w[0].max(w[1]));
            if !mesh_edges.contains(&edge) {
                return Err(Error::input(format!("pattern: {} seam {k}: vertices {} and {} are not joined by an edge of the garment", garment.name, w[0], w[1])));
            }
            cut.insert(edge);
        }
    }
    Ok(cut)
}

fn bounds(positions: &[DVec3]) -> (DVec3, DVec3) {
    positions.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| (lo.min(*p), hi.max(*p)))
}

/// Per vertex, its neighbours along the garment's edges and the edges' lengths.
fn edges(garment: &Mesh, positions: &[DVec3]) -> Vec<Vec<(u32, f64)>> {
    let mut seen: HashMap<(u32, u32), ()> = HashMap::new();
    let mut neighbours = vec![Vec::new(); positions.len()];
    for t in &garment.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if seen.insert((a.min(b), a.max(b)), ()).is_none() {
                let length = positions[a as usize].distance(positions[b as usize]);
                neighbours[a as usize].push((b, length));
                neighbours[b as usize].push((a, length));
            }
        }
    }
    neighbours
}

/// Dijkstra from `from` to `to`: the vertices of the shortest edge path, both ends included.
fn shortest_path(neighbours: &[Vec<(u32, f64)>], from: u32, to: u32) -> Option<Vec<u32>> {
    let mut distance = vec![f64::INFINITY; neighbours.len()];
    let mut previous = vec![u32::MAX; neighbours.len()];
    distance[from as usize] = 0.0;
    let mut heap = BinaryHeap::from([NearestFirst(0.0, from)]);
    while let Some(NearestFirst(d, v)) = heap.pop() {
        if d > distance[v as usize] {
            continue;
        }
        if v == to {
            let mut path = vec![to];
            while *path.last()? != from {
                path.push(previous[*path.last()? as usize]);
            }
            path.reverse();
            return Some(path);
        }
        for &(w, length) in &neighbours[v as usize] {
            let through = d + length;
            if through < distance[w as usize] {
                distance[w as usize] = through;
                previous[w as usize] = v;
                heap.push(NearestFirst(through, w));
            }
        }
    }
    None
}

/// The user seams of a job's garments carried onto their transferred result `result` (the garments
/// one after another, triangle k of garment g at `k + ` the triangles of the garments before it, as
/// the result's glb holds them: SPEC section 3 keeps each garment's triangles in order). `sources`:
/// each garment as loaded from the job (its own coordinates, where its seams' points are); `seams`:
/// per garment, its seams. Returns vertex paths of `result` for `PatternOptions::seams`.
///
/// # Errors
/// `Error::Input` where the garments' triangles do not add up to the result's (another garment), and
/// those of `seam_paths`.
pub fn seams_on_result(result: &Mesh, sources: &[&Mesh], seams: &[Vec<Vec<[f64; 3]>>]) -> Result<Vec<Vec<u32>>> {
    let total: usize = sources.iter().map(|s| s.triangle_count()).sum();
    if total != result.triangle_count() || seams.len() > sources.len() {
        return Err(Error::input(format!(
            "pattern: the seams are of {} garment(s) of {total} triangles in all, but {} has {}: mark the seams on the garments of this result",
            sources.len(),
            result.name,
            result.triangle_count()
        )));
    }
    let mut paths = Vec::new();
    let mut offset = 0;
    for (g, (source, garment_seams)) in sources.iter().zip(seams).enumerate() {
        let mut to_result = vec![u32::MAX; source.vertex_count()];
        for (k, t) in source.triangles.iter().enumerate() {
            for (corner, &v) in t.iter().enumerate() {
                to_result[v as usize] = result.triangles[offset + k][corner];
            }
        }
        for path in seam_paths(source, &source.positions, g, garment_seams)? {
            let mut carried: Vec<u32> = path.iter().map(|&v| to_result[v as usize]).collect();
            carried.dedup();
            if carried.len() >= 2 {
                paths.push(carried);
            }
        }
        offset += source.triangle_count();
    }
    Ok(paths)
}

/// The user seams as the app and the command line send them with a pattern request (JSON):
/// `garments`, the loaded source garments' mesh ids in job order, and `seams`, per garment its
/// seams (the job's `garments[i].seams`).
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeamRequest {
    pub garments: Vec<u32>,
    #[serde(default)]
    pub seams: Vec<Vec<Vec<[f64; 3]>>>,
}

impl SeamRequest {
    /// `text` parsed; the empty string is no seams.
    ///
    /// # Errors
    /// `Error::Input` naming what does not parse.
    pub fn parse(text: &str) -> Result<SeamRequest> {
        if text.trim().is_empty() {
            return Ok(SeamRequest::default());
        }
        serde_json::from_str(text).map_err(|e| Error::input(format!("pattern: the seams do not read: {e}")))
    }
}
