//! Crease repair: the last refinement of the correspondence, at the scale of a crease.
//!
//! The relaxation and the untangling before it (`fold_relaxation`) move one vertex at a time and only
//! where the triangles around it come out less folded. A crease whose fold spans several rings (a
//! human's armpit closing as the arm becomes a front leg, a collar bunched where a long neck starts)
//! cannot be undone that way: no single vertex's move unfolds it, every one makes some neighbour worse.
//! This pass takes each crease as a whole:
//!
//! 1. The triangles that the report counts as flipped (SPEC section 5: turned from the target's normal
//!    at their closest point, or collapsed) are grown by a few rings into patches; a patch's vertices
//!    on its rim, on the mesh's boundary and the markers stay where they are.
//! 2. The target under a patch is flattened into a chart: the target faces under the patch's vertices
//!    and a margin of 2 rings around them, by Tutte's embedding (its rim on a circle by arc length,
//!    every inner vertex at the mean of its neighbours), one-to-one for any disk however curved. A
//!    region with holes (the ring of faces around a leg's top) is made a disk by closing every rim but
//!    the longest with a fan; nothing is lifted into a fan.
//! 3. In the chart the patch's free vertices are solved for a map without folds by the untangling energy
//!    of Garanzha et al. 2021 ("Foldover-free maps in 50 lines of code"): per triangle, against its rest
//!    shape scaled to the area its rim encloses,
//!    `(1 - theta) |J|^2 / chi(det J, eps) + theta (det J^2 + 1) / chi(det J, eps)` with `chi(d, eps) = (d + sqrt(eps^2 + d^2)) / 2`, minimized by L-BFGS while
//!    `eps` is lowered by the paper's rule. The energy is finite for any `eps > 0` (a folded start is
//!    allowed, unlike a barrier's), and as `eps` falls its minimizers have every `det J > 0` wherever the
//!    rim admits such a map at all.
//! 4. The free vertices are lifted back onto the target through the chart (the target face under each
//!    one, found in the chart) and the patch is kept only where its triangles come out less folded by
//!    the report's own measure, by a margin far above round-off.
//!
//! A patch whose target region is no disk with holes, whose rim crosses itself in the chart (no map
//! without folds has that rim), or that would not come out better, is left as it was: the pass never
//! makes a patch count more flipped triangles.
//!
//! ## What it did on the zoo (20 Dec 2026; off by default)
//! Measured on the 35 zoo cases of `tests/it/zoo_transfer.rs` (shirt, native `examples/run_job`, this
//! 2-core container), default options against `crease_repair_rings: [2, 4]`:
//! - `flipped_under_garments` within 1%: 4 of 35 both ways; worst 5.33% -> 5.19% (horse grazing), better
//!   on 9 cases (dog crouching 2.40 -> 1.86%, cat crouching 2.13 -> 1.86%), worse on 1 (dachshund
//!   sitting 1.46 -> 1.60%: a patch counts fewer flipped but more of them under the shirt).
//! - `garment_turned` within 1%: 15 of 35 both ways (dog sitting 2.03 -> 2.42%, horse grazing 3.53 ->
//!   3.21%); hems within 1.5: 28 -> 27 (pig walking 1.10 -> 1.70).
//! - The correspondence took about twice as long (median over the zoo 1.5 -> 3.3 s; the machine was
//!   shared, so only the ratio means anything): most patches are solved and then not kept.
//!
//! Why so little: of a case's 30-40 patches, about 3 were kept. The creases under the garments (an
//! armpit closing as the arm becomes a front leg) are rings around the leg's top, 300-900 triangles,
//! where the patch's own rim already folds over the target: no map without folds has that rim, and
//! growing the patch (4 rings) grows the folded rim with it. Before the Tutte chart a plane across the
//! mean normal was tried: on the horse grazing 24 of its 36 patches had target normals more than 70
//! degrees apart (no height field), and it kept 1 patch there, 1 on the giraffe grazing. What this
//! suggests next: a repair that may move the rim too (the whole ring solved on an annulus chart of the leg's top, with
//! the rest of the body as soft rather than fixed boundary), or folds prevented during the schedule
//! (a barrier on orientation in the closest-point solves) rather than repaired after it. A cheap form
//! of the latter was tried and dropped: lowering the closest-point pull on folded parts after each
//! solve of the schedule (each vertex's weight times `1 - 0.9 f`, `f` the foldedness around it) left
//! fewer zoo cases within the bounds (`flipped_under_garments` within 1%: 4 -> 2 of 35,
//! `garment_turned` within 1%: 15 -> 8).

use glam::{DMat2, DVec2, DVec3};

use crate::bvh::Bvh;
use crate::mesh::Mesh;
use crate::topology::Topology;

use super::foldover_free;

/// How far the repair goes.
#[derive(Debug, Clone, PartialEq)]
pub struct CreaseRepairOptions {
    /// The patch sizes tried, in rings of triangles around the flipped ones; each pass works on what
    /// the one before left flipped. Default [2, 4] (the correspondence's own default turns the pass
    /// off: see the note above).
    pub rings: Vec<usize>,
    /// Rings of target faces around those under the patch that its chart takes in (more, up to 3, where
    /// that is not a disk). Default 2.
    pub chart_margin: usize,
    /// L-BFGS iterations over all `eps` steps of one patch. Default 2000.
    pub max_iterations: usize,
}

impl Default for CreaseRepairOptions {
    fn default() -> Self {
        Self { rings: vec![2, 4], chart_margin: 2, max_iterations: 2000 }
    }
}

/// What the repair did.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct CreaseRepair {
    /// Patches looked at (over all passes).
    pub patches: usize,
    /// Patches kept: unfolded in the chart and less folded on the target.
    pub repaired: usize,
    /// Patches whose target is not a height field over the chart.
    pub no_chart: usize,
    /// Patches not kept whose rim admits no map without folds in the chart (within the iterations).
    pub not_untangled: usize,
    /// Patches not kept although unfolded in the chart: no fewer flipped on the target.
    pub not_better: usize,
    /// Vertices moved by the kept patches.
    pub moved_vertices: usize,
}

/// How many fewer triangles (summed `flip_degree`) must count as flipped in a patch for it to be kept:
/// half a triangle, far above what round-off changes, so that the target's frame cannot tip a decision.
const DECISION_MARGIN: f64 = 0.5;

/// What the repair measures on the deformed body and the target.
pub struct Surface<'a> {
    pub target: &'a Mesh,
    pub target_bvh: &'a Bvh,
    /// #F of the target, unit length.
    pub target_normals: &'a [DVec3],
    /// Triangle `f` of the deformed body counts as flipped in the report (turned or collapsed).
    pub flipped: &'a dyn Fn(&[DVec3], usize) -> bool,
    /// How nearly triangle `f` counts as flipped, in [0, 1], continuous in the positions: summed over
    /// triangles, the count of `flipped` ones within a few percent of the thresholds.
    pub flip_degree: &'a dyn Fn(&[DVec3], usize) -> f64,
}

/// Repairs the creases of `positions` (the deformed body, triangles `triangles` with rest corners
/// `rest`): see the module's note. `fixed` vertices never move.
pub fn repair_creases(
    positions: &mut [DVec3],
    rest: &[DVec3],
    triangles: &[[u32; 3]],
    topology: &Topology,
    fixed: &[bool],
    surface: &Surface,
    options: &CreaseRepairOptions,
) -> CreaseRepair {
    let n = positions.len();
    let mut report = CreaseRepair::default();
    if options.rings.is_empty() {
        return report;
    }
    let vertex_faces = super::fold_relaxation::faces_around_vertices(n, triangles);
    let adjacency = TargetAdjacency { vertex_faces: super::fold_relaxation::faces_around_vertices(surface.target.vertex_count(), &surface.target.triangles) };
    let mut pinned = fixed.to_vec();
    for boundary in &topology.boundary_loops {
        for &v in boundary {
            pinned[v as usize] = true;
        }
    }
    for &rings in &options.rings {
        let flipped: Vec<usize> = (0..triangles.len()).filter(|&f| (surface.flipped)(positions, f)).collect();
        if flipped.is_empty() {
            break;
        }
        for patch in patches(&flipped, rings, triangles, &vertex_faces) {
            report.patches += 1;
            match repair_patch(positions, rest, triangles, &vertex_faces, &pinned, &patch, surface, &adjacency, options) {
                Outcome::Repaired(moved) => {
                    report.repaired += 1;
                    report.moved_vertices += moved;
                }
                Outcome::NoChart => report.no_chart += 1,
                Outcome::NotUntangled => report.not_untangled += 1,
                Outcome::NotBetter => report.not_better += 1,
            }
        }
    }
    report
}

enum Outcome {
    Repaired(usize),
    NoChart,
    NotUntangled,
    NotBetter,
}

/// The `flipped` triangles grown by `rings` rings (triangles sharing a corner), split into the sets
/// that share no corner, each sorted.
fn patches(flipped: &[usize], rings: usize, triangles: &[[u32; 3]], vertex_faces: &[Vec<u32>]) -> Vec<Vec<usize>> {
    let mut inside = vec![false; triangles.len()];
    let mut front: Vec<usize> = flipped.to_vec();
    for &f in flipped {
        inside[f] = true;
    }
    for _ in 0..rings {
        let mut next = Vec::new();
        for f in front {
            for &v in &triangles[f] {
                for &g in &vertex_faces[v as usize] {
                    if !inside[g as usize] {
                        inside[g as usize] = true;
                        next.push(g as usize);
                    }
                }
            }
        }
        front = next;
    }
    // components through shared corners, in order of their lowest triangle
    let mut component = vec![usize::MAX; triangles.len()];
    let mut out: Vec<Vec<usize>> = Vec::new();
    for start in 0..triangles.len() {
        if !inside[start] || component[start] != usize::MAX {
            continue;
        }
        let id = out.len();
        let mut members = vec![start];
        component[start] = id;
        let mut k = 0;
        while k < members.len() {
            let f = members[k];
            k += 1;
            for &v in &triangles[f] {
                for &g in &vertex_faces[v as usize] {
                    let g = g as usize;
                    if inside[g] && component[g] == usize::MAX {
                        component[g] = id;
                        members.push(g);
                    }
                }
            }
        }
        members.sort_unstable();
        out.push(members);
    }
    out
}

/// The target's adjacency, built once for all patches.
struct TargetAdjacency {
    vertex_faces: Vec<Vec<u32>>,
}

/// A chart of the target under a patch: a region of target faces that is a topological disk, flattened
/// by Tutte's embedding (its rim on a circle by arc length, every inner vertex at the mean of its
/// neighbours), which is one-to-one for any disk, however curved: a crease in an armpit, a patch over a
/// shoulder's rounded top. Its orientation is the target's (a triangle facing the way the target does
/// has a positive area in the chart).
struct Chart {
    /// The region's faces, sorted.
    faces: Vec<u32>,
    /// Per target face: in the region.
    member: Vec<bool>,
    /// Per target vertex of the region: its chart point (others unused).
    flat: std::collections::HashMap<u32, DVec2>,
}

impl Chart {
    /// The chart of the disk of target faces around `seeds` (grown by `rings`, then ring by ring up to
    /// `max_rings` until it is a disk); `None` where none of these is a disk (a region around a leg, the
    /// whole closed target).
    fn around(surface: &Surface, adjacency: &TargetAdjacency, seeds: &[u32], rings: usize, max_rings: usize) -> Option<Chart> {
        let target = surface.target;
        let mut member = vec![false; target.triangle_count()];
        let mut faces: Vec<u32> = Vec::new();
        for &f in seeds {
            if !member[f as usize] {
                member[f as usize] = true;
                faces.push(f);
            }
        }
        let mut front = faces.clone();
        for ring in 0..=max_rings {
            if ring >= rings {
                if let Some(flat) = tutte(target, &faces) {
                    faces.sort_unstable();
                    return Some(Chart { faces, member, flat });
                }
            }
            let mut next = Vec::new();
            for f in front {
                for &v in &target.triangles[f as usize] {
                    for &g in &adjacency.vertex_faces[v as usize] {
                        if !member[g as usize] {
                            member[g as usize] = true;
                            next.push(g);
                            faces.push(g);
                        }
                    }
                }
            }
            if next.is_empty() {
                return None;
            }
            front = next;
        }
        None
    }

    fn corners(&self, surface: &Surface, f: u32) -> [DVec2; 3] {
        surface.target.triangles[f as usize].map(|v| self.flat[&v])
    }

    /// The chart point of the region's point closest to `p`.
    fn point(&self, surface: &Surface, p: DVec3) -> Option<DVec2> {
        let hit = surface.target_bvh.closest_point_filtered(p, f64::INFINITY, &|f| self.member[f as usize])?;
        let c = self.corners(surface, hit.point.face);
        Some(c[0] * hit.point.barycentric[0] + c[1] * hit.point.barycentric[1] + c[2] * hit.point.barycentric[2])
    }

    /// The target point at chart point `q`; `None` outside the chart.
    fn lift(&self, surface: &Surface, q: DVec2) -> Option<DVec3> {
        let target = surface.target;
        // the face holding `q`, else (round-off on the rim) the face nearest to holding it
        let mut best: Option<(f64, u32, [f64; 3])> = None;
        for &f in &self.faces {
            let [a, b, c] = self.corners(surface, f);
            let area = (b - a).perp_dot(c - a);
            if !(area > 0.0) {
                continue;
            }
            let l = [(c - b).perp_dot(q - b) / area, (a - c).perp_dot(q - c) / area, (b - a).perp_dot(q - a) / area];
            let worst = l.iter().copied().fold(f64::INFINITY, f64::min);
            if worst > -1e-9 && best.is_none_or(|(w, _, _)| worst > w) {
                best = Some((worst, f, l));
                if worst >= 0.0 {
                    break;
                }
            }
        }
        let (_, f, l) = best?;
        let t = target.triangles[f as usize].map(|v| target.positions[v as usize]);
        Some(t[0] * l[0] + t[1] * l[1] + t[2] * l[2])
    }
}

/// Tutte's embedding of `faces` of `mesh` where they form a disk, or a disk with holes, each hole then
/// closed by a fan (every edge on at most two faces, each rim through its vertices once); `None`
/// otherwise. The chart points of the holes' fan centres are kept too (nothing maps to them).
fn tutte(mesh: &Mesh, faces: &[u32]) -> Option<std::collections::HashMap<u32, DVec2>> {
    use std::collections::HashMap;
    let mut directed: HashMap<(u32, u32), u32> = HashMap::with_capacity(faces.len() * 3);
    for &f in faces {
        let t = mesh.triangles[f as usize];
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a == b || directed.insert((a, b), f).is_some() {
                return None;
            }
        }
    }
    let mut next: HashMap<u32, u32> = HashMap::new();
    let mut neighbours: HashMap<u32, Vec<u32>> = HashMap::new();
    let mut undirected = 0usize;
    for &(a, b) in directed.keys() {
        if !directed.contains_key(&(b, a)) && next.insert(a, b).is_some() {
            return None;
        }
        if a < b || !directed.contains_key(&(b, a)) {
            undirected += 1;
            neighbours.entry(a).or_default().push(b);
            neighbours.entry(b).or_default().push(a);
        }
    }
    let vertices = neighbours.len();
    // the rims: loops through the rim edges, each vertex on one rim edge out (no pinch)
    let mut rims: Vec<Vec<u32>> = Vec::new();
    let mut starts: Vec<u32> = next.keys().copied().collect();
    starts.sort_unstable();
    let mut seen: std::collections::HashSet<u32> = std::collections::HashSet::new();
    for start in starts {
        if !seen.insert(start) {
            continue;
        }
        let mut rim = vec![start];
        let mut v = *next.get(&start)?;
        while v != start {
            if !seen.insert(v) {
                return None;
            }
            rim.push(v);
            v = *next.get(&v)?;
        }
        rims.push(rim);
    }
    // a sphere with holes (Euler characteristic 2 less the rims): a disk where there is one rim, else a
    // disk once every rim but the longest is closed by a fan around a vertex of its own (a region around
    // a leg's top is a ring; the fan fills the leg's cross-section, where nothing is lifted to)
    if rims.is_empty() || vertices as i64 + faces.len() as i64 - undirected as i64 != 2 - rims.len() as i64 {
        return None;
    }
    let position = |v: u32| mesh.positions[v as usize];
    let loop_length = |rim: &[u32]| (0..rim.len()).map(|k| position(rim[k]).distance(position(rim[(k + 1) % rim.len()]))).sum::<f64>();
    let outer = (0..rims.len()).max_by(|&a, &b| loop_length(&rims[a]).total_cmp(&loop_length(&rims[b])))?;
    for (k, hole) in rims.iter().enumerate() {
        if k == outer {
            continue;
        }
        let centre = u32::MAX - k as u32;
        neighbours.insert(centre, hole.clone());
        for &v in hole {
            neighbours.get_mut(&v)?.push(centre);
        }
    }
    let rim = &rims[outer];
    let lengths: Vec<f64> = (0..rim.len()).map(|k| position(rim[k]).distance(position(rim[(k + 1) % rim.len()]))).collect();
    let total: f64 = lengths.iter().sum();
    if !(total > 0.0) {
        return None;
    }
    let mut flat: HashMap<u32, DVec2> = HashMap::with_capacity(vertices);
    let mut along = 0.0;
    for (k, &v) in rim.iter().enumerate() {
        let angle = std::f64::consts::TAU * along / total;
        flat.insert(v, DVec2::new(angle.cos(), angle.sin()));
        along += lengths[k];
    }
    // inner vertices: the uniform Laplacian, by conjugate gradients (symmetric positive definite once
    // the rim is fixed)
    let mut inner: Vec<u32> = neighbours.keys().copied().filter(|v| !flat.contains_key(v)).collect();
    inner.sort_unstable();
    let index: HashMap<u32, usize> = inner.iter().enumerate().map(|(k, &v)| (v, k)).collect();
    let m = inner.len();
    let rows: Vec<(f64, Vec<usize>, DVec2)> = inner
        .iter()
        .map(|v| {
            let ring = &neighbours[v];
            let fixed: DVec2 = ring.iter().filter_map(|u| flat.get(u)).sum();
            (ring.len() as f64, ring.iter().filter_map(|u| index.get(u).copied()).collect(), fixed)
        })
        .collect();
    let apply = |x: &[DVec2], out: &mut [DVec2]| {
        for (k, (degree, ring, _)) in rows.iter().enumerate() {
            out[k] = x[k] * *degree - ring.iter().map(|&j| x[j]).sum::<DVec2>();
        }
    };
    let b: Vec<DVec2> = rows.iter().map(|r| r.2).collect();
    let mut x = vec![DVec2::ZERO; m];
    let mut r = b.clone();
    let mut p = r.clone();
    let mut ap = vec![DVec2::ZERO; m];
    let dot = |a: &[DVec2], c: &[DVec2]| a.iter().zip(c).map(|(u, w)| u.dot(*w)).sum::<f64>();
    let norm_b = dot(&b, &b).sqrt();
    let mut rr = dot(&r, &r);
    for _ in 0..10 * m + 10 {
        if rr.sqrt() <= 1e-12 * norm_b.max(f64::MIN_POSITIVE) {
            break;
        }
        apply(&p, &mut ap);
        let alpha = rr / dot(&p, &ap);
        for k in 0..m {
            x[k] += p[k] * alpha;
            r[k] -= ap[k] * alpha;
        }
        let rr_new = dot(&r, &r);
        let beta = rr_new / rr;
        rr = rr_new;
        for k in 0..m {
            p[k] = r[k] + p[k] * beta;
        }
    }
    for (k, &v) in inner.iter().enumerate() {
        flat.insert(v, x[k]);
    }
    Some(flat)
}

#[allow(clippy::too_many_arguments)]
fn repair_patch(
    positions: &mut [DVec3],
    rest: &[DVec3],
    triangles: &[[u32; 3]],
    vertex_faces: &[Vec<u32>],
    pinned: &[bool],
    patch: &[usize],
    surface: &Surface,
    adjacency: &TargetAdjacency,
    options: &CreaseRepairOptions,
) -> Outcome {
    let in_patch = |f: u32| patch.binary_search(&(f as usize)).is_ok();
    let mut vertices: Vec<u32> = patch.iter().flat_map(|&f| triangles[f]).collect();
    vertices.sort_unstable();
    vertices.dedup();
    // Free: not pinned, and every triangle around it in the patch (the rim stays).
    let free: Vec<u32> = vertices.iter().copied().filter(|&v| !pinned[v as usize] && vertex_faces[v as usize].iter().all(|&f| in_patch(f))).collect();
    if free.is_empty() {
        return Outcome::NotUntangled;
    }

    // The chart: the target faces under the patch's vertices and a margin around them, flattened.
    let mut seeds: Vec<u32> = vertices.iter().filter_map(|&v| surface.target_bvh.closest_point(positions[v as usize]).map(|hit| hit.point.face)).collect();
    seeds.sort_unstable();
    seeds.dedup();
    let Some(chart) = Chart::around(surface, adjacency, &seeds, options.chart_margin, options.chart_margin + 3) else { return Outcome::NoChart };

    // Unknowns: the free vertices' chart coordinates; the rim's stay.
    let slot = |v: u32| free.binary_search(&v).ok();
    let mut flat: Vec<DVec2> = Vec::with_capacity(vertices.len());
    for &v in &vertices {
        match chart.point(surface, positions[v as usize]) {
            Some(q) => flat.push(q),
            None => return Outcome::NoChart,
        }
    }
    let flat_at = |v: u32| flat[vertices.binary_search(&v).expect("patch vertex")];
    let mut x: Vec<DVec2> = free.iter().map(|&v| flat_at(v)).collect();
    let corners: Vec<[Corner; 3]> = patch.iter().map(|&f| triangles[f].map(|v| slot(v).map_or(Corner::Rim(flat_at(v)), Corner::Free))).collect();

    // A map without folds exists only where the rim does not cross itself in the chart (the patch's own
    // rim folded over the target): such a patch is left as it is, without the solve.
    if rim_crosses(patch, triangles, &flat_at) {
        return Outcome::NotUntangled;
    }
    // Rest shapes scaled to the area the rim encloses (the sum of the signed areas in the chart, which
    // the free vertices do not change): a map that fills it evenly has det J = 1.
    let enclosed: f64 = corners.iter().map(|c| signed_area(c, &x)).sum();
    let rest_area: f64 = patch.iter().map(|&f| rest_triangle(rest, triangles[f]).determinant().abs() * 0.5).sum();
    if !(enclosed > 0.0 && rest_area > 0.0) {
        return Outcome::NotUntangled;
    }
    let scale = (enclosed / rest_area).sqrt();
    let shapes: Vec<Shape> = patch.iter().map(|&f| Shape::of(rest_triangle(rest, triangles[f]) * scale)).collect();
    let problem = Problem { corners: &corners, shapes: &shapes };
    // Where the rim admits no map without folds (or the iterations ran out), the map reached has fewer
    // folds than the start as a rule: it is lifted and judged like an untangled one.
    let untangled = problem.untangle(&mut x, options.max_iterations);

    // Lift onto the target through the chart, and keep only what the report counts as less flipped.
    let mut moved = positions.to_vec();
    for (k, &v) in free.iter().enumerate() {
        match chart.lift(surface, x[k]) {
            Some(p) => moved[v as usize] = p,
            None => return Outcome::NoChart,
        }
    }
    let before: f64 = patch.iter().map(|&f| (surface.flip_degree)(positions, f)).sum();
    let after: f64 = patch.iter().map(|&f| (surface.flip_degree)(&moved, f)).sum();
    if !(after < before - DECISION_MARGIN) {
        return if untangled { Outcome::NotBetter } else { Outcome::NotUntangled };
    }
    for &v in &free {
        positions[v as usize] = moved[v as usize];
    }
    Outcome::Repaired(free.len())
}

/// Whether two edges of the patch's rim (the edges of one patch triangle only) cross in the chart.
fn rim_crosses(patch: &[usize], triangles: &[[u32; 3]], flat_at: &dyn Fn(u32) -> DVec2) -> bool {
    let mut directed: std::collections::HashSet<(u32, u32)> = std::collections::HashSet::with_capacity(patch.len() * 3);
    for &f in patch {
        let t = triangles[f];
        for k in 0..3 {
            directed.insert((t[k], t[(k + 1) % 3]));
        }
    }
    let mut rim: Vec<(u32, u32)> = directed.iter().copied().filter(|&(a, b)| !directed.contains(&(b, a))).collect();
    rim.sort_unstable();
    let turn = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    for (i, &(a, b)) in rim.iter().enumerate() {
        for &(c, d) in &rim[i + 1..] {
            if a == c || a == d || b == c || b == d {
                continue;
            }
            let (pa, pb, pc, pd) = (flat_at(a), flat_at(b), flat_at(c), flat_at(d));
            if turn(pa, pb, pc) * turn(pa, pb, pd) < 0.0 && turn(pc, pd, pa) * turn(pc, pd, pb) < 0.0 {
                return true;
            }
        }
    }
    false
}

/// A triangle's rest shape in a frame of its own plane: columns are its edges from corner 0.
fn rest_triangle(rest: &[DVec3], t: [u32; 3]) -> DMat2 {
    let [_, b, c] = crate::mesh::triangle_in_plane(t.map(|v| rest[v as usize]));
    DMat2::from_cols(b, c)
}

/// A triangle corner of an untangling problem: an unknown, or a point that stays.
#[derive(Clone, Copy)]
pub(crate) enum Corner {
    Free(usize),
    Rim(DVec2),
}

fn at(corner: &Corner, x: &[DVec2]) -> DVec2 {
    match *corner {
        Corner::Free(k) => x[k],
        Corner::Rim(p) => p,
    }
}

fn signed_area(c: &[Corner; 3], x: &[DVec2]) -> f64 {
    let [a, b, d] = c.map(|c| at(&c, x));
    0.5 * (b - a).perp_dot(d - a)
}

/// A triangle's reference shape in an untangling problem.
pub(crate) struct Shape {
    /// Inverse of the scaled rest edge matrix: `J = X * inverse`.
    pub(crate) inverse: DMat2,
    /// Its area.
    pub(crate) weight: f64,
}

impl Shape {
    /// The shape of the triangle whose edges from corner 0 are `reference`'s columns.
    pub(crate) fn of(reference: DMat2) -> Shape {
        Shape { inverse: reference.inverse(), weight: 0.5 * reference.determinant().abs() }
    }
}

/// Garanzha et al. 2021's untangling problem over 2D unknowns (see the module's note).
pub(crate) struct Problem<'a> {
    pub(crate) corners: &'a [[Corner; 3]],
    pub(crate) shapes: &'a [Shape],
}

impl Problem<'_> {
    fn jacobian(&self, t: usize, x: &[DVec2]) -> DMat2 {
        let [a, b, c] = self.corners[t].map(|c| at(&c, x));
        DMat2::from_cols(b - a, c - a) * self.shapes[t].inverse
    }

    /// Garanzha et al. 2021's loop (`foldover_free::minimize`). Returns whether every triangle came
    /// out with `det J > 0`.
    pub(crate) fn untangle(&self, x: &mut [DVec2], max_iterations: usize) -> bool {
        foldover_free::minimize(self, x, max_iterations)
    }
}

impl foldover_free::Objective for Problem<'_> {
    fn min_det(&self, x: &[DVec2]) -> f64 {
        (0..self.corners.len()).map(|t| self.jacobian(t, x).determinant()).fold(f64::INFINITY, f64::min)
    }

    fn energy(&self, x: &[DVec2], eps: f64, mut gradient: Option<&mut [DVec2]>) -> f64 {
        if let Some(g) = gradient.as_deref_mut() {
            g.fill(DVec2::ZERO);
        }
        let mut total = 0.0;
        for t in 0..self.corners.len() {
            let w = self.shapes[t].weight;
            let (f, dj) = foldover_free::triangle_energy(self.jacobian(t, x), eps);
            total += w * f;
            if let Some(g) = gradient.as_deref_mut() {
                // J = X M: dE/dX = dE/dJ M^T; X's columns are corners 1 and 2 less corner 0.
                let dx = dj * self.shapes[t].inverse.transpose() * w;
                let corners = self.corners[t];
                for (k, push) in [(0, -(dx.x_axis + dx.y_axis)), (1, dx.x_axis), (2, dx.y_axis)] {
                    if let Corner::Free(s) = corners[k] {
                        g[s] += push;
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
    use crate::correspondence::foldover_free::Objective;

    /// A square grid's inner vertices scrambled so that triangles fold: the untangling energy must
    /// unfold them with the rim fixed.
    #[test]
    fn untangles_a_scrambled_grid() {
        let size = 6;
        let index = |i: usize, j: usize| i * (size + 1) + j;
        let mut rest = Vec::new();
        for i in 0..=size {
            for j in 0..=size {
                rest.push(DVec3::new(j as f64, i as f64, 0.0));
            }
        }
        let mut triangles = Vec::new();
        for i in 0..size {
            for j in 0..size {
                triangles.push([index(i, j) as u32, index(i, j + 1) as u32, index(i + 1, j + 1) as u32]);
                triangles.push([index(i, j) as u32, index(i + 1, j + 1) as u32, index(i + 1, j) as u32]);
            }
        }
        let inner = |v: usize| {
            let (i, j) = (v / (size + 1), v % (size + 1));
            i > 0 && i < size && j > 0 && j < size
        };
        let free: Vec<u32> = (0..rest.len()).filter(|&v| inner(v)).map(|v| v as u32).collect();
        // inner vertices pushed across each other: mirror them through the centre
        let centre = DVec2::new(size as f64 / 2.0, size as f64 / 2.0);
        let mut x: Vec<DVec2> = free.iter().map(|&v| centre * 2.0 - rest[v as usize].truncate() + DVec2::new(0.3, -0.2)).collect();
        let slot = |v: u32| free.binary_search(&v).ok();
        let corners: Vec<[Corner; 3]> = triangles.iter().map(|t| t.map(|v| slot(v).map_or(Corner::Rim(rest[v as usize].truncate()), Corner::Free))).collect();
        let shapes: Vec<Shape> = triangles.iter().map(|&t| Shape::of(rest_triangle(&rest, t))).collect();
        let problem = Problem { corners: &corners, shapes: &shapes };
        assert!(problem.min_det(&x) < 0.0, "the start is folded");
        assert!(problem.untangle(&mut x, 5000));
        assert!(problem.min_det(&x) > 0.0);
        // with the rim of a square and rest shapes of the square's own grid, the map is the identity
        for (k, &v) in free.iter().enumerate() {
            assert!(x[k].distance(rest[v as usize].truncate()) < 1e-3, "vertex {v} at {:?}", x[k]);
        }
    }

    /// The energy's gradient is its derivative (central differences).
    #[test]
    fn gradient_matches_differences() {
        let rest = vec![DVec3::ZERO, DVec3::X, DVec3::new(0.3, 0.9, 0.0), DVec3::new(1.2, 1.1, 0.0)];
        let corners = vec![[Corner::Rim(DVec2::ZERO), Corner::Free(0), Corner::Free(1)], [Corner::Free(0), Corner::Rim(DVec2::new(1.3, 1.0)), Corner::Free(1)]];
        let shapes: Vec<Shape> = [[0u32, 1, 2], [1, 3, 2]].iter().map(|&t| Shape::of(rest_triangle(&rest, t))).collect();
        let problem = Problem { corners: &corners, shapes: &shapes };
        let x = vec![DVec2::new(0.9, 0.2), DVec2::new(0.2, -0.4)];
        for eps in [1e-3, 0.3] {
            let mut g = vec![DVec2::ZERO; 2];
            problem.energy(&x, eps, Some(&mut g));
            let h = 1e-6;
            for k in 0..2 {
                for axis in 0..2 {
                    let mut plus = x.clone();
                    let mut minus = x.clone();
                    plus[k][axis] += h;
                    minus[k][axis] -= h;
                    let numeric = (problem.energy(&plus, eps, None) - problem.energy(&minus, eps, None)) / (2.0 * h);
                    assert!((numeric - g[k][axis]).abs() <= 1e-5 * numeric.abs().max(1.0), "eps {eps} vertex {k} axis {axis}: {numeric} vs {}", g[k][axis]);
                }
            }
        }
    }
}
