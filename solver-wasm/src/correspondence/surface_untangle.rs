//! Untangling on the target's surface: the folds that the vertex-by-vertex passes leave
//! (`fold_relaxation`), removed a whole region at a time, its rim included, with no chart.
//!
//! A fold of the body map is a patch of the deformed source body lying on the target the wrong way
//! round: its triangles' normals turned against the target's (SPEC section 5's `flipped`). The crease
//! repair (`crease_repair`) flattened the target under each fold into a chart and kept the fold's
//! rim; on the zoo the rims of the creases under the garments were themselves folded, so it could not
//! help there. This pass needs no chart and moves the rim too:
//!
//! 1. The flipped triangles, grown by `rings` rings of vertices, make the region; its vertices move
//!    (the markers stay), the vertices around it stay.
//! 2. Each moving vertex is put on the target (its closest point) and may slide in the target's
//!    tangent plane there: two unknowns, `p + e1 u + e2 v`. Each triangle of the region is measured in
//!    the plane across the mean of its corners' target normals, so its 2x2 Jacobian against its rest
//!    shape has `det J < 0` exactly when it lies turned against the target there.
//! 3. Those Jacobians are untangled by the foldover-free energy of Garanzha et al. 2021
//!    (`foldover_free`), whose minimizers have every `det J > 0` where one exists; the rest shapes are
//!    the source triangles scaled by the area the body map gave the region's unfolded triangles
//!    (spread into the folded ones), so the region keeps its share of the target.
//! 4. The slid vertices are carried back onto the target (closest point), the frames are taken again
//!    there, and the round repeats while the report's count of flipped triangles in the region falls.
//!    The best round is kept, and nothing is kept where the report would count more flipped triangles
//!    than before.
//!
//! ## What it did (20 Dec 2026; off by default)
//! Measured on the 35 zoo cases (`tests/it/zoo_transfer.rs`'s, written by `examples/zoo.rs` and run by
//! `examples/run_job`, shirt from the demo human, native, this 2-core container shared with another
//! session's builds), the default options against `surface_untangle_rings: 2`:
//! - `flipped_under_garments` within 1%: 4 -> 19 of 35 (median 2.00 -> 0.93%, worst 5.33% both); the
//!   whole body's flipped share median 5.96 -> 5.51%; `distance_mean` lower on every case.
//! - `garment_turned` within 1%: 15 -> 11 (median 1.18 -> 1.11%, worst 4.32 -> 3.93%); openings within
//!   1.5: 28 -> 22 (worst 3.25 -> 2.69); the correspondence's median time 5.7 -> 9.2 s.
//! - Presets: the fox's sleeve opening 1.12 -> 5.07 (its shirt turned 2.8 -> 1.4%, its folds under the
//!   shirt 0.80 -> 0.93%); the trousers on the cow 0.49 -> 0.36% folded under them; the correspondence
//!   about twice as long (shirt to cow 1.7 -> 3.4 s).
//!
//! Why the openings suffer: the folds it removes under the shirt need slides of more than ten mean
//! edges. With `surface_untangle_max_slide` 4 (or 10) the fox's sleeve stays at 1.12, and with it the
//! zoo's folds under the shirt come back (5 of 35 within 1%, median 1.86%). A fold there is material
//! in excess (a human's shoulder and armpit onto a leg's top): unfolding it spreads that material over
//! the target, and the openings near it move with the map. Other settings tried, each on the whole
//! zoo: without the anchor and with `eps` from the smallest determinant, 3 rings: 10 within 1%,
//! openings 22; 6 rings: regions of 1,000-1,800 vertices that came out worse and were not kept; anchor
//! 1: 15 within 1%, openings 25; rest shapes from the body map's own unfolded triangles (where within 4
//! times the scaled source's area and aspect): 18 and 23. Next: hold the garment's openings in place
//! while the material spreads (loops on the legs' tops as constraints of the untangling), so that the
//! unfolding does not carry them.

use glam::{DMat2, DVec2, DVec3};

use super::foldover_free::{self, Objective};
use crate::bvh::Bvh;
use crate::mesh::{triangle_area, Mesh};
use crate::topology::Topology;

/// How far the pass goes.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceUntangleOptions {
    /// Rings of vertices around the flipped triangles that move with them.
    pub rings: usize,
    /// Most rounds per part (a round: tangent frames, minimize, back onto the surface). Default 4.
    pub rounds: usize,
    /// Most L-BFGS steps per round. Default 1000.
    pub iterations_per_round: usize,
    /// Weight of the term that holds each moving vertex where the pass found it: a slide by one mean
    /// rest edge costs this share of a mean triangle's least energy. Default 0.1 (1 kept fewer zoo
    /// cases' folds under the shirt within 1%: 15 of 35 against 19).
    pub anchor: f64,
    /// A round that slides any vertex farther than this many mean rest edges is not kept; infinite
    /// by default (see the module's note for what a bound does).
    pub max_slide_edges: f64,
}

impl Default for SurfaceUntangleOptions {
    fn default() -> Self {
        Self { rings: 2, rounds: 4, iterations_per_round: 1000, anchor: 0.1, max_slide_edges: f64::INFINITY }
    }
}

/// The quantile of the starting determinants that sets the first `eps` (`foldover_free::minimize_from`):
/// the smallest one is a single triangle far out of shape on a human's hand crushed onto a hoof
/// (`det J` = -36 on the zoo's dog), whose `eps` made the first minimization shrink the whole part.
const EPS_QUANTILE: f64 = 0.02;

/// What the pass did (in the report's solver section).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct SurfaceUntangling {
    /// Vertices that could move (the region less the markers).
    pub free_vertices: usize,
    /// Triangles flipped (the report's measure) before and after the pass, over the whole body.
    pub flipped_before: usize,
    pub flipped_after: usize,
    /// Rounds run, and energy-and-gradient evaluations over all of them.
    pub rounds: usize,
    pub evaluations: usize,
}

/// A surface to untangle on: its mesh, the mesh's BVH and unit vertex normals.
#[derive(Clone, Copy)]
pub struct Surface<'a> {
    pub mesh: &'a Mesh,
    pub bvh: &'a Bvh,
    /// #V of the mesh, unit length.
    pub vertex_normals: &'a [DVec3],
}

impl Surface<'_> {
    /// The closest point of the surface to `p` and the surface's (interpolated, unit) normal there.
    pub fn at(&self, p: DVec3) -> Option<(DVec3, DVec3)> {
        let hit = self.bvh.closest_point(p)?;
        let corners = self.mesh.triangles[hit.point.face as usize];
        let normal: DVec3 = (0..3).map(|k| hit.point.barycentric[k] * self.vertex_normals[corners[k] as usize]).sum();
        Some((hit.position, normal.normalize_or_zero()))
    }
}

/// The target surface, as the pass measures it.
pub struct Target<'a> {
    pub surface: Surface<'a>,
    /// Triangle `f` of the deformed body counts as flipped in the report (turned or collapsed).
    pub flipped: &'a dyn Fn(&[DVec3], usize) -> bool,
}

/// Untangles `positions` (the deformed body in the target's frame, triangles `triangles` with rest
/// corners `rest`) on the target's surface: see the module's note. `fixed` vertices never move.
pub fn untangle_on_surface(
    positions: &mut [DVec3],
    rest: &[DVec3],
    triangles: &[[u32; 3]],
    topology: &Topology,
    fixed: &[bool],
    target: &Target,
    options: &SurfaceUntangleOptions,
) -> SurfaceUntangling {
    let flipped: Vec<bool> = (0..triangles.len()).map(|f| (target.flipped)(positions, f)).collect();
    let flipped_before = flipped.iter().filter(|&&f| f).count();
    let mut report = SurfaceUntangling { flipped_before, flipped_after: flipped_before, ..Default::default() };
    if flipped_before == 0 || options.rounds == 0 {
        return report;
    }

    // The region: the flipped triangles' corners and `rings` rings around them.
    let n = positions.len();
    let mut in_region = vec![false; n];
    let mut front: Vec<u32> = Vec::new();
    for (f, t) in triangles.iter().enumerate() {
        if flipped[f] {
            for &v in t {
                if !in_region[v as usize] {
                    in_region[v as usize] = true;
                    front.push(v);
                }
            }
        }
    }
    for _ in 0..options.rings {
        let mut next = Vec::new();
        for &v in &front {
            for &w in topology.one_ring(v) {
                if !in_region[w as usize] {
                    in_region[w as usize] = true;
                    next.push(w);
                }
            }
        }
        front = next;
    }
    // Rest shapes of every triangle touching the region; then each connected part of the region
    // solved on its own, kept or not on its own.
    let touching: Vec<usize> = (0..triangles.len()).filter(|&f| triangles[f].iter().any(|&v| in_region[v as usize])).collect();
    let shapes = rest_shapes(positions, rest, triangles, topology, &touching, &flipped, &in_region);
    let shape_of: std::collections::HashMap<usize, &Shape> = touching.iter().copied().zip(shapes.iter()).collect();
    let vertex_faces = super::fold_relaxation::faces_around_vertices(n, triangles);
    let mut seen = vec![false; n];
    for seed in 0..n {
        if !in_region[seed] || seen[seed] {
            continue;
        }
        let mut part = vec![seed as u32];
        seen[seed] = true;
        let mut k = 0;
        while k < part.len() {
            for &w in topology.one_ring(part[k]) {
                if in_region[w as usize] && !seen[w as usize] {
                    seen[w as usize] = true;
                    part.push(w);
                }
            }
            k += 1;
        }
        let free: Vec<u32> = part.into_iter().filter(|&v| !fixed[v as usize]).collect();
        untangle_part(positions, triangles, &vertex_faces, &free, &shape_of, target, options, &mut report);
    }
    report.flipped_after = (0..triangles.len()).filter(|&f| (target.flipped)(positions, f)).count();
    report
}

/// One connected part of the region: its `free` vertices slid on the target, round after round; the
/// best round kept where it counts fewer flipped triangles than the start.
#[allow(clippy::too_many_arguments)]
fn untangle_part(
    positions: &mut [DVec3],
    triangles: &[[u32; 3]],
    vertex_faces: &[Vec<u32>],
    free: &[u32],
    shape_of: &std::collections::HashMap<usize, &Shape>,
    target: &Target,
    options: &SurfaceUntangleOptions,
    report: &mut SurfaceUntangling,
) {
    if free.is_empty() {
        return;
    }
    let slot: std::collections::HashMap<u32, usize> = free.iter().enumerate().map(|(k, &v)| (v, k)).collect();
    let mut active: Vec<usize> = free.iter().flat_map(|&v| vertex_faces[v as usize].iter().map(|&f| f as usize)).collect();
    active.sort_unstable();
    active.dedup();
    let shapes: Vec<&Shape> = active.iter().map(|f| shape_of[f]).collect();
    report.free_vertices += free.len();
    let count_flipped = |p: &[DVec3]| active.iter().filter(|&&f| (target.flipped)(p, f)).count();
    let start: Vec<DVec3> = free.iter().map(|&v| positions[v as usize]).collect();
    let before = count_flipped(positions);
    // The anchor term: a vertex slid by the part's mean rest edge costs `options.anchor` of a mean
    // triangle's least energy (2 per unit area, at the rest shape).
    let mean_area = shapes.iter().map(|s| s.weight).sum::<f64>() / shapes.len() as f64;
    // (an equilateral triangle of area `a` has edges of `sqrt(4 a / sqrt 3)`)
    let mean_edge_squared = 4.0 * mean_area / 3f64.sqrt();
    let anchor_weight = options.anchor * 2.0 * mean_area / mean_edge_squared;
    let max_slide = options.max_slide_edges * mean_edge_squared.sqrt();
    let mut best = (before, start.clone());
    let mut stale = 0;
    for _ in 0..options.rounds {
        report.rounds += 1;
        // Every corner's target normal; the moving ones put on the target first.
        let mut normal_at = std::collections::HashMap::with_capacity(active.len());
        for &f in &active {
            for v in triangles[f] {
                normal_at.entry(v).or_insert_with(|| match target.surface.at(positions[v as usize]) {
                    Some((p, normal)) => {
                        if slot.contains_key(&v) {
                            positions[v as usize] = p;
                        }
                        normal
                    }
                    None => DVec3::ZERO,
                });
            }
        }
        let bases: Vec<(DVec3, DVec3)> = free.iter().map(|v| tangent_basis(normal_at[v])).collect();
        let mut problem = SurfaceProblem::new(positions, triangles, &active, &shapes, &slot, &bases, &normal_at);
        problem.anchors = free.iter().enumerate().map(|(k, &v)| (bases[k].0, bases[k].1, positions[v as usize] - start[k])).collect();
        problem.anchor_weight = anchor_weight;
        let mut x = vec![DVec2::ZERO; free.len()];
        let evaluations = problem.untangle(&mut x, options.iterations_per_round);
        report.evaluations += evaluations;
        for (k, &v) in free.iter().enumerate() {
            let (e1, e2) = bases[k];
            let slid = positions[v as usize] + e1 * x[k].x + e2 * x[k].y;
            positions[v as usize] = target.surface.at(slid).map_or(slid, |(p, _)| p);
        }
        let now = count_flipped(positions);
        // A round that carried a vertex farther than `options.max_slide_edges` mean edges from where the pass found
        // it has moved the body map, not unfolded it (on the fox an armpit slid a quarter of the body
        // and took the sleeve's opening with it): not kept.
        let slid_far = free.iter().enumerate().any(|(k, &v)| positions[v as usize].distance_squared(start[k]) > max_slide * max_slide);
        if now < best.0 && !slid_far {
            best = (now, free.iter().map(|&v| positions[v as usize]).collect());
            stale = 0;
        } else {
            stale += 1;
        }
        if now == 0 || stale == 2 {
            break;
        }
    }
    // The best round, or the start where no round counted fewer flipped triangles.
    let keep = if best.0 < before { &best.1 } else { &start };
    for (k, &v) in free.iter().enumerate() {
        positions[v as usize] = keep[k];
    }
}

/// An orthonormal pair spanning the plane across `normal` (any pair where `normal` is zero).
fn tangent_basis(normal: DVec3) -> (DVec3, DVec3) {
    let n = if normal.length_squared() > 0.0 { normal.normalize() } else { DVec3::Z };
    n.any_orthonormal_pair()
}

/// The rest shape of each `active` triangle: the source triangle in its own plane, scaled by the area
/// ratio the body map gave the region around it. Per vertex, the mean log area ratio of its unflipped
/// triangles; a vertex with none (inside a fold) takes its neighbours' mean, spread ring by ring;
/// then smoothed over the region, so that a fold's crushed rim does not shrink its rest shapes.
fn rest_shapes(positions: &[DVec3], rest: &[DVec3], triangles: &[[u32; 3]], topology: &Topology, active: &[usize], flipped: &[bool], in_region: &[bool]) -> Vec<Shape> {
    let n = positions.len();
    let mut sum = vec![0.0; n];
    let mut weight = vec![0.0; n];
    let mut area_total = (0.0, 0.0);
    for (f, t) in triangles.iter().enumerate() {
        let (now, was) = (triangle_area(t.map(|v| positions[v as usize])), triangle_area(t.map(|v| rest[v as usize])));
        area_total.0 += now;
        area_total.1 += was;
        if flipped[f] || !(now > 0.0 && was > 0.0) {
            continue;
        }
        for &v in t {
            sum[v as usize] += (now / was).ln() * was;
            weight[v as usize] += was;
        }
    }
    let mut log_ratio: Vec<Option<f64>> = (0..n).map(|v| (weight[v] > 0.0).then(|| sum[v] / weight[v])).collect();
    let global = (area_total.0 / area_total.1.max(f64::MIN_POSITIVE)).max(f64::MIN_POSITIVE).ln();
    // spread into the folds
    loop {
        let missing: Vec<(usize, f64)> = (0..n)
            .filter(|&v| in_region[v] && log_ratio[v].is_none())
            .filter_map(|v| {
                let known: Vec<f64> = topology.one_ring(v as u32).iter().filter_map(|&w| log_ratio[w as usize]).collect();
                (!known.is_empty()).then(|| (v, known.iter().sum::<f64>() / known.len() as f64))
            })
            .collect();
        if missing.is_empty() {
            break;
        }
        for (v, value) in missing {
            log_ratio[v] = Some(value);
        }
    }
    let mut smooth: Vec<f64> = log_ratio.iter().map(|r| r.unwrap_or(global)).collect();
    for _ in 0..10 {
        let next: Vec<f64> = (0..n)
            .map(|v| {
                if !in_region[v] {
                    return smooth[v];
                }
                let ring = topology.one_ring(v as u32);
                (smooth[v] + ring.iter().map(|&w| smooth[w as usize]).sum::<f64>()) / (1 + ring.len()) as f64
            })
            .collect();
        smooth = next;
    }
    active
        .iter()
        .map(|&f| {
            let t = triangles[f];
            let scale = (t.iter().map(|&v| smooth[v as usize]).sum::<f64>() / 6.0).exp(); // sqrt of the mean ratio
            let [_, b, c] = crate::mesh::triangle_in_plane(t.map(|v| rest[v as usize]));
            let reference = DMat2::from_cols(b, c) * scale;
            Shape { inverse: reference.inverse(), weight: 0.5 * reference.determinant().abs() }
        })
        .collect()
}

struct Shape {
    /// Inverse of the scaled rest edge matrix: `J = X * inverse`.
    inverse: DMat2,
    /// Its area.
    weight: f64,
}

/// A corner of a triangle in its plane: fixed, or a moving vertex's unknown `d` (its slide in its
/// own tangent plane) seen through `map` (`q = at + map * d`).
#[derive(Clone, Copy)]
enum Corner {
    Fixed(DVec2),
    Free { slot: usize, at: DVec2, map: DMat2 },
}

struct SurfaceProblem<'a> {
    corners: Vec<[Corner; 3]>,
    shapes: &'a [&'a Shape],
    /// Per moving vertex: its tangent basis, its offset from where the pass found it (`p - s`), and
    /// the weight of the term that keeps it near there.
    anchors: Vec<(DVec3, DVec3, DVec3)>,
    anchor_weight: f64,
}

impl<'a> SurfaceProblem<'a> {
    fn new(
        positions: &[DVec3],
        triangles: &[[u32; 3]],
        active: &[usize],
        shapes: &'a [&'a Shape],
        slot: &std::collections::HashMap<u32, usize>,
        bases: &[(DVec3, DVec3)],
        normal_at: &std::collections::HashMap<u32, DVec3>,
    ) -> Self {
        let corners = active
            .iter()
            .map(|&f| {
                let t = triangles[f];
                let (u, v) = tangent_basis(t.iter().map(|c| normal_at[c]).sum());
                t.map(|c| {
                    let p = positions[c as usize];
                    let at = DVec2::new(p.dot(u), p.dot(v));
                    match slot.get(&c).copied() {
                        None => Corner::Fixed(at),
                        Some(s) => {
                            let (e1, e2) = bases[s];
                            Corner::Free { slot: s, at, map: DMat2::from_cols(DVec2::new(u.dot(e1), v.dot(e1)), DVec2::new(u.dot(e2), v.dot(e2))) }
                        }
                    }
                })
            })
            .collect();
        Self { corners, shapes, anchors: Vec::new(), anchor_weight: 0.0 }
    }

    fn jacobian(&self, t: usize, x: &[DVec2]) -> DMat2 {
        let [a, b, c] = self.corners[t].map(|corner| match corner {
            Corner::Fixed(p) => p,
            Corner::Free { slot, at, map } => at + map * x[slot],
        });
        DMat2::from_cols(b - a, c - a) * self.shapes[t].inverse
    }

    /// Returns the gradient evaluations it took.
    fn untangle(&self, x: &mut [DVec2], iterations: usize) -> usize {
        let counted = std::cell::Cell::new(0);
        let counting = Counting { problem: self, evaluations: &counted };
        let mut dets: Vec<f64> = (0..self.corners.len()).map(|t| self.jacobian(t, x).determinant()).collect();
        dets.sort_by(f64::total_cmp);
        let d0 = dets[((dets.len() as f64 * EPS_QUANTILE) as usize).min(dets.len() - 1)];
        foldover_free::minimize_from(&counting, x, iterations, d0);
        counted.get()
    }
}

/// The problem with its gradient evaluations counted (the report's iterations).
struct Counting<'a, 'b> {
    problem: &'a SurfaceProblem<'b>,
    evaluations: &'a std::cell::Cell<usize>,
}

impl Objective for Counting<'_, '_> {
    fn min_det(&self, x: &[DVec2]) -> f64 {
        (0..self.problem.corners.len()).map(|t| self.problem.jacobian(t, x).determinant()).fold(f64::INFINITY, f64::min)
    }

    fn energy(&self, x: &[DVec2], eps: f64, mut gradient: Option<&mut [DVec2]>) -> f64 {
        let problem = self.problem;
        if let Some(g) = gradient.as_deref_mut() {
            g.fill(DVec2::ZERO);
            self.evaluations.set(self.evaluations.get() + 1);
        }
        let mut total = 0.0;
        for (k, &(e1, e2, offset)) in problem.anchors.iter().enumerate() {
            let delta = offset + e1 * x[k].x + e2 * x[k].y;
            total += problem.anchor_weight * delta.length_squared();
            if let Some(g) = gradient.as_deref_mut() {
                g[k] += DVec2::new(e1.dot(delta), e2.dot(delta)) * (2.0 * problem.anchor_weight);
            }
        }
        for t in 0..problem.corners.len() {
            let w = problem.shapes[t].weight;
            let (f, dj) = foldover_free::triangle_energy(problem.jacobian(t, x), eps);
            total += w * f;
            if let Some(g) = gradient.as_deref_mut() {
                let dq = dj * problem.shapes[t].inverse.transpose() * w;
                for (k, push) in [(0, -(dq.x_axis + dq.y_axis)), (1, dq.x_axis), (2, dq.y_axis)] {
                    if let Corner::Free { slot, map, .. } = problem.corners[t][k] {
                        g[slot] += map.transpose() * push;
                    }
                }
            }
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square grid folded over itself on a plane (the middle columns mirrored across the middle, so
    /// that the triangles there lie turned over): the pass unfolds it onto the plane, with the corner
    /// markers where they were.
    #[test]
    fn unfolds_a_fold_on_a_plane() {
        let size = 10;
        let index = |i: usize, j: usize| (i * (size + 1) + j) as u32;
        let rest: Vec<DVec3> = (0..=size).flat_map(|i| (0..=size).map(move |j| DVec3::new(j as f64, i as f64, 0.0))).collect();
        let mut triangles = Vec::new();
        for i in 0..size {
            for j in 0..size {
                triangles.push([index(i, j), index(i, j + 1), index(i + 1, j + 1)]);
                triangles.push([index(i, j), index(i + 1, j + 1), index(i + 1, j)]);
            }
        }
        let plane = crate::fitting::plain_mesh("plane", &rest.iter().map(|p| (*p - DVec3::new(5.0, 5.0, 0.0)) * 1.5 + DVec3::new(5.0, 5.0, 0.0)).collect::<Vec<_>>(), &triangles);
        let bvh = Bvh::new(&plane);
        let normals = plane.vertex_normals();
        let mut positions = rest.clone();
        for (v, p) in positions.iter_mut().enumerate() {
            let (i, j) = (v / (size + 1), v % (size + 1));
            if (4..=6).contains(&j) && (3..=7).contains(&i) {
                p.x = 10.0 - p.x + 0.4; // folded back across the middle
            }
        }
        let topology = Topology::new(&crate::fitting::plain_mesh("grid", &rest, &triangles));
        let mut fixed = vec![false; rest.len()];
        for v in [index(0, 0), index(0, size), index(size, 0), index(size, size)] {
            fixed[v as usize] = true;
        }
        let flipped = |p: &[DVec3], f: usize| {
            let [a, b, c] = triangles[f].map(|v| p[v as usize]);
            let n = (b - a).cross(c - a);
            n.z <= 0.01 * 2.0 * 0.5
        };
        let target = Target { surface: Surface { mesh: &plane, bvh: &bvh, vertex_normals: &normals }, flipped: &flipped };
        let before = positions.clone();
        let report = untangle_on_surface(&mut positions, &rest, &triangles, &topology, &fixed, &target, &SurfaceUntangleOptions::default());
        assert!(report.flipped_before > 0, "{report:?}");
        assert_eq!(report.flipped_after, 0, "{report:?}");
        for (v, p) in positions.iter().enumerate() {
            assert!(p.z.abs() < 1e-9, "vertex {v} left the plane: {p}");
            if fixed[v] {
                assert_eq!(*p, before[v]);
            }
        }
    }

    /// The problem's gradient is its derivative (central differences), corners in tilted planes.
    #[test]
    fn gradient_matches_differences() {
        let positions = vec![DVec3::ZERO, DVec3::new(1.0, 0.1, 0.0), DVec3::new(0.2, 1.0, 0.1), DVec3::new(1.1, 1.2, -0.1)];
        let rest = [DVec3::ZERO, DVec3::X, DVec3::new(0.3, 0.9, 0.0), DVec3::new(1.2, 1.1, 0.0)];
        let triangles = [[0u32, 1, 2], [1, 3, 2]];
        let slot: std::collections::HashMap<u32, usize> = [(1, 0), (2, 1)].into();
        let normals: std::collections::HashMap<u32, DVec3> =
            [(0, DVec3::Z), (1, DVec3::new(0.1, 0.0, 1.0).normalize()), (2, DVec3::new(0.0, -0.2, 1.0).normalize()), (3, DVec3::new(0.1, 0.1, 1.0).normalize())].into();
        let bases = vec![tangent_basis(normals[&1]), tangent_basis(normals[&2])];
        let shapes: Vec<Shape> = triangles
            .iter()
            .map(|t| {
                let [_, b, c] = crate::mesh::triangle_in_plane(t.map(|v| rest[v as usize]));
                let m = DMat2::from_cols(b, c);
                Shape { inverse: m.inverse(), weight: 0.5 * m.determinant().abs() }
            })
            .collect();
        let shapes: Vec<&Shape> = shapes.iter().collect();
        let problem = SurfaceProblem::new(&positions, &triangles, &[0, 1], &shapes, &slot, &bases, &normals);
        let evaluations = std::cell::Cell::new(0);
        let counting = Counting { problem: &problem, evaluations: &evaluations };
        let x = vec![DVec2::new(0.1, -0.3), DVec2::new(-0.2, 0.4)];
        for eps in [1e-3, 0.3] {
            let mut g = vec![DVec2::ZERO; 2];
            counting.energy(&x, eps, Some(&mut g));
            let h = 1e-6;
            for k in 0..2 {
                for axis in 0..2 {
                    let (mut plus, mut minus) = (x.clone(), x.clone());
                    plus[k][axis] += h;
                    minus[k][axis] -= h;
                    let numeric = (counting.energy(&plus, eps, None) - counting.energy(&minus, eps, None)) / (2.0 * h);
                    assert!((numeric - g[k][axis]).abs() <= 1e-5 * numeric.abs().max(1.0), "eps {eps} vertex {k} axis {axis}: {numeric} vs {}", g[k][axis]);
                }
            }
        }
    }
}
