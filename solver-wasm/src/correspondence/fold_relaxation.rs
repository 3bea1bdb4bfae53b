//! Fold removal on a surface map: the last refinement of the correspondence.
//!
//! Where a region of the source body has more area than the part of the target it lands on (a human's
//! armpit closing as the arm turns into a front leg, a shin on a stubby hind leg), the closest-point
//! term presses it onto the target surface and it folds: its triangles turn over. The gradient terms
//! cannot undo a fold once the closest-point term holds both layers on the surface. This pass irons
//! folds out the way surface untangling does: each vertex moves toward the mean of its neighbours,
//! projected back onto the target (Jacobi sweeps of uniform Laplacian smoothing constrained to the
//! surface), by a weight that says how folded the triangles around it are.
//!
//! The weight is a continuous function of the geometry (a smooth step of how far a triangle's normal
//! has turned from the target's and of how far its area has shrunk, spread two rings by a decaying
//! maximum), and the number of sweeps is fixed: there is no accept-or-undo decision that round-off
//! could tip one way or the other, so rotating, scaling or moving the target moves the result alike.
//! Marker vertices never move.
//!
//! What smoothing leaves (a triangle turned over inside a crumpled patch, a navel's dimple pressed
//! flat, a crease hovering across an armpit) `untangle` takes one vertex at a time: each is offered a
//! few places (where it is, its ring's mean, its star's kernel point, halfway to these, and in and out
//! along the target's normal) and moves only where the triangles around it come out less folded by
//! the report's own measure, by a margin far above round-off, so it cannot make anything worse and
//! the frame of the target cannot tip its decisions (tests/it/transfer_invariance.rs: 1.8e-7 D).
//!
//! Measured on the presets when the pass was written (13 Dec 2026, native `examples/run_job`), share
//! of body triangles flipped, whole body / under the garments (the markers and the schedule have
//! changed since: the current figures are the README's "How intact the deformed body comes out"):
//! | | before | relaxation 30 sweeps + untangling on the surface only | final (15 sweeps, off-surface offers) |
//! |---|---|---|---|
//! | cow, shirt | 17.6% / 1.7% | 13.3% / 1.3% | 8.2% / 0.67% |
//! | cow, trousers | 17.6% / 1.7% | 13.3% / 1.1% | 8.2% / 0.49% |
//! | fox, shirt | 12.9% / 3.3% | 9.1% / 2.4% | 3.9% / 0.40% |
//! | female, both | 6.9% / 0% | 3.9% / 0% | 1.7% / 0% |
//! ("before" is the match cosine of 0.3 without the untangling.) The price: the hands and feet,
//! which have far more surface than the hooves and paws they land on, are no longer folded flat but
//! crumpled with their triangles facing out, so the body has more sharp edges (edges whose two
//! triangles turn more than 90 degrees from each other: 4.6% -> 11.5% of the cow's), the same share as
//! before under the garments (6.2%); its area over the target's grows (cow 1.09 -> 1.25), its distance
//! to the target shrinks (mean 0.0040 -> 0.0034 D). The untangling costs 0.3-0.4 s natively.
//! Judging moves by the interpolated normals the relaxation uses (not the target face's) left more
//! flipped by the report's figure (fox 11.4% instead of 8.5% at the middle column's stage).

use glam::DVec3;

use crate::topology::Topology;

/// How far the relaxation goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoldRelaxationOptions {
    /// Jacobi sweeps. Default 30.
    pub sweeps: usize,
    /// Rings of neighbours around folded triangles that move with them (the weight decays by
    /// `ring_decay` a ring). Default 2.
    pub rings: usize,
    /// Default 0.7.
    pub ring_decay: f64,
    /// Rings over which a vertex judges whether the relaxation helped (`keep_where_better`). Default 3.
    pub judge_rings: usize,
}

impl Default for FoldRelaxationOptions {
    fn default() -> Self {
        Self { sweeps: 30, rings: 2, ring_decay: 0.7, judge_rings: 3 }
    }
}

/// What the relaxation did.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct FoldRelaxation {
    pub sweeps: usize,
    /// Vertices that moved (weight above zero) in the first sweep.
    pub moved_vertices: usize,
}

/// How folded a triangle is, in [0, 1], from the cosine between its normal and the target's at its
/// closest point and from its area over its fair share: 1 when turned over or crushed, 0 when both are
/// comfortably fine, a smooth step between.
pub fn foldedness(cosine: f64, area_share: f64) -> f64 {
    let turned = smoothstep(0.2, -0.2, cosine);
    let crushed = smoothstep(0.05, 0.01, area_share);
    turned.max(crushed)
}

/// Per vertex, the triangles that have it as a corner.
pub(super) fn faces_around_vertices(n: usize, triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut faces: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (f, t) in triangles.iter().enumerate() {
        for &v in t {
            faces[v as usize].push(f as u32);
        }
    }
    faces
}

/// 0 at `edge0`, 1 at `edge1` (either order), Hermite between.
pub(super) fn smoothstep(edge0: f64, edge1: f64, x: f64) -> f64 {
    let t = ((x - edge0) / (edge1 - edge0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Irons folds out of `positions` (a map of a mesh with `triangles` and `topology` onto a surface).
/// `folded(positions, f)` is triangle `f`'s `foldedness`; `project(v, p)` is the closest point of the
/// surface to `p`, the new place of vertex `v`; `fixed` vertices stay.
pub fn relax_folds(
    positions: &mut [DVec3],
    triangles: &[[u32; 3]],
    topology: &Topology,
    fixed: &[bool],
    folded: &dyn Fn(&[DVec3], usize) -> f64,
    project: &dyn Fn(usize, DVec3) -> DVec3,
    options: &FoldRelaxationOptions,
) -> FoldRelaxation {
    let n = positions.len();
    let before = positions.to_vec();
    let mut report = FoldRelaxation::default();
    let vertex_faces = faces_around_vertices(n, triangles);
    // A triangle's foldedness depends on its corners only: after a sweep only the triangles around
    // the moved vertices are evaluated again.
    let mut fold: Vec<f64> = (0..triangles.len()).map(|f| folded(positions, f)).collect();
    let before_fold = fold.clone();
    for sweep in 0..options.sweeps {
        let mut weight = vec![0.0f64; n];
        for (t, &b) in triangles.iter().zip(&fold) {
            if b > 0.0 {
                for &v in t {
                    weight[v as usize] = weight[v as usize].max(b);
                }
            }
        }
        for _ in 0..options.rings {
            let spread: Vec<f64> = (0..n).map(|v| topology.one_ring(v as u32).iter().fold(weight[v], |w, &u| w.max(options.ring_decay * weight[u as usize]))).collect();
            weight = spread;
        }
        for (w, &f) in weight.iter_mut().zip(fixed) {
            if f {
                *w = 0.0;
            }
        }
        let moving: Vec<usize> = (0..n).filter(|&v| weight[v] > 0.0).collect();
        if sweep == 0 {
            report.moved_vertices = moving.len();
        }
        if moving.is_empty() {
            break;
        }
        report.sweeps += 1;
        // Jacobi: every new position from the old ones.
        let moved: Vec<DVec3> = moving
            .iter()
            .map(|&v| {
                let ring = topology.one_ring(v as u32);
                let mean = ring.iter().map(|&u| positions[u as usize]).sum::<DVec3>() / ring.len().max(1) as f64;
                positions[v].lerp(project(v, mean), weight[v])
            })
            .collect();
        for (&v, p) in moving.iter().zip(moved) {
            positions[v] = p;
        }
        let mut touched: Vec<u32> = moving.iter().flat_map(|&v| vertex_faces[v].iter().copied()).collect();
        touched.sort_unstable();
        touched.dedup();
        for f in touched {
            fold[f as usize] = folded(positions, f as usize);
        }
    }
    keep_where_better(positions, &before, triangles, topology, &before_fold, &fold, options);
    report
}

/// Smoothing cannot iron every fold: a hand pressed onto a hoof only gets flatter and more of it turns
/// over. Where the relaxation made the triangles around a vertex more folded than before, the vertex
/// goes back toward where it was, by a smooth step of the change averaged over a few rings (again no
/// yes-or-no decision).
fn keep_where_better(
    positions: &mut [DVec3],
    before: &[DVec3],
    triangles: &[[u32; 3]],
    topology: &Topology,
    before_fold: &[f64],
    after_fold: &[f64],
    options: &FoldRelaxationOptions,
) {
    let n = positions.len();
    let mut change = vec![0.0f64; n];
    let mut count = vec![0.0f64; n];
    for f in 0..triangles.len() {
        let (old, new) = (before_fold[f], after_fold[f]);
        for &v in &triangles[f] {
            change[v as usize] += new - old;
            count[v as usize] += 1.0;
        }
    }
    for _ in 0..options.judge_rings {
        let (c, k): (Vec<f64>, Vec<f64>) =
            (0..n).map(|v| topology.one_ring(v as u32).iter().fold((change[v], count[v]), |(c, k), &u| (c + change[u as usize], k + count[u as usize]))).unzip();
        change = c;
        count = k;
    }
    for v in 0..n {
        let mean = if count[v] > 0.0 { change[v] / count[v] } else { 0.0 };
        let keep = smoothstep(0.05, -0.05, mean);
        positions[v] = before[v].lerp(positions[v], keep);
    }
}

/// How much less folded (summed `foldedness`) a vertex's star must come out for `untangle` to move it.
const DECISION_MARGIN: f64 = 0.05;

/// Vertices of triangles more folded than this are offered moves (a triangle turned 90 degrees from
/// the target is at one half).
const CANDIDATE_FOLD: f64 = 0.2;

/// How far off the surface an offer goes, over the mean length of the vertex's ring edges.
const OFFSET_DEPTH: f64 = 0.75;

fn triangle_normal(positions: &[DVec3], [a, b, c]: [u32; 3]) -> DVec3 {
    let (a, b, c) = (positions[a as usize], positions[b as usize], positions[c as usize]);
    (b - a).cross(c - a)
}

/// What the untangling did.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Untangling {
    pub sweeps: usize,
    /// Vertex moves kept (each lowered the foldedness of the triangles around the vertex).
    pub moves: usize,
}

/// The surface near a point: its closest point and the surface normal there.
pub type SurfaceAt<'a> = &'a dyn Fn(usize, DVec3) -> (DVec3, DVec3);

/// Untangles what the relaxation left folded, one vertex at a time (Gauss-Seidel): each vertex of a
/// folded triangle (foldedness above one half) is offered the point of its star's kernel, in the
/// target's tangent plane at its closest point, nearest the mean of its neighbours (the place from
/// which every triangle around it faces the way the target does), carried back onto the surface by
/// `surface`. The move is kept only where it lowers the summed foldedness of the triangles around the
/// vertex, so the body's total foldedness only goes down and nothing unfolded is disturbed.
#[allow(clippy::too_many_arguments)]
pub fn untangle(
    positions: &mut [DVec3],
    triangles: &[[u32; 3]],
    topology: &Topology,
    fixed: &[bool],
    folded: &dyn Fn(&[DVec3], usize) -> f64,
    surface: SurfaceAt,
    sweeps: usize,
) -> Untangling {
    let n = positions.len();
    let mut report = Untangling::default();
    let vertex_faces = faces_around_vertices(n, triangles);
    let mut fold: Vec<f64> = (0..triangles.len()).map(|f| folded(positions, f)).collect();
    // A vertex whose star has not changed since it was last offered its moves would refuse them again.
    let mut stale = vec![true; n];
    for _ in 0..sweeps {
        let mut candidates: Vec<u32> =
            fold.iter().enumerate().filter(|(_, &b)| b > CANDIDATE_FOLD).flat_map(|(f, _)| triangles[f]).filter(|&v| !fixed[v as usize] && stale[v as usize]).collect();
        candidates.sort_unstable();
        candidates.dedup();
        if candidates.is_empty() {
            break;
        }
        report.sweeps += 1;
        let mut moved = 0;
        for v in candidates {
            let v = v as usize;
            let star = &vertex_faces[v];
            let ring = topology.one_ring(v as u32);
            let old = positions[v];
            let (on_surface, normal) = surface(v, old);
            let normal = normal.normalize_or_zero();
            let mean = ring.iter().map(|&u| positions[u as usize]).sum::<DVec3>() / ring.len().max(1) as f64;
            // Offers on the surface: where the vertex is, its ring's mean, and its star's kernel point
            // across the target's normal and across the star's own normal, and halfway to each.
            let mut offers = vec![old, mean, old.lerp(mean, 0.5)];
            let own: DVec3 = star.iter().map(|&f| triangle_normal(positions, triangles[f as usize])).sum();
            for across in [normal, own] {
                if let Some(point) = kernel_point(positions, triangles, star, v, ring, across) {
                    offers.extend([point, old.lerp(point, 0.5)]);
                }
            }
            // A move (or a later offer over an earlier one) must win by `DECISION_MARGIN`, far above
            // what round-off and the solves' tolerance change, so that moving, turning or scaling the
            // target cannot tip a decision and the result moves with it.
            let mut best: (f64, DVec3, Vec<f64>) = (star.iter().map(|&f| fold[f as usize]).sum::<f64>(), old, Vec::new());
            // Foldedness is never negative, so an offer is dropped as soon as the triangles measured
            // so far sum past what it must beat (the rest are not measured).
            let offer = |point: DVec3, positions: &mut [DVec3], best: &mut (f64, DVec3, Vec<f64>)| {
                positions[v] = point;
                let bar = best.0 - DECISION_MARGIN;
                let mut after = Vec::with_capacity(star.len());
                let mut total = 0.0;
                for &f in star {
                    let b = folded(positions, f as usize);
                    total += b;
                    if !(total < bar) {
                        return;
                    }
                    after.push(b);
                }
                *best = (total, point, after);
            };
            let mut base = on_surface;
            // Where the mean lies in the kernel, the kernel points are the mean again: an offer made
            // twice cannot win twice, so each distinct point is tried once.
            let mut tried: Vec<DVec3> = Vec::with_capacity(offers.len());
            for point in offers {
                // A star's foldedness is never below 0: once the best is within the margin of it, no
                // later offer can win.
                if best.0 < DECISION_MARGIN {
                    break;
                }
                if tried.contains(&point) {
                    continue;
                }
                tried.push(point);
                offer(if point == old { on_surface } else { surface(v, point).0 }, positions, &mut best);
            }
            if !best.2.is_empty() {
                base = best.1;
            }
            // Then off the surface, in and out along the target's normal by a share of the ring's
            // size: a dimple or a crease keeps its triangles' areas and faces where the target does.
            let size = ring.iter().map(|&u| positions[u as usize].distance(old)).sum::<f64>() / ring.len().max(1) as f64;
            for depth in [OFFSET_DEPTH, -OFFSET_DEPTH, 0.5 * OFFSET_DEPTH, -0.5 * OFFSET_DEPTH] {
                if best.0 < DECISION_MARGIN {
                    break;
                }
                offer(base + normal * (depth * size), positions, &mut best);
            }
            positions[v] = best.1;
            stale[v] = false;
            if !best.2.is_empty() {
                for (&f, b) in star.iter().zip(best.2) {
                    fold[f as usize] = b;
                    for &u in &triangles[f as usize] {
                        stale[u as usize] = true;
                    }
                }
                moved += 1;
            }
        }
        report.moves += moved;
        if moved == 0 {
            break;
        }
    }
    report
}

/// The point of vertex `v`'s star kernel (in the plane through `v` across `normal`, where every
/// triangle of the star keeps a positive area seen along `normal`) nearest the mean of `ring`; `None`
/// where the kernel is empty.
fn kernel_point(positions: &[DVec3], triangles: &[[u32; 3]], star: &[u32], v: usize, ring: &[u32], normal: DVec3) -> Option<DVec3> {
    let normal = normal.try_normalize()?;
    let origin = positions[v];
    let u_axis = normal.any_orthonormal_vector();
    let w_axis = normal.cross(u_axis);
    let flat = |p: DVec3| glam::DVec2::new((p - origin).dot(u_axis), (p - origin).dot(w_axis));
    let mean = flat(ring.iter().map(|&u| positions[u as usize]).sum::<DVec3>() / ring.len().max(1) as f64);
    let reach = ring.iter().map(|&u| flat(positions[u as usize]).length()).fold(0.0, f64::max);
    if !(reach > 0.0) {
        return None;
    }
    // Start from a square around the star (wide enough that the kernel's point nearest the mean does
    // not depend on how the square is turned) and clip it by each triangle's half-plane: the side of
    // its opposite edge (a -> b, in the triangle's winding) where (x, a, b) turns like the target.
    let r = 4.0 * reach;
    let mut polygon = vec![glam::DVec2::new(-r, -r), glam::DVec2::new(r, -r), glam::DVec2::new(r, r), glam::DVec2::new(-r, r)];
    for &f in star {
        let t = triangles[f as usize];
        let k = t.iter().position(|&c| c as usize == v)?;
        let (a, b) = (flat(positions[t[(k + 1) % 3] as usize]), flat(positions[t[(k + 2) % 3] as usize]));
        let edge = b - a;
        // side(x) > 0: x is left of a -> b, by a height of at least 5% of the edge's length
        let margin = 0.05 * edge.length_squared();
        let side = |x: glam::DVec2| edge.perp_dot(x - a) - margin;
        polygon = clip(&polygon, &side);
        if polygon.len() < 3 {
            return None;
        }
    }
    // the mean where the kernel holds it, else the kernel's point nearest the mean (on its boundary)
    let inside = polygon.iter().zip(polygon.iter().cycle().skip(1)).all(|(&p, &q)| (q - p).perp_dot(mean - p) >= 0.0);
    let chosen = if inside {
        mean
    } else {
        polygon
            .iter()
            .zip(polygon.iter().cycle().skip(1))
            .map(|(&p, &q)| {
                let t = ((mean - p).dot(q - p) / (q - p).length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
                p + (q - p) * t
            })
            .min_by(|a, b| a.distance_squared(mean).total_cmp(&b.distance_squared(mean)))?
    };
    Some(origin + u_axis * chosen.x + w_axis * chosen.y)
}

/// `polygon` (counter-clockwise) clipped to where `side` is positive (Sutherland-Hodgman, one plane).
fn clip(polygon: &[glam::DVec2], side: &dyn Fn(glam::DVec2) -> f64) -> Vec<glam::DVec2> {
    let mut out = Vec::with_capacity(polygon.len() + 1);
    for (k, &p) in polygon.iter().enumerate() {
        let q = polygon[(k + 1) % polygon.len()];
        let (sp, sq) = (side(p), side(q));
        if sp >= 0.0 {
            out.push(p);
        }
        if (sp >= 0.0) != (sq >= 0.0) {
            out.push(p + (q - p) * (sp / (sp - sq)));
        }
    }
    out
}
