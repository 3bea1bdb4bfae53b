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

/// 0 at `edge0`, 1 at `edge1` (either order), Hermite between.
fn smoothstep(edge0: f64, edge1: f64, x: f64) -> f64 {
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
    let mut vertex_faces: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (f, t) in triangles.iter().enumerate() {
        for &v in t {
            vertex_faces[v as usize].push(f as u32);
        }
    }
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
            let spread: Vec<f64> = (0..n)
                .map(|v| topology.one_ring(v as u32).iter().fold(weight[v], |w, &u| w.max(options.ring_decay * weight[u as usize])))
                .collect();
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
fn keep_where_better(positions: &mut [DVec3], before: &[DVec3], triangles: &[[u32; 3]], topology: &Topology, before_fold: &[f64], after_fold: &[f64], options: &FoldRelaxationOptions) {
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
        let (c, k): (Vec<f64>, Vec<f64>) = (0..n)
            .map(|v| topology.one_ring(v as u32).iter().fold((change[v], count[v]), |(c, k), &u| (c + change[u as usize], k + count[u as usize])))
            .unzip();
        change = c;
        count = k;
    }
    for v in 0..n {
        let mean = if count[v] > 0.0 { change[v] / count[v] } else { 0.0 };
        let keep = smoothstep(0.05, -0.05, mean);
        positions[v] = before[v].lerp(positions[v], keep);
    }
}
