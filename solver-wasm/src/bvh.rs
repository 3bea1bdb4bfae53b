//! Closest points on a triangle mesh through a bounding-volume hierarchy.
//!
//! Written here rather than with `parry3d` or `bvh`: the correspondence and fitting stages need the
//! closest *compatible* point (a filter on the candidate triangle, e.g. normals within 90 degrees),
//! which those crates' point queries cannot prune by, and the flat node array (`nodes`, `triangle
//! order`) is the layout the GPU kernels traverse. Nodes split at the median of the longest axis of
//! their triangles' centroids, down to `LEAF_SIZE` triangles; queries descend nearest child first and
//! prune by box distance, so a query costs O(log F) on typical meshes.

use glam::DVec3;

use crate::mesh::{Mesh, SurfacePoint};

const LEAF_SIZE: usize = 4;
/// Room for a descent of any tree of up to 2^62 triangles.
const STACK_DEPTH: usize = 64;

/// One node: an axis-aligned box and either two children or a range of `order`.
#[derive(Debug, Clone, Copy)]
pub struct BvhNode {
    pub min: DVec3,
    pub max: DVec3,
    /// Leaf: first index into `order`.
    pub first: u32,
    /// Leaf: number of triangles (> 0); inner: 0.
    pub count: u32,
    /// Inner: left and right child node indices.
    pub children: [u32; 2],
}

/// The closest point found by a query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestPoint {
    pub point: SurfacePoint,
    pub position: DVec3,
    pub distance: f64,
}

/// A BVH over a snapshot of a mesh's triangles.
#[derive(Debug, Clone)]
pub struct Bvh {
    pub nodes: Vec<BvhNode>,
    /// Triangle indices in leaf order.
    pub order: Vec<u32>,
    corners: Vec<[DVec3; 3]>,
}

impl Bvh {
    /// Builds the hierarchy over `mesh`'s triangles (degenerate ones included: their closest point is
    /// still well defined).
    pub fn new(mesh: &Mesh) -> Bvh {
        let corners: Vec<[DVec3; 3]> = (0..mesh.triangle_count()).map(|f| mesh.triangle_positions(f)).collect();
        let centroids: Vec<DVec3> = corners.iter().map(|[a, b, c]| (*a + *b + *c) / 3.0).collect();
        let mut order: Vec<u32> = (0..corners.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * corners.len() / LEAF_SIZE + 1);
        if !corners.is_empty() {
            build(&corners, &centroids, &mut order, 0, corners.len(), &mut nodes);
        }
        Bvh { nodes, order, corners }
    }

    /// The closest point of the mesh to `query`; `None` only for an empty mesh.
    pub fn closest_point(&self, query: DVec3) -> Option<ClosestPoint> {
        self.closest_point_filtered(query, f64::INFINITY, &|_| true)
    }

    /// The closest point of the mesh to `query`, searched starting from face `hint` (for example the
    /// answer for a nearby query): the hint's distance bounds the search from the start, so most of
    /// the tree is pruned at once. The answer is the closest point all the same (on a tie, the hint).
    pub fn closest_point_near(&self, query: DVec3, hint: u32) -> Option<ClosestPoint> {
        self.closest_point_filtered_near(query, f64::INFINITY, &|_| true, hint)
    }

    /// The closest point to `query` among triangles for which `accept(face)` holds and within
    /// `max_distance`; `None` when there is none.
    pub fn closest_point_filtered(&self, query: DVec3, max_distance: f64, accept: &dyn Fn(u32) -> bool) -> Option<ClosestPoint> {
        self.search(query, None, max_distance * max_distance, accept)
    }

    /// `closest_point_filtered`, searched starting from face `hint` when it is accepted and within
    /// `max_distance` (the same answer, found faster when the hint is near it).
    pub fn closest_point_filtered_near(&self, query: DVec3, max_distance: f64, accept: &dyn Fn(u32) -> bool, hint: u32) -> Option<ClosestPoint> {
        if let Some(&[a, b, c]) = self.corners.get(hint as usize) {
            let (position, barycentric) = closest_point_on_triangle(query, a, b, c);
            let squared = position.distance_squared(query);
            if squared <= max_distance * max_distance && accept(hint) {
                let start = ClosestPoint { point: SurfacePoint { face: hint, barycentric }, position, distance: squared.sqrt() };
                return self.search(query, Some(start), squared, accept);
            }
        }
        self.closest_point_filtered(query, max_distance, accept)
    }

    fn search(&self, query: DVec3, mut best: Option<ClosestPoint>, mut best_squared: f64, accept: &dyn Fn(u32) -> bool) -> Option<ClosestPoint> {
        if self.nodes.is_empty() {
            return None;
        }
        // Median splits keep the tree balanced (depth <= log2 F + 1) and a descent holds at most one
        // entry per level plus one: a fixed stack on the call stack, no allocation per query.
        let mut stack = [(0u32, 0.0f64); STACK_DEPTH];
        let mut len = 1;
        stack[0] = (0, box_distance_squared(&self.nodes[0], query));
        while len > 0 {
            len -= 1;
            let (index, box_squared) = stack[len];
            if box_squared > best_squared {
                continue;
            }
            let node = &self.nodes[index as usize];
            if node.count > 0 {
                for &face in &self.order[node.first as usize..(node.first + node.count) as usize] {
                    let [a, b, c] = self.corners[face as usize];
                    // The triangle's own box bounds its distance from below: most of a leaf's
                    // triangles are passed over without the closest-point computation.
                    let gap = (a.min(b).min(c) - query).max(query - a.max(b).max(c)).max(DVec3::ZERO);
                    if gap.length_squared() > best_squared {
                        continue;
                    }
                    let (position, barycentric) = closest_point_on_triangle(query, a, b, c);
                    let squared = position.distance_squared(query);
                    if squared < best_squared && accept(face) {
                        best_squared = squared;
                        best = Some(ClosestPoint { point: SurfacePoint { face, barycentric }, position, distance: squared.sqrt() });
                    }
                }
            } else {
                let [left, right] = node.children;
                let dl = box_distance_squared(&self.nodes[left as usize], query);
                let dr = box_distance_squared(&self.nodes[right as usize], query);
                // Push the farther child first so the nearer one is searched first.
                let (near, far) = if dl < dr { ((left, dl), (right, dr)) } else { ((right, dr), (left, dl)) };
                stack[len] = far;
                stack[len + 1] = near;
                len += 2;
            }
        }
        best
    }
}

fn build(corners: &[[DVec3; 3]], centroids: &[DVec3], order: &mut [u32], start: usize, end: usize, nodes: &mut Vec<BvhNode>) -> u32 {
    let (mut min, mut max) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    let (mut cmin, mut cmax) = (min, max);
    for &f in &order[start..end] {
        for p in corners[f as usize] {
            min = min.min(p);
            max = max.max(p);
        }
        cmin = cmin.min(centroids[f as usize]);
        cmax = cmax.max(centroids[f as usize]);
    }
    let index = nodes.len() as u32;
    nodes.push(BvhNode { min, max, first: start as u32, count: (end - start) as u32, children: [0, 0] });
    let extent = cmax - cmin;
    if end - start <= LEAF_SIZE || extent.max_element() <= 0.0 {
        return index;
    }
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = (start + end) / 2;
    order[start..end].select_nth_unstable_by(mid - start, |&a, &b| centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis]));
    let left = build(corners, centroids, order, start, mid, nodes);
    let right = build(corners, centroids, order, mid, end, nodes);
    let node = &mut nodes[index as usize];
    node.count = 0;
    node.children = [left, right];
    index
}

fn box_distance_squared(node: &BvhNode, p: DVec3) -> f64 {
    let d = (node.min - p).max(p - node.max).max(DVec3::ZERO);
    d.length_squared()
}

/// The closest point to `p` on triangle `(a, b, c)` and its barycentric coordinates, by the Voronoi
/// regions of the triangle's vertices, edges and face (Ericson, Real-Time Collision Detection, 5.1.5).
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, [f64; 3]) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0]);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, [1.0 - v, v, 0.0]);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, [1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, [0.0, 1.0 - w, w]);
    }
    let denominator = va + vb + vc;
    if denominator.abs() < f64::MIN_POSITIVE {
        // Degenerate (zero-area) triangle that failed every region test: fall back to vertex a.
        return (a, [1.0, 0.0, 0.0]);
    }
    let v = vb / denominator;
    let w = vc / denominator;
    (a + ab * v + ac * w, [1.0 - v - w, v, w])
}
