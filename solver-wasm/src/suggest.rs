//! Suggested markers and loops (issue 17): a target body with no marker placed gets every named
//! marker and loop of the source's template, each with a confidence in [0, 1].
//!
//! The body is read in its own frame, found from the geometry alone (no axis, unit or position is
//! assumed):
//! 1. **Symmetry plane.** The area-weighted principal axes through the centroid are three candidate
//!    normals; each is refined by a reflection-ICP (reflect a vertex sample, take the closest points
//!    on the surface with the BVH, fit the plane bisecting each point and its mirror, keep the pairs
//!    within 2 residuals (80th percentile) so that a swung leg or a turned head does not pull the plane); the
//!    candidate with the smallest median residual wins. Its residual over the diagonal D is the
//!    frame's symmetry error.
//! 2. **Extremities.** The average geodesic distance (edge-graph Dijkstra from 8 farthest-point
//!    seeds) has its local maxima at the tips of the limbs; the tips kept are the maxima whose
//!    topological persistence (how far the function falls before the tip's region merges with a
//!    higher one) is at least `TIP_PERSISTENCE` D, so a bulge (the rump, a cheek) is not a tip.
//! 3. **Body plan, up.** A quadruped stands on four tips, two each side of the symmetry plane, with
//!    the whole body on one side of their plane: every 2+2 choice of tips is tried and the one with
//!    the least area below its plane wins, if that area is under `SUPPORT_MINORITY` of the body (else
//!    the body is a biped). Up is that plane's normal towards the body, made orthogonal to the
//!    symmetry normal. A biped's up points to its unpaired tip farthest from the feet (the head).
//! 4. **Head, forward.** The head is the thickest tip not a foot (area of its geodesic disc of radius
//!    `THICKNESS_RADIUS` D: a tail, an ear or a horn is a thin tube); the front feet are the pair
//!    geodesically nearer the head; forward is from the hind feet to the front feet, in the symmetry
//!    plane and level. Left is up x forward. A biped's forward is where its toes point (each foot tip
//!    against its leg's centre a little above it).
//! 5. **Torso stations.** Vertical rays in the symmetry plane from under the body give the belly (the
//!    first hit) and the back (the next); their midpoint is the spine there. Station 0 is above the
//!    front legs' tops, station 1 above the hind legs' (the legs' centres of section at 70% of the
//!    belly's height), as the zoo's stations are.
//!
//! Markers, quadruped rule (human up -> the animal's forward, human front -> its down, human left ->
//! its left, as the presets place them by hand): each named marker is a ray from a point inside the
//! body in a direction of the body's frame, cut with the surface (the first hit); the stations and
//! directions are those of `tests/it/support/zoo.rs`'s landmarks (chest at station 0.26 down, upper
//! back at 0.05 up, the hand the front foot's tip, the knee on the hind leg's centre at 55% of its
//! height, forward, ...); see `quadruped_marker`. The head: the section profile from the nose tip
//! (rings of the geodesic distance, 1% D wide) widens until the skull, where its growth stalls: that
//! ring's centre is the skull's, its radius the head's; head top, chin and nape are rays from it.
//! Loops: each source loop point's angle about its loop (in the source's left/front plane) is cast
//! from the target's station centre at the same angle in the target's left/down plane.
//!
//! Biped rule (human to human): a point's coordinates in the source frame, normalised by the source's
//! extent along each axis, give the point at the same normalised coordinates in the target's frame,
//! then the closest point of the target's surface.
//!
//! Confidence: the product of the frame's (symmetry error, support fit) and the marker's own (a ray
//! that missed falls back to the closest point: x 0.3; a left/right pair whose mirror images disagree;
//! a midline marker off the plane). Below `LOW_CONFIDENCE` a suggestion is flagged.
//!
//! Every constant below was chosen on the generated zoo (tests/it/suggest.rs prints its figures), none
//! to make a preset's figure pass.

use glam::{DMat3, DVec3};

use crate::bvh::Bvh;
use crate::error::{Error, Result};
use crate::mesh::Mesh;
use crate::topology::Topology;

/// Tips of less persistence than this (x D) are bulges, not limbs: the zoo's shortest real limb, the
/// dachshund's leg, has about 0.1 D; its rump bulge under 0.02 D.
const TIP_PERSISTENCE: f64 = 0.035;
/// A 2+2 choice of tips is a stance when less than this fraction of the body's area lies more than
/// `SUPPORT_MARGIN` D below their plane (the zoo's sitting and crouching poses stay under 0.03; a
/// human's hands and feet have about half its area on either side).
const SUPPORT_MINORITY: f64 = 0.08;
const SUPPORT_MARGIN: f64 = 0.03;
/// A stance's body must be at least this tall over it (extent along the stance's normal over the
/// extent along the level axis of the symmetry plane): the zoo's flattest case, the crouching cat, is
/// about 0.4; the demo human's hands and feet, a plane in front of its body, give 0.2.
const STANCE_HEIGHT: f64 = 0.3;
/// Geodesic disc radius (x D) of the thickness test: below the zoo's thinnest head radius. The head is
/// the tip thickest at this radius and at twice it together, chosen on the zoo: at this radius alone
/// the walking horse's tail tip (0.77) beat its nose (0.70), at twice it the nose wins (0.61 against
/// 0.41). Three times was not tried on the zoo; checked afterwards on the shipped fox, its bushy tail
/// would beat its head there (0.58 against 0.46).
const THICKNESS_RADIUS: f64 = 0.03;
/// Each foot of a stance stands off the symmetry plane by at least this share of the widest one's
/// offset, chosen on the zoo (25 Dec 2026, the frames found): its quadruped stances 0.51 (the
/// dachshund walking) to 0.99; the walking cow's tail, hanging to the ground, 0.17 (0.04 against its
/// hooves' 0.24), which was taken for a hind foot; between the two. Checked afterwards on the shipped
/// cow (0.53) and fox (0.79).
const FOOT_SPREAD: f64 = 0.3;
/// A stance's hind-to-front line may lean across its symmetry plane by at most this cosine (see
/// `quadruped_frame`: 0.099 at most on true stances, 0.995 on false ones; more along than across).
const STANCE_ACROSS: f64 = 0.5;
/// A mirror whose residual (its 80th percentile, x D) is above this is no symmetry plane: the zoo's
/// posed characters' left-right planes stay under it (the walking greyhound's 0.049 the highest).
const SYMMETRY_BOUND: f64 = 0.05;
/// Suggestions under this confidence are flagged for the user to check.
pub const LOW_CONFIDENCE: f64 = 0.5;
/// Vertices sampled for the reflection-ICP.
const ICP_SAMPLE: usize = 3000;
const ICP_ITERATIONS: usize = 25;

/// How a body stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyPlan {
    Quadruped,
    Biped,
}

impl BodyPlan {
    pub fn name(self) -> &'static str {
        match self {
            BodyPlan::Quadruped => "quadruped",
            BodyPlan::Biped => "biped",
        }
    }
}

/// A body's own frame, found from its geometry.
#[derive(Debug, Clone)]
pub struct BodyFrame {
    pub plan: BodyPlan,
    /// A point of the symmetry plane (the area centroid projected on it).
    pub origin: DVec3,
    /// Unit vectors: the body's left (the symmetry plane's normal), up, forward (left = up x forward).
    pub left: DVec3,
    pub up: DVec3,
    pub forward: DVec3,
    pub diagonal: f64,
    /// Median mirror residual over D.
    pub symmetry_error: f64,
    /// Quadruped: front left, front right, hind left, hind right tips; biped: left foot, right foot.
    pub feet: Vec<DVec3>,
    /// The head's tip (the nose).
    pub head: DVec3,
    /// Confidence in the frame itself.
    pub confidence: f64,
    /// Lowest height (along `up`) of the surface: the ground.
    pub ground: f64,
}

impl BodyFrame {
    /// `p` mirrored across the symmetry plane.
    pub fn mirror(&self, p: DVec3) -> DVec3 {
        p - self.left * (2.0 * (p - self.origin).dot(self.left))
    }

    /// `p` in frame coordinates (left, up, forward).
    pub fn local(&self, p: DVec3) -> DVec3 {
        let d = p - self.origin;
        DVec3::new(d.dot(self.left), d.dot(self.up), d.dot(self.forward))
    }

    pub fn world(&self, q: DVec3) -> DVec3 {
        self.origin + self.left * q.x + self.up * q.y + self.forward * q.z
    }

    /// The frame as JSON for the app's mirror (issue 17): `plan`, `origin` and `left` (a point of the
    /// symmetry plane and its unit normal), `up`, `forward`, `diagonal`, `symmetry_error` (x D),
    /// `confidence`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "plan": self.plan.name(),
            "origin": self.origin.to_array(),
            "left": self.left.to_array(),
            "up": self.up.to_array(),
            "forward": self.forward.to_array(),
            "diagonal": self.diagonal,
            "symmetry_error": self.symmetry_error,
            "confidence": self.confidence,
        })
    }
}

/// The frames of a job's two bodies as JSON (`{"source": frame, "target": frame}`, `BodyFrame::to_json`),
/// each `{"error": message}` instead where that body has none (several pieces, no symmetry plane, ...),
/// so one body's failure does not hide the other's plane.
pub fn body_frames_json(source: &Mesh, target: &Mesh) -> serde_json::Value {
    let frame = |mesh: &Mesh, role: &str| body_frame(mesh, role).map_or_else(|e| serde_json::json!({ "error": e.to_string() }), |f| f.to_json());
    serde_json::json!({ "source": frame(source, "source"), "target": frame(target, "target") })
}

/// One suggested point set (a marker: one point; a loop: its points in order).
#[derive(Debug, Clone)]
pub struct Suggested {
    pub name: String,
    pub points: Vec<DVec3>,
    pub confidence: f64,
    /// The rule that placed it, for the report.
    pub rule: String,
}

impl Suggested {
    pub fn low(&self) -> bool {
        self.confidence < LOW_CONFIDENCE
    }
}

/// A named marker of the source's template.
#[derive(Debug, Clone)]
pub struct TemplateMarker {
    pub name: String,
    pub source: DVec3,
}

/// A named loop of the source's template.
#[derive(Debug, Clone)]
pub struct TemplateLoop {
    pub name: String,
    pub source: Vec<DVec3>,
}

// ---------------------------------------------------------------------------------------------
// The surface and its walks

struct Body<'a> {
    mesh: &'a Mesh,
    topology: Topology,
    bvh: Bvh,
    /// Per vertex: a third of its triangles' area.
    vertex_area: Vec<f64>,
    diagonal: f64,
}

impl<'a> Body<'a> {
    fn new(mesh: &'a Mesh, role: &str) -> Result<Body<'a>> {
        if mesh.triangle_count() == 0 {
            return Err(Error::input(format!("the {role} body has no triangles: nothing to suggest markers on")));
        }
        let topology = Topology::new(mesh);
        if topology.component_count > 1 {
            // the largest piece must hold nearly all the area (eyes, teeth and hair cards are allowed)
            let areas = mesh.face_areas();
            let mut by_piece = vec![0.0; topology.component_count];
            for (f, &c) in topology.face_component.iter().enumerate() {
                by_piece[c as usize] += areas[f];
            }
            let total: f64 = by_piece.iter().sum();
            let largest = by_piece.iter().cloned().fold(0.0, f64::max);
            if largest < 0.9 * total {
                return Err(Error::input(format!(
                    "the {role} body is in {} pieces (the largest holds {:.0}% of the area): suggestion needs one connected body; join the pieces or place the markers by hand",
                    topology.component_count,
                    100.0 * largest / total.max(f64::MIN_POSITIVE)
                )));
            }
        }
        let mut vertex_area = vec![0.0; mesh.vertex_count()];
        for (t, a) in mesh.triangles.iter().zip(mesh.face_areas()) {
            for &v in t {
                vertex_area[v as usize] += a / 3.0;
            }
        }
        let diagonal = mesh.diagonal();
        if !(diagonal > 0.0) {
            return Err(Error::input(format!("the {role} body has no extent")));
        }
        Ok(Body { mesh, topology, bvh: Bvh::new(mesh), vertex_area, diagonal })
    }

    fn p(&self, v: usize) -> DVec3 {
        self.mesh.positions[v]
    }

    fn ring(&self, v: usize) -> &[u32] {
        let t = &self.topology;
        &t.neighbors[t.neighbor_offsets[v] as usize..t.neighbor_offsets[v + 1] as usize]
    }

    /// Edge-graph distances from `sources`, up to `limit` (beyond: infinity).
    fn dijkstra(&self, sources: &[usize], limit: f64) -> Vec<f64> {
        self.topology.edge_distances(&self.mesh.positions, sources, limit)
    }

    /// The first surface point along the ray `origin + t dir`, t > 0 (brute force: a few dozen rays).
    fn ray(&self, origin: DVec3, dir: DVec3) -> Option<DVec3> {
        self.ray_after(origin, dir, 0.0)
    }

    fn ray_after(&self, origin: DVec3, dir: DVec3, after: f64) -> Option<DVec3> {
        let dir = dir.normalize_or_zero();
        if dir == DVec3::ZERO {
            return None;
        }
        let mut best = f64::INFINITY;
        for f in 0..self.mesh.triangle_count() {
            let [a, b, c] = self.mesh.triangle_positions(f);
            if let Some(t) = ray_triangle(origin, dir, a, b, c) {
                if t > after && t < best {
                    best = t;
                }
            }
        }
        best.is_finite().then(|| origin + dir * best)
    }

    fn closest(&self, p: DVec3) -> DVec3 {
        self.bvh.closest_point(p).map_or(p, |c| c.position)
    }
}

/// Möller-Trumbore: the ray parameter of the hit, if any.
fn ray_triangle(o: DVec3, d: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<f64> {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some(e2.dot(q) * inv)
}

/// Eigenvectors of a symmetric 3x3 matrix (`girth::symmetric_eigen`), by decreasing eigenvalue.
fn eigen(m: DMat3) -> [(f64, DVec3); 3] {
    let (values, vectors) = crate::girth::symmetric_eigen(m.to_cols_array_2d());
    let mut out: [(f64, DVec3); 3] = std::array::from_fn(|i| (values[i], DVec3::from_array(vectors[i]).normalize()));
    out.sort_by(|x, y| y.0.total_cmp(&x.0));
    out
}

fn outer(d: DVec3) -> DMat3 {
    DMat3::from_cols(d * d.x, d * d.y, d * d.z)
}

// ---------------------------------------------------------------------------------------------
// 1. The symmetry plane

/// The candidate symmetry planes (unit normal, a point on it, the residual over D), best first: each
/// refined from one principal axis, kept where its residual is within `SYMMETRY_BOUND`.
fn symmetry_planes(body: &Body) -> Result<Vec<(DVec3, DVec3, f64)>> {
    let n = body.mesh.vertex_count();
    let total: f64 = body.vertex_area.iter().sum();
    let centroid = (0..n).map(|v| body.p(v) * body.vertex_area[v]).sum::<DVec3>() / total;
    let mut cov = DMat3::ZERO;
    for v in 0..n {
        cov += outer(body.p(v) - centroid) * body.vertex_area[v];
    }
    let stride = n.div_ceil(ICP_SAMPLE).max(1);
    let sample: Vec<DVec3> = (0..n).step_by(stride).map(|v| body.p(v)).collect();
    let mut planes: Vec<(DVec3, DVec3, f64)> = Vec::with_capacity(3);
    for (_, axis) in eigen(cov) {
        let (mut normal, mut point) = (axis, centroid);
        let mut residual = f64::INFINITY;
        for _ in 0..ICP_ITERATIONS {
            let pairs: Vec<(DVec3, DVec3, f64)> = sample
                .iter()
                .map(|&p| {
                    let mirrored = p - normal * (2.0 * (p - point).dot(normal));
                    let q = body.closest(mirrored);
                    (p, q, q.distance(mirrored))
                })
                .collect();
            let mut r: Vec<f64> = pairs.iter().map(|x| x.2).collect();
            r.sort_by(f64::total_cmp);
            // the score: the 80th percentile (a median lets a front-back half-symmetry of a walking
            // quadruped win over its true left-right plane on the zoo)
            residual = r[r.len() * 4 / 5];
            // the fit: the pairs within the median residual. A walking quadruped's swung legs and a
            // turned head are a third or more of its surface; fitting on the pairs within twice the
            // 80th percentile let them lean the plane. Measured on the zoo (tests/it/suggest.rs,
            // median marker error in % D, before -> after): dachshund walking 10.6 -> 0.9, cow walking
            // 15.0 -> 4.7, pig walking 35.9 -> 20.2, horse walking 42.1 -> 34.9, the greyhound walking
            // found (33%, confidence flagged low) where it was refused; every standing, sitting,
            // crouching and grazing case the same to 0.05 percentage point; the dog with its head
            // turned 37.8 -> 36.1 (its worst marker 65 -> 77). The 60th percentile gave the cow walking
            // 1.8 but the pig 40.6.
            let keep = r[r.len() / 2].max(1e-9 * body.diagonal);
            let mut scatter = DMat3::ZERO;
            let (mut mid, mut count) = (DVec3::ZERO, 0.0);
            for &(p, q, e) in &pairs {
                if e <= keep {
                    scatter += outer(p - q);
                    mid += (p + q) * 0.5;
                    count += 1.0;
                }
            }
            if count < 3.0 {
                break;
            }
            let mut fresh = eigen(scatter)[0].1;
            if fresh.dot(normal) < 0.0 {
                fresh = -fresh;
            }
            let moved = fresh.dot(normal) < 1.0 - 1e-12;
            normal = fresh;
            let mid = mid / count;
            // the plane through the midpoints' mean, the centroid projected on it
            point = centroid - normal * (centroid - mid).dot(normal);
            if !moved {
                break;
            }
        }
        planes.push((normal, point, residual / body.diagonal));
    }
    planes.sort_by(|a, b| a.2.total_cmp(&b.2));
    let best = planes[0].2;
    if best > SYMMETRY_BOUND {
        return Err(Error::input(format!(
            "no symmetry plane found on the target body (the best mirror leaves 20% of the surface more than {:.1}% of its size from its image): suggestion needs a left-right symmetric body; place the markers by hand",
            100.0 * best
        )));
    }
    planes.retain(|p| p.2 <= SYMMETRY_BOUND);
    Ok(planes)
}

// ---------------------------------------------------------------------------------------------
// 2. Extremities

/// The tips: local maxima of the average geodesic distance of enough persistence (vertex ids).
fn tips(body: &Body) -> Vec<usize> {
    let n = body.mesh.vertex_count();
    let mut seeds = vec![body.closest_vertex(body.mesh.positions.iter().sum::<DVec3>() / n as f64)];
    let mut sum = vec![0.0; n];
    let mut nearest = vec![f64::INFINITY; n];
    for _ in 0..8 {
        let d = body.dijkstra(&[*seeds.last().expect("a seed")], f64::INFINITY);
        for v in 0..n {
            let dv = if d[v].is_finite() { d[v] } else { 0.0 };
            sum[v] += dv;
            nearest[v] = nearest[v].min(d[v]);
        }
        let next = (0..n).filter(|&v| nearest[v].is_finite()).max_by(|&a, &b| nearest[a].total_cmp(&nearest[b])).expect("a vertex");
        seeds.push(next);
    }
    let f: Vec<f64> = sum.iter().map(|s| s / 8.0).collect();
    // 0-dimensional persistence of the superlevel sets, by union-find
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| f[b].total_cmp(&f[a]));
    let mut parent: Vec<usize> = (0..n).collect();
    let mut done = vec![false; n];
    // the root of each component, with its birth vertex (the maximum)
    let birth: Vec<usize> = (0..n).collect();
    let mut persistence = vec![0.0; n];
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for &v in &order {
        done[v] = true;
        let mut roots: Vec<usize> = Vec::new();
        for &u in body.ring(v) {
            let u = u as usize;
            if done[u] && u != v {
                let r = find(&mut parent, u);
                if !roots.contains(&r) {
                    roots.push(r);
                }
            }
        }
        let Some(&oldest) = roots.iter().max_by(|&&a, &&b| f[birth[a]].total_cmp(&f[birth[b]])) else { continue };
        parent[v] = oldest;
        for &r in &roots {
            if r != oldest {
                persistence[birth[r]] = f[birth[r]] - f[v];
                parent[r] = oldest;
            }
        }
    }
    let global = order[0];
    persistence[global] = f64::INFINITY;
    let mut out: Vec<usize> = (0..n).filter(|&v| persistence[v] >= TIP_PERSISTENCE * body.diagonal).collect();
    out.sort_by(|&a, &b| persistence[b].total_cmp(&persistence[a]));
    out
}

impl Body<'_> {
    fn closest_vertex(&self, p: DVec3) -> usize {
        (0..self.mesh.vertex_count()).min_by(|&a, &b| self.p(a).distance_squared(p).total_cmp(&self.p(b).distance_squared(p))).expect("vertices")
    }

    /// Area of the geodesic disc of radius r about v, over pi r^2.
    fn thickness(&self, v: usize, r: f64) -> f64 {
        let d = self.dijkstra(&[v], r);
        let area: f64 = (0..d.len()).filter(|&u| d[u] <= r).map(|u| self.vertex_area[u]).sum();
        area / (std::f64::consts::PI * r * r)
    }
}

// ---------------------------------------------------------------------------------------------
// 3-4. The frame

fn analyse(body: &Body) -> Result<BodyFrame> {
    let planes = symmetry_planes(body)?;
    let tip_ids = tips(body);
    // A quadruped's left-right plane is the one that its four feet stand across. A walking dog's
    // front-back half-symmetry mirrors better (0.033 D against 0.041 D): the planes are tried best
    // first, and the first across which a stance stands wins; a body with none is a biped, read
    // across the best plane.
    for &(normal, plane_point, symmetry_error) in &planes {
        if let Some(frame) = quadruped_frame(body, normal, plane_point, symmetry_error, &tip_ids)? {
            return Ok(frame);
        }
    }
    let (normal, origin, symmetry_error) = planes[0];
    biped_frame(body, normal, origin, symmetry_error, &tip_ids)
}

/// The quadruped frame standing across the plane (`normal`, `plane_point`), or None when no four of
/// the tips make a stance across it.
fn quadruped_frame(body: &Body, normal: DVec3, plane_point: DVec3, symmetry_error: f64, tip_ids: &[usize]) -> Result<Option<BodyFrame>> {
    let side = |p: DVec3| (p - plane_point).dot(normal);
    let tip_p: Vec<DVec3> = tip_ids.iter().map(|&v| body.p(v)).collect();
    // the best stance: 2 tips each side, the body above their plane
    let total: f64 = body.vertex_area.iter().sum();
    let mut stance: Option<([usize; 4], f64, DVec3)> = None;
    let k = tip_p.len().min(10);
    for a in 0..k {
        for b in a + 1..k {
            for c in b + 1..k {
                for d in c + 1..k {
                    let ids = [a, b, c, d];
                    let positive = ids.iter().filter(|&&i| side(tip_p[i]) > 0.0).count();
                    // feet stand off the symmetry plane (the zoo's narrowest stance: 4% D apart)
                    if positive != 2 || ids.iter().any(|&i| side(tip_p[i]).abs() < 0.01 * body.diagonal) {
                        continue;
                    }
                    // and they stand off it alike: a tail hanging to the ground lies near the plane
                    let widest = ids.iter().map(|&i| side(tip_p[i]).abs()).fold(0.0, f64::max);
                    if ids.iter().any(|&i| side(tip_p[i]).abs() < FOOT_SPREAD * widest) {
                        continue;
                    }
                    let pts: Vec<DVec3> = ids.iter().map(|&i| tip_p[i]).collect();
                    let mean = pts.iter().sum::<DVec3>() / 4.0;
                    let cov = pts.iter().fold(DMat3::ZERO, |m, &p| m + outer(p - mean));
                    let mut up = eigen(cov)[2].1;
                    let centroid = body.mesh.positions.iter().sum::<DVec3>() / body.mesh.vertex_count() as f64;
                    if (centroid - mean).dot(up) < 0.0 {
                        up = -up;
                    }
                    // a quadruped stands tall over its stance; a human's hands and feet span its length
                    let level = normal.cross(up).normalize_or_zero();
                    let extent = |axis: DVec3| {
                        let (lo, hi) = body.mesh.positions.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.dot(axis)), hi.max(p.dot(axis))));
                        hi - lo
                    };
                    let tall = extent(up) / extent(level).max(f64::MIN_POSITIVE);
                    if tall < STANCE_HEIGHT {
                        continue;
                    }
                    let below: f64 =
                        (0..body.mesh.vertex_count()).filter(|&v| (body.p(v) - mean).dot(up) < -SUPPORT_MARGIN * body.diagonal).map(|v| body.vertex_area[v]).sum::<f64>() / total;
                    if stance.as_ref().is_none_or(|s| below < s.1) {
                        stance = Some((ids, below, up));
                    }
                }
            }
        }
    }
    let origin = plane_point;
    match stance.filter(|s| s.1 < SUPPORT_MINORITY) {
        Some((ids, below, up)) => {
            let up = (up - normal * up.dot(normal)).normalize();
            let feet: Vec<usize> = ids.iter().map(|&i| tip_ids[i]).collect();
            let others: Vec<usize> = tip_ids.iter().copied().filter(|v| !feet.contains(v)).collect();
            let r = THICKNESS_RADIUS * body.diagonal;
            let thick = |v: usize| body.thickness(v, r) + body.thickness(v, 2.0 * r);
            // among the two most persistent other tips (the tips come most persistent first): a head
            // and a tail; a lower bump (a grazing giraffe's withers, 0.83 thick at twice the radius)
            // is broad, not an extremity
            let head = others
                .iter()
                .take(2)
                .copied()
                .max_by(|&a, &b| thick(a).total_cmp(&thick(b)))
                .ok_or_else(|| Error::input("the target body has four legs but no head found (no fifth extremity): place the markers by hand"))?;
            let from_head = body.dijkstra(&[head], f64::INFINITY);
            // front feet: the two nearer the head, one each side
            let mut by_head = feet.clone();
            by_head.sort_by(|&a, &b| from_head[a].total_cmp(&from_head[b]));
            let (front, hind) = (&by_head[..2], &by_head[2..]);
            let front_mid = (body.p(front[0]) + body.p(front[1])) * 0.5;
            let hind_mid = (body.p(hind[0]) + body.p(hind[1])) * 0.5;
            let mut forward = front_mid - hind_mid;
            // The line from the hind feet to the front feet lies in the plane of a true stance (at
            // most 0.099 of its length across it on the zoo's and the shipped animals' frames, the
            // walking dog's); four feet found across a front-back half-symmetry run it across the
            // plane (0.995 on the walking pig and the dog with its head turned): not a stance here.
            if forward.normalize_or_zero().dot(normal).abs() > STANCE_ACROSS {
                return Ok(None);
            }
            forward -= normal * forward.dot(normal) + up * forward.dot(up);
            let forward = forward.normalize_or_zero();
            if forward == DVec3::ZERO {
                return Err(Error::input("the target body's front and hind feet coincide: no forward direction"));
            }
            let left = up.cross(forward);
            let split = |pair: &[usize]| {
                let (a, b) = (body.p(pair[0]), body.p(pair[1]));
                if (a - origin).dot(left) >= (b - origin).dot(left) {
                    [a, b]
                } else {
                    [b, a]
                }
            };
            let [fl, fr] = split(front);
            let [hl, hr] = split(hind);
            let front_split = (fl - fr).dot(left) > 0.0 && (hl - hr).dot(left) > 0.0;
            let confidence =
                (1.0 - symmetry_error / SYMMETRY_BOUND).clamp(0.0, 1.0) * (1.0 - below / SUPPORT_MINORITY).clamp(0.0, 1.0).sqrt() * if front_split { 1.0 } else { 0.5 };
            let axes = Axes { origin, left, up, forward, symmetry_error };
            Ok(Some(axes.frame(BodyPlan::Quadruped, body, vec![fl, fr, hl, hr], body.p(head), confidence)))
        }
        None => Ok(None),
    }
}

/// A biped: up towards the head (the unpaired tip farthest from the two lowest-lying paired tips is
/// not known before up; take the tip nearest the plane among the three most persistent as the head),
/// forward where the toes point.
fn biped_frame(body: &Body, normal: DVec3, origin: DVec3, symmetry_error: f64, tip_ids: &[usize]) -> Result<BodyFrame> {
    if tip_ids.len() < 3 {
        return Err(Error::input("the target body shows fewer than three extremities: neither a quadruped nor a biped was found; place the markers by hand"));
    }
    let side = |p: DVec3| (p - origin).dot(normal);
    let head = *tip_ids.iter().take(5).min_by(|&&a, &&b| side(body.p(a)).abs().total_cmp(&side(body.p(b)).abs())).expect("tips");
    let centroid = body.mesh.positions.iter().sum::<DVec3>() / body.mesh.vertex_count() as f64;
    let mut up = body.p(head) - centroid;
    up -= normal * up.dot(normal);
    let up = up.normalize();
    // the feet: the lowest tip on each side
    let low = |sign: f64| tip_ids.iter().copied().filter(|&v| side(body.p(v)) * sign > 0.0).min_by(|&a, &b| body.p(a).dot(up).total_cmp(&body.p(b).dot(up)));
    let (Some(foot_a), Some(foot_b)) = (low(1.0), low(-1.0)) else {
        return Err(Error::input("the target body has no foot on one side of its symmetry plane: place the markers by hand"));
    };
    // forward: the toes against the leg's centre a little above them
    let h = 0.04 * body.diagonal;
    let mut toes = DVec3::ZERO;
    for foot in [foot_a, foot_b] {
        let tip = body.p(foot);
        let d = body.dijkstra(&[foot], 4.0 * h);
        let ring: Vec<usize> = (0..d.len()).filter(|&v| d[v].is_finite() && (body.p(v) - tip).dot(up) > 0.5 * h && (body.p(v) - tip).dot(up) < 1.5 * h).collect();
        if !ring.is_empty() {
            let c = ring.iter().map(|&v| body.p(v)).sum::<DVec3>() / ring.len() as f64;
            toes += tip - c;
        }
    }
    let forward = (toes - normal * toes.dot(normal) - up * toes.dot(up)).normalize_or_zero();
    if forward == DVec3::ZERO {
        return Err(Error::input("the target body's feet show no forward direction: place the markers by hand"));
    }
    let left = up.cross(forward);
    let (fa, fb) = (body.p(foot_a), body.p(foot_b));
    let feet = if (fa - origin).dot(left) > 0.0 { vec![fa, fb] } else { vec![fb, fa] };
    let axes = Axes { origin, left, up, forward, symmetry_error };
    Ok(axes.frame(BodyPlan::Biped, body, feet, body.p(head), (1.0 - symmetry_error / SYMMETRY_BOUND).clamp(0.0, 1.0)))
}

/// A frame's axes before its landmarks.
struct Axes {
    origin: DVec3,
    left: DVec3,
    up: DVec3,
    forward: DVec3,
    symmetry_error: f64,
}

impl Axes {
    fn frame(self, plan: BodyPlan, body: &Body, feet: Vec<DVec3>, head: DVec3, confidence: f64) -> BodyFrame {
        let ground = body.mesh.positions.iter().map(|p| p.dot(self.up)).fold(f64::INFINITY, f64::min);
        let Axes { origin, left, up, forward, symmetry_error } = self;
        BodyFrame { plan, origin, left, up, forward, diagonal: body.diagonal, symmetry_error, feet, head, confidence, ground }
    }
}

/// The frame of `mesh` (`role` names it in messages: "target", "source").
///
/// # Errors
/// `Error::Input`: an empty body, a body in several pieces, no symmetry plane, no stance or head.
pub fn body_frame(mesh: &Mesh, role: &str) -> Result<BodyFrame> {
    analyse(&Body::new(mesh, role)?)
}

// ---------------------------------------------------------------------------------------------
// 5. The quadruped's landmarks

struct Quadruped<'a, 'b> {
    body: &'b Body<'a>,
    frame: BodyFrame,
    /// Forward coordinates of stations 0 and 1.
    z_front: f64,
    z_hind: f64,
    skull: DVec3,
    head_radius: f64,
    head_axis: DVec3,
    /// Geodesic distance from each foot tip.
    foot_dist: Vec<Vec<f64>>,
}

/// A placed point and its own confidence.
type Placed = (DVec3, f64);

impl<'a, 'b> Quadruped<'a, 'b> {
    fn new(body: &'b Body<'a>, frame: BodyFrame) -> Quadruped<'a, 'b> {
        let at = frame.clone();
        let zf = move |p: DVec3| at.local(p).z;
        let mut q = Quadruped {
            body,
            z_front: 0.5 * (zf(frame.feet[0]) + zf(frame.feet[1])),
            z_hind: 0.5 * (zf(frame.feet[2]) + zf(frame.feet[3])),
            skull: frame.head,
            head_radius: 0.0,
            head_axis: frame.forward,
            foot_dist: frame.feet.iter().map(|&p| body.dijkstra(&[body.closest_vertex(p)], f64::INFINITY)).collect(),
            frame,
        };
        // the legs' tops: each leg's centre of section at 70% of the belly's height above the ground
        for (pair, front) in [([0usize, 1], true), ([2, 3], false)] {
            let z = if front { q.z_front } else { q.z_hind };
            let (bottom, _) = q.section_at(z);
            let height = bottom.map_or(0.0, |b| b.dot(q.frame.up) - q.frame.ground);
            let tops: Vec<DVec3> = pair.iter().filter_map(|&k| q.leg_centre(k, 0.7 * height)).collect();
            if !tops.is_empty() {
                let z = tops.iter().map(|&p| zf(p)).sum::<f64>() / tops.len() as f64;
                if front {
                    q.z_front = z;
                } else {
                    q.z_hind = z;
                }
            }
        }
        q.find_skull();
        q
    }

    /// The point at station s on the midline at `height` (world).
    fn station_z(&self, s: f64) -> f64 {
        self.z_front + s * (self.z_hind - self.z_front)
    }

    /// Belly and back on the midline at forward coordinate z.
    fn section_at(&self, z: f64) -> (Option<DVec3>, Option<DVec3>) {
        let f = &self.frame;
        let below = f.world(DVec3::new(0.0, f.ground - f.origin.dot(f.up) - f.diagonal, z));
        let bottom = self.body.ray(below, f.up);
        let top = bottom.and_then(|b| self.body.ray_after(b, f.up, 1e-9 * f.diagonal));
        (bottom, top)
    }

    /// The spine (centre of section) at station s and the torso's half height there.
    fn spine(&self, s: f64) -> Option<(DVec3, f64)> {
        match self.section_at(self.station_z(s)) {
            (Some(b), Some(t)) => Some(((b + t) * 0.5, 0.5 * b.distance(t))),
            _ => None,
        }
    }

    /// The centre of leg k's section (its vertices nearest that foot, in a slab at `height` above
    /// the ground, on the foot's side).
    fn leg_centre(&self, k: usize, height: f64) -> Option<DVec3> {
        let f = &self.frame;
        let tip = f.feet[k];
        let mine = &self.foot_dist[k];
        let others: Vec<&Vec<f64>> = (0..4).filter(|&j| j != k).map(|j| &self.foot_dist[j]).collect();
        let half = 0.015 * f.diagonal;
        let side = (tip - f.origin).dot(f.left).signum();
        let mut sum = DVec3::ZERO;
        let mut count = 0.0;
        for v in 0..self.body.mesh.vertex_count() {
            let p = self.body.p(v);
            let h = p.dot(f.up) - f.ground;
            if (h - height).abs() > half || (p - f.origin).dot(f.left) * side < 0.0 {
                continue;
            }
            if others.iter().all(|o| mine[v] < o[v]) {
                sum += p;
                count += 1.0;
            }
        }
        (count > 0.0).then(|| sum / count)
    }

    /// The skull's centre and radius from the section profile from the nose tip.
    fn find_skull(&mut self) {
        let body = self.body;
        let nose = body.closest_vertex(self.frame.head);
        let d = body.dijkstra(&[nose], 0.4 * body.diagonal);
        let w = 0.01 * body.diagonal;
        let bins = 40;
        let mut sums = vec![(DVec3::ZERO, 0.0); bins];
        for v in 0..d.len() {
            if d[v].is_finite() {
                let b = (d[v] / w) as usize;
                if b < bins {
                    sums[b].0 += body.p(v);
                    sums[b].1 += 1.0;
                }
            }
        }
        let centres: Vec<Option<DVec3>> = sums.iter().map(|&(s, c)| (c > 0.0).then(|| s / c)).collect();
        let radius = |b: usize| -> f64 {
            let Some(c) = centres[b] else { return 0.0 };
            let (mut r, mut n) = (0.0f64, 0.0f64);
            for v in 0..d.len() {
                if d[v].is_finite() && (d[v] / w) as usize == b {
                    r += body.p(v).distance(c);
                    n += 1.0;
                }
            }
            r / n.max(1.0)
        };
        let radii: Vec<f64> = (0..bins).map(radius).collect();
        // growth stalls (under 2% a ring) at the skull's widest
        let mut k = 2;
        while k + 1 < bins && radii[k + 1] > 1.02 * radii[k] {
            k += 1;
        }
        if let Some(c) = centres[k] {
            self.skull = c;
            self.head_radius = radii[k];
            self.head_axis = (self.frame.head - c).normalize_or(self.frame.forward);
        }
    }

    /// The toe of leg k: the most forward point near the ground within 8% D of its tip (the tip of a
    /// hind foot is its heel: farther from the rest of the body than the toe).
    fn toe(&self, k: usize) -> Placed {
        let f = &self.frame;
        let (reach, low) = (0.08 * f.diagonal, 0.03 * f.diagonal);
        let d = &self.foot_dist[k];
        let best = (0..d.len())
            .filter(|&v| d[v] <= reach && self.body.p(v).dot(f.up) - f.ground <= low + (f.feet[k].dot(f.up) - f.ground))
            .max_by(|&a, &b| self.body.p(a).dot(f.forward).total_cmp(&self.body.p(b).dot(f.forward)));
        (best.map_or(f.feet[k], |v| self.body.p(v)), 1.0)
    }

    fn cast(&self, from: DVec3, dir: DVec3) -> Placed {
        match self.body.ray(from, dir) {
            Some(p) => (p, 1.0),
            None => (self.body.closest(from), 0.3),
        }
    }

    /// Head frame: its up (perpendicular to the head's axis, on the body's up side).
    fn head_up(&self) -> DVec3 {
        self.head_axis.cross(self.frame.left).normalize_or(self.frame.up)
    }

    /// The neck's base and top and its up.
    fn neck(&self) -> (DVec3, DVec3, DVec3) {
        let (centre, r) = self.spine(0.0).unwrap_or((self.frame.origin, 0.0));
        let base = centre + self.frame.up * (0.3 * r);
        let top = self.skull - self.head_axis * (0.45 * self.head_radius);
        let up = (top - base).cross(self.frame.left).normalize_or(self.frame.up);
        (base, top, up)
    }

    /// Marker `name` (the template's names), or None for a name without a rule.
    fn marker(&self, name: &str) -> Option<Placed> {
        let f = &self.frame;
        let (u, fw) = (f.up, f.forward);
        let spine_cast = |s: f64, dir: DVec3| -> Placed {
            match self.spine(s) {
                Some((c, _)) => self.cast(c, dir),
                None => (self.body.closest(f.origin), 0.2),
            }
        };
        let (base, side) = match name.rsplit_once(' ') {
            Some((b, "l")) => (b, 1.0),
            Some((b, "r")) => (b, -1.0),
            _ => (name, 0.0),
        };
        let l = f.left * side;
        let foot = |front: bool| f.feet[if front { 0 } else { 2 } + usize::from(side < 0.0)];
        let root_height = |s: f64| self.spine(s).map_or(0.0, |(c, r)| c.dot(u) - f.ground - 0.35 * r);
        let leg_k = |front: bool| if front { 0 } else { 2 } + usize::from(side < 0.0);
        let leg_cast = |front: bool, fraction: f64, dir: DVec3| -> Placed {
            let s = if front { 0.0 } else { 1.0 };
            match self.leg_centre(leg_k(front), fraction * root_height(s)) {
                Some(c) => self.cast(c, dir),
                None => (foot(front), 0.2),
            }
        };
        let torso_side = |s: f64, fraction: f64| -> Placed {
            match self.spine(s) {
                Some((c, r)) => self.cast(c + l * (fraction * r), -u),
                None => (self.body.closest(f.origin), 0.2),
            }
        };
        let placed = match (base, side != 0.0) {
            ("head top", false) => self.cast(self.skull, self.head_up()),
            ("nose", false) => (f.head, 1.0),
            ("chin", false) => {
                let hu = self.head_up();
                self.cast(self.skull.lerp(f.head, 0.55) - hu * (0.2 * self.head_radius), -hu + self.head_axis * 0.3)
            }
            ("nape", false) => {
                let (b, t, nu) = self.neck();
                self.cast(b.lerp(t, 0.85), nu)
            }
            ("chest", false) => spine_cast(0.26, -u),
            ("belly", false) => spine_cast(0.41, -u),
            ("upper back", false) => spine_cast(0.05, u),
            ("lower back", false) => spine_cast(0.6, u),
            ("crotch", false) => spine_cast(1.0, -u),
            ("rump", false) => spine_cast(1.0, (-fw - u * 0.35).normalize()),
            ("shoulder", true) | ("hip", true) => {
                let s = if base == "shoulder" { 0.0 } else { 1.0 };
                let lateral = (foot(s == 0.0) - f.origin).dot(f.left);
                match self.spine(s) {
                    Some((c, _)) => self.cast(c + f.left * lateral - u * 0.0, (l + u * 0.15).normalize()),
                    None => (foot(s == 0.0), 0.2),
                }
            }
            ("armpit", true) => torso_side(0.13, 0.45),
            ("groin", true) => torso_side(0.49, 0.3),
            ("elbow", true) => leg_cast(true, 0.44, (l * 0.5 - fw * 0.85).normalize()),
            ("hand", true) => self.toe(leg_k(true)),
            ("knee", true) => leg_cast(false, 0.55, fw),
            ("foot", true) => self.toe(leg_k(false)),
            ("heel", true) => leg_cast(false, 0.12, (-u * 0.4 - fw).normalize()),
            ("side", true) => spine_cast(0.17, (l - u * 0.35).normalize()),
            _ => return None,
        };
        Some(placed)
    }

    /// The centre of loop `name`'s section and its (left, down) directions.
    fn loop_section(&self, name: &str) -> Option<(DVec3, DVec3, DVec3)> {
        let f = &self.frame;
        match name {
            "chest" | "waist" | "hips" => {
                let s = match name {
                    "chest" => 0.17,
                    "waist" => 0.45,
                    _ => 0.76,
                };
                Some((self.spine(s).map_or(f.origin, |(c, _)| c), f.left, -f.up))
            }
            "neck" => {
                let (b, t, nu) = self.neck();
                let axis = (t - b).normalize_or(f.forward);
                let left = (f.left - axis * f.left.dot(axis)).normalize_or(f.left);
                Some((b.lerp(t, 0.6), left, -nu))
            }
            _ => None,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Suggestion

/// What the suggestion found and placed.
#[derive(Debug, Clone)]
pub struct Suggestions {
    pub target_frame: BodyFrame,
    pub markers: Vec<Suggested>,
    pub loops: Vec<Suggested>,
}

/// The source loop point angles about the loop's centroid, in the source frame's (left, front) plane.
fn loop_angles(source: &BodyFrame, points: &[DVec3]) -> Vec<f64> {
    let c = points.iter().sum::<DVec3>() / points.len().max(1) as f64;
    points
        .iter()
        .map(|&p| {
            let d = p - c;
            d.dot(source.forward).atan2(d.dot(source.left))
        })
        .collect()
}

/// Suggests, on `target`, every marker of `markers` and every loop of `loops` (the source template:
/// names and source points on `source`).
///
/// # Errors
/// `Error::Input`: as `body_frame` for either body; a marker or loop whose name has no rule for the
/// target's body plan (named).
pub fn suggest(source: &Mesh, target: &Mesh, markers: &[TemplateMarker], loops: &[TemplateLoop]) -> Result<Suggestions> {
    let source_body = Body::new(source, "source")?;
    let source_frame = analyse(&source_body)?;
    if source_frame.plan != BodyPlan::Biped {
        return Err(Error::input("the source body is not a biped: suggestion maps a human source's template; place the markers by hand"));
    }
    let body = Body::new(target, "target")?;
    let frame = analyse(&body)?;
    let mut out_markers = Vec::new();
    let mut out_loops = Vec::new();
    match frame.plan {
        BodyPlan::Quadruped => {
            let q = Quadruped::new(&body, frame.clone());
            for m in markers {
                let (p, c) = q.marker(&m.name).ok_or_else(|| {
                    Error::input(format!("marker '{}' has no target and suggestion has no rule for that name on a quadruped (the rules know the presets' 30 names: head top, nose, ..., heel l/r, side l/r)", m.name))
                })?;
                out_markers.push(Suggested { name: m.name.clone(), points: vec![p], confidence: c * frame.confidence, rule: "quadruped".into() });
            }
            for l in loops {
                let (centre, left, down) = q.loop_section(&l.name).ok_or_else(|| {
                    Error::input(format!("loop '{}' has no target points and suggestion has no rule for that name on a quadruped (it knows chest, waist, hips, neck)", l.name))
                })?;
                let mut conf: f64 = 1.0;
                let points = loop_angles(&source_frame, &l.source)
                    .into_iter()
                    .map(|a| {
                        let (p, c) = q.cast(centre, left * a.cos() + down * a.sin());
                        conf = conf.min(c);
                        p
                    })
                    .collect();
                out_loops.push(Suggested { name: l.name.clone(), points, confidence: conf * frame.confidence, rule: "quadruped".into() });
            }
        }
        BodyPlan::Biped => {
            let map = box_map(&source_body, &source_frame, &body, &frame);
            for m in markers {
                out_markers.push(Suggested { name: m.name.clone(), points: vec![map(m.source)], confidence: frame.confidence, rule: "biped".into() });
            }
            for l in loops {
                out_loops.push(Suggested { name: l.name.clone(), points: l.source.iter().map(|&p| map(p)).collect(), confidence: frame.confidence, rule: "biped".into() });
            }
        }
    }
    // left/right agreement and midline distance lower a marker's confidence
    let tolerance = 0.03 * frame.diagonal;
    let snapshot = out_markers.clone();
    for m in &mut out_markers {
        let p = m.points[0];
        let agreement = match m.name.rsplit_once(' ') {
            Some((b, s @ ("l" | "r"))) => {
                let other = format!("{b} {}", if s == "l" { "r" } else { "l" });
                snapshot.iter().find(|o| o.name == other).map_or(1.0, |o| (-(frame.mirror(o.points[0]).distance(p) / tolerance).powi(2)).exp())
            }
            _ => (-((p - frame.origin).dot(frame.left) / tolerance).powi(2)).exp(),
        };
        m.confidence = (m.confidence * agreement.max(0.2)).clamp(0.0, 1.0);
    }
    Ok(Suggestions { target_frame: frame, markers: out_markers, loops: out_loops })
}

/// The biped rule's map: source point -> the target's closest surface point at the same coordinates
/// normalised by each body's extent in its frame.
fn box_map<'x>(source: &'x Body, sf: &'x BodyFrame, target: &'x Body, tf: &'x BodyFrame) -> impl Fn(DVec3) -> DVec3 + 'x {
    let extent = |b: &Body, f: &BodyFrame| {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for &p in &b.mesh.positions {
            let q = f.local(p);
            lo = lo.min(q);
            hi = hi.max(q);
        }
        (lo, hi)
    };
    let (slo, shi) = extent(source, sf);
    let (tlo, thi) = extent(target, tf);
    move |p: DVec3| {
        let q = sf.local(p);
        let t = (q - slo) / (shi - slo).max(DVec3::splat(f64::MIN_POSITIVE));
        target.closest(tf.world(tlo + t * (thi - tlo)))
    }
}

// ---------------------------------------------------------------------------------------------
// A job's missing targets

/// What `complete_job` suggested: the report's `markers_suggested` and `loops_suggested`.
#[derive(Debug, Clone, Default)]
pub struct Completed {
    pub markers: Vec<(usize, Suggested)>,
    pub loops: Vec<(usize, Suggested)>,
    pub plan: Option<BodyPlan>,
}

impl Completed {
    pub fn is_empty(&self) -> bool {
        self.markers.is_empty() && self.loops.is_empty()
    }

    /// One line for standard error.
    pub fn summary(&self) -> String {
        let low = self.markers.iter().chain(&self.loops).filter(|(_, s)| s.low()).map(|(_, s)| format!("'{}'", s.name)).collect::<Vec<_>>();
        format!(
            "suggest: {} marker(s) and {} loop(s) had no target; suggested on the target ({} rule){}",
            self.markers.len(),
            self.loops.len(),
            self.plan.map_or("-", BodyPlan::name),
            if low.is_empty() { String::new() } else { format!("; low confidence, check: {}", low.join(", ")) }
        )
    }

    /// `markers_suggested`, `loops_suggested`: each entry's index in the job, name, points,
    /// confidence and whether it is flagged.
    pub fn report(&self) -> (serde_json::Value, serde_json::Value) {
        let entry = |(k, s): &(usize, Suggested), one: bool| {
            let points: Vec<[f64; 3]> = s.points.iter().map(|p| p.to_array()).collect();
            serde_json::json!({
                "index": k,
                "name": s.name,
                "target": if one { serde_json::json!(points[0]) } else { serde_json::json!(points) },
                "confidence": (s.confidence * 1000.0).round() / 1000.0,
                "low_confidence": s.low(),
                "rule": s.rule,
            })
        };
        (self.markers.iter().map(|e| entry(e, true)).collect(), self.loops.iter().map(|e| entry(e, false)).collect())
    }
}

/// Fills in every marker target and loop target that `job` leaves out, suggested on `target` from
/// the job's own source points (its markers' and loops' names pick the rules).
///
/// # Errors
/// As `suggest`; a marker without a target and without a name.
pub fn complete_job(job: &mut crate::job::Job, source: &Mesh, target: &Mesh) -> Result<Completed> {
    let (marker_ids, loop_ids) = (job.markers_without_target(), job.loops_without_target());
    if marker_ids.is_empty() && loop_ids.is_empty() {
        return Ok(Completed::default());
    }
    let mut markers = Vec::with_capacity(marker_ids.len());
    for &k in &marker_ids {
        let m = &job.markers[k];
        let name = m
            .name
            .clone()
            .ok_or_else(|| Error::input(format!("marker {k} has no target and no name: a suggestion is placed by the marker's name (\"head top\", \"hand l\", ...)")))?;
        markers.push(TemplateMarker { name, source: DVec3::from_array(m.source) });
    }
    let loops: Vec<TemplateLoop> =
        loop_ids.iter().map(|&k| TemplateLoop { name: job.loops[k].name.clone(), source: job.loops[k].source.iter().map(|&p| DVec3::from_array(p)).collect() }).collect();
    let found = suggest(source, target, &markers, &loops)?;
    for (&k, s) in marker_ids.iter().zip(&found.markers) {
        job.markers[k].target = Some(s.points[0].to_array());
    }
    for (&k, s) in loop_ids.iter().zip(&found.loops) {
        job.loops[k].target = s.points.iter().map(|p| p.to_array()).collect();
    }
    Ok(Completed { markers: marker_ids.into_iter().zip(found.markers).collect(), loops: loop_ids.into_iter().zip(found.loops).collect(), plan: Some(found.target_frame.plan) })
}
