//! Darts: a cut from a panel's rim to a point inside it, along the garment's edges, so that the flat
//! panel can open a wedge where the garment is curved (sewn closed, the wedge's two legs come back
//! together). See the top note of `pattern/mod.rs` for how a dart's point is chosen and when a dart
//! is kept.

use std::collections::{BinaryHeap, HashMap, HashSet};

use crate::nearest_first::NearestFirst;

use glam::DVec2;

/// A dart of a panel: its point (a panel vertex) and its mouth (the two panel vertices where its
/// legs leave the rim; one garment vertex cut in two).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dart {
    pub point: u32,
    pub mouth: [u32; 2],
}

/// Per panel vertex, whether it lies on a rim edge (an edge of one triangle only).
pub(super) fn on_rim(vertex_count: usize, triangles: &[[u32; 3]]) -> Vec<bool> {
    let mut count: HashMap<(u32, u32), u32> = HashMap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut rim = vec![false; vertex_count];
    for (&(a, b), &n) in &count {
        if n == 1 {
            rim[a as usize] = true;
            rim[b as usize] = true;
        }
    }
    rim
}

/// Per panel vertex of a panel inside its rim, the curvature the flattening must absorb there: the
/// angle defect `2 pi - sum of the corner angles` of the garment's triangles (`rest`, true scale)
/// at the vertex, summed over the vertex and its neighbours (a crumpled garment's defects alternate
/// in sign from vertex to vertex; their sum over a ring is the curvature a dart can take). Rim
/// vertices get `None`.
pub(super) fn gathered_curvature(vertex_count: usize, triangles: &[[u32; 3]], rest: &[[DVec2; 3]], rim: &[bool]) -> Vec<Option<f64>> {
    let mut angle = vec![0.0; vertex_count];
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); vertex_count];
    for (t, r) in triangles.iter().zip(rest) {
        for k in 0..3 {
            let (u, v) = (r[(k + 1) % 3] - r[k], r[(k + 2) % 3] - r[k]);
            angle[t[k] as usize] += u.angle_to(v).abs();
            neighbours[t[k] as usize].push(t[(k + 1) % 3]);
        }
    }
    let defect: Vec<f64> = (0..vertex_count).map(|v| if rim[v] { 0.0 } else { std::f64::consts::TAU - angle[v] }).collect();
    (0..vertex_count)
        .map(|v| {
            if rim[v] {
                return None;
            }
            let mut ring: Vec<u32> = neighbours[v].clone();
            ring.sort_unstable();
            ring.dedup();
            Some(defect[v] + ring.iter().map(|&w| defect[w as usize]).sum::<f64>())
        })
        .collect()
}

/// The shortest path along the panel's inner edges (lengths from `rest`) from `point` to the rim:
/// panel vertices from a rim vertex to `point`, every other vertex inside the rim. `None` where no
/// inner path reaches the rim.
pub(super) fn path_to_rim(point: u32, triangles: &[[u32; 3]], rest: &[[DVec2; 3]], rim: &[bool]) -> Option<Vec<u32>> {
    let mut uses: HashMap<(u32, u32), (u32, f64)> = HashMap::new();
    for (t, r) in triangles.iter().zip(rest) {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let entry = uses.entry((a.min(b), a.max(b))).or_insert((0, r[k].distance(r[(k + 1) % 3])));
            entry.0 += 1;
        }
    }
    let mut adjacent: HashMap<u32, Vec<(u32, f64)>> = HashMap::new();
    for (&(a, b), &(n, length)) in &uses {
        if n == 2 {
            adjacent.entry(a).or_default().push((b, length));
            adjacent.entry(b).or_default().push((a, length));
        }
    }
    // Dijkstra from the point; a rim vertex ends a path, no path goes through one
    let mut distance: HashMap<u32, f64> = HashMap::from([(point, 0.0)]);
    let mut from: HashMap<u32, u32> = HashMap::new();
    let mut heap = BinaryHeap::from([NearestFirst(0.0, point)]);
    let mut done: HashSet<u32> = HashSet::new();
    while let Some(NearestFirst(d, v)) = heap.pop() {
        if !done.insert(v) {
            continue;
        }
        if rim[v as usize] {
            let mut path = vec![v];
            while let Some(&w) = from.get(path.last()?) {
                path.push(w);
            }
            return Some(path);
        }
        for &(w, length) in adjacent.get(&v).map_or(&[][..], |a| a.as_slice()) {
            let next = d + length;
            if distance.get(&w).is_none_or(|&old| next < old) {
                distance.insert(w, next);
                from.insert(w, v);
                heap.push(NearestFirst(next, w));
            }
        }
    }
    None
}

/// Cuts the panel along `path` (from a rim vertex to the dart's point, as `path_to_rim` gives it):
/// every path vertex but the point is cut in two, the triangles on one side of the path taking the
/// new copy (with its garment vertex and flat place). Returns the dart, or `None` (nothing changed)
/// where the path does not part the triangles around one of its vertices.
pub(super) fn cut(path: &[u32], triangles: &mut [[u32; 3]], vertices: &mut Vec<u32>, flat: &mut Vec<DVec2>) -> Option<Dart> {
    let (&point, legs) = path.split_last()?;
    if legs.is_empty() {
        return None;
    }
    let cut_edges: HashSet<(u32, u32)> = path.windows(2).map(|w| (w[0].min(w[1]), w[0].max(w[1]))).collect();
    let mut staged = triangles.to_vec();
    let mut new_vertices = Vec::new();
    let mut mouth = None;
    for &v in legs {
        let around: Vec<usize> = (0..staged.len()).filter(|&t| staged[t].contains(&v)).collect();
        // triangles around v joined through their edges at v that are not cut
        let mut by_edge: HashMap<u32, Vec<usize>> = HashMap::new();
        for (i, &t) in around.iter().enumerate() {
            for &w in &staged[t] {
                if w != v && !cut_edges.contains(&(v.min(w), v.max(w))) {
                    by_edge.entry(w).or_default().push(i);
                }
            }
        }
        let mut side = vec![usize::MAX; around.len()];
        let mut sides = 0;
        for start in 0..around.len() {
            if side[start] != usize::MAX {
                continue;
            }
            let mut stack = vec![start];
            side[start] = sides;
            while let Some(i) = stack.pop() {
                for &w in &staged[around[i]] {
                    for &j in by_edge.get(&w).map_or(&[][..], |s| s.as_slice()) {
                        if side[j] == usize::MAX {
                            side[j] = sides;
                            stack.push(j);
                        }
                    }
                }
            }
            sides += 1;
        }
        if sides != 2 {
            return None;
        }
        let copy = (vertices.len() + new_vertices.len()) as u32;
        new_vertices.push(v);
        for (i, &t) in around.iter().enumerate() {
            if side[i] == 1 {
                for corner in staged[t].iter_mut() {
                    if *corner == v {
                        *corner = copy;
                    }
                }
            }
        }
        if mouth.is_none() {
            mouth = Some([v, copy]);
        }
    }
    triangles.copy_from_slice(&staged);
    for v in new_vertices {
        vertices.push(vertices[v as usize]);
        flat.push(flat[v as usize]);
    }
    Some(Dart { point, mouth: mouth? })
}

/// Whether two edges of the rims (loops of points) cross; edges that share a rim point do not count.
pub(super) fn rims_cross(rims: &[Vec<DVec2>]) -> bool {
    let segments: Vec<(DVec2, DVec2)> = rims.iter().flat_map(|rim| (0..rim.len()).map(move |k| (rim[k], rim[(k + 1) % rim.len()]))).collect();
    // a coarse grid over the segments' boxes, so that only neighbours are compared
    let (lo, hi) = segments.iter().fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), (a, b)| (lo.min(a.min(*b)), hi.max(a.max(*b))));
    let cells = (segments.len() as f64).sqrt().ceil().max(1.0);
    let cell = ((hi - lo) / cells).max(DVec2::splat(f64::MIN_POSITIVE));
    let index = |p: DVec2| (((p - lo) / cell).floor().clamp(DVec2::ZERO, DVec2::splat(cells - 1.0))).as_ivec2();
    let mut grid: HashMap<(i32, i32), Vec<usize>> = HashMap::new();
    for (s, (a, b)) in segments.iter().enumerate() {
        let (i0, i1) = (index(a.min(*b)), index(a.max(*b)));
        for x in i0.x..=i1.x {
            for y in i0.y..=i1.y {
                grid.entry((x, y)).or_default().push(s);
            }
        }
    }
    let cross = |(a, b): (DVec2, DVec2), (c, d): (DVec2, DVec2)| {
        if a == c || a == d || b == c || b == d {
            return false;
        }
        let side = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
        let (d1, d2, d3, d4) = (side(c, d, a), side(c, d, b), side(a, b, c), side(a, b, d));
        d1 * d2 < 0.0 && d3 * d4 < 0.0
    };
    grid.values().any(|members| members.iter().enumerate().any(|(i, &s)| members[i + 1..].iter().any(|&t| cross(segments[s], segments[t]))))
}
