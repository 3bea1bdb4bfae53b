//! The quality figures of a transferred garment, as SPEC section 5 defines them (texture figures are
//! computed with the texture stage).
//!
//! The sign of the distance to the target body comes from the outward normal at the closest point
//! when the body is closed, and from the generalized winding number (> 0.5 inside; Jacobson et al.
//! 2013, solid angles summed over every triangle, O(#F) per vertex) when it has boundary edges, so a
//! body with holes (eyes, a cut neck) still classifies the points near the holes right. The brute-force
//! sum costs about 10M solid angles for the shirt on the 13k-triangle base body.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::bvh::Bvh;
use crate::error::{Error, Result};
use crate::fitting::{best_fit_plane, plain_mesh};
use crate::mesh::{bounding_box, vertex_normals, Mesh};
use crate::shape_transfer::surface_normal;
use crate::topology::Topology;

/// SPEC section 5 figures of one garment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GarmentMetrics {
    /// Share of vertices with signed distance below `-0.001 D`.
    pub penetration_rate: f64,
    /// `max(0, -min sd) / D`.
    pub max_penetration: f64,
    /// The garment vertices (its welded vertex order) that `penetration_rate` counts, so that a view
    /// shows the same ones (the app's penetration view).
    pub penetrating_vertices: Vec<u32>,
    /// Median of `|dist(y_i) - s_i eps_i| / D`.
    pub clearance_error: f64,
    /// Per boundary loop, planarity of the result over that of the source (1 = as flat).
    pub hem_planarity: Vec<f64>,
    /// p95 of `|e_out| / (s |e_src|)` over edges (`s` the mean of the edge's two vertices).
    pub edge_stretch: f64,
    /// The median of the same ratio: `edge_stretch` over it says how uneven the stretch is, whatever
    /// the loops' scale says the garment's size should be (1 = even).
    pub edge_stretch_median: f64,
    /// Share of triangles turned over against the body under them (`turned_triangles`).
    pub garment_turned: f64,
    /// `D`, the target body's bounding-box diagonal.
    pub diagonal: f64,
}

/// The inputs of `garment_metrics`, all per garment vertex (#Vg) unless said.
#[derive(Debug, Clone, Copy)]
pub struct MetricsInput<'a> {
    /// The transferred garment.
    pub result: &'a [DVec3],
    /// The source garment.
    pub source: &'a [DVec3],
    /// #Fg garment triangles.
    pub triangles: &'a [[u32; 3]],
    /// `s_i`, the scale field at each source vertex's closest source-body point.
    pub scale: &'a [f64],
    /// `eps_i`, each source vertex's distance to the source body (its sign is ignored).
    pub source_distances: &'a [f64],
    /// #Fg `body_cosines` of the source garment on the source body (for `garment_turned`).
    pub source_cosines: &'a [f64],
}

/// The figures of `input` against `target_body` (with its `bvh`).
///
/// # Errors
/// `Error::NonFinite` naming the first non-finite result vertex, or a figure that came out non-finite
/// (never a number that hides a failure); `Error::Input` when the sizes differ.
pub fn garment_metrics(input: &MetricsInput, target_body: &Mesh, bvh: &Bvh) -> Result<GarmentMetrics> {
    let n = input.result.len();
    if input.source.len() != n || input.scale.len() != n || input.source_distances.len() != n {
        return Err(Error::input(format!(
            "garment metrics: {n} result, {} source, {} scale, {} distance values",
            input.source.len(),
            input.scale.len(),
            input.source_distances.len()
        )));
    }
    if let Some(v) = input.result.iter().position(|p| !p.is_finite()) {
        return Err(Error::NonFinite { what: format!("transferred garment vertex {v} is {:?}", input.result[v]) });
    }
    let (lo, hi) = bounding_box(&target_body.positions);
    let diagonal = (hi - lo).length();
    let signed = signed_distances(input.result, target_body, bvh)?;
    let threshold = -0.001 * diagonal;
    let penetration_rate = if n == 0 { 0.0 } else { signed.iter().filter(|d| **d < threshold).count() as f64 / n as f64 };
    let penetrating_vertices: Vec<u32> = (0..n as u32).filter(|&v| signed[v as usize] < threshold).collect();
    let deepest = signed.iter().copied().fold(f64::INFINITY, f64::min);
    let max_penetration = if n == 0 { 0.0 } else { (-deepest).max(0.0) / diagonal };
    let mut clearance: Vec<f64> = (0..n).map(|i| (signed[i].abs() - input.scale[i] * input.source_distances[i].abs()).abs() / diagonal).collect();
    let clearance_error = median(&mut clearance);

    let garment = plain_mesh("garment", input.source, input.triangles);
    garment.validate()?;
    let topology = Topology::new(&garment);
    let hem_planarity = topology
        .boundary_loops
        .iter()
        .filter(|c| c.len() >= 3)
        .map(|cycle| {
            let of = |positions: &[DVec3]| planarity(&cycle.iter().map(|&v| positions[v as usize]).collect::<Vec<_>>());
            // A source loop flat to rounding is compared with a floor, not divided by zero.
            let source = of(input.source).max(1e-12);
            of(input.result).max(1e-12) / source
        })
        .collect();
    let mut stretch: Vec<f64> = topology
        .edges
        .iter()
        .filter_map(|&[a, b]| {
            let (a, b) = (a as usize, b as usize);
            let source = (input.source[a] - input.source[b]).length() * 0.5 * (input.scale[a] + input.scale[b]);
            (source > 0.0).then(|| (input.result[a] - input.result[b]).length() / source)
        })
        .collect();
    let edge_stretch = percentile(&mut stretch, 0.95);
    let edge_stretch_median = percentile(&mut stretch, 0.5);
    let turned = turned_triangles(input.source_cosines, input.result, input.triangles, (target_body, bvh));
    let garment_turned = if turned.is_empty() { 0.0 } else { turned.iter().filter(|&&t| t).count() as f64 / turned.len() as f64 };

    let metrics =
        GarmentMetrics { penetration_rate, max_penetration, penetrating_vertices, clearance_error, hem_planarity, edge_stretch, edge_stretch_median, garment_turned, diagonal };
    let mut figures = vec![penetration_rate, max_penetration, clearance_error, edge_stretch, edge_stretch_median, garment_turned, diagonal];
    figures.extend(&metrics.hem_planarity);
    if let Some(bad) = figures.iter().find(|f| !f.is_finite()) {
        return Err(Error::NonFinite { what: format!("garment metrics: a figure came out {bad}: {metrics:?}") });
    }
    Ok(metrics)
}

/// Per garment triangle (#Fg), the cosine between its normal and the face normal of the body
/// triangle closest to its centroid (SPEC section 5, `garment_turned`); 0 for a triangle of zero area.
pub fn body_cosines(positions: &[DVec3], triangles: &[[u32; 3]], body: &Mesh, bvh: &Bvh) -> Vec<f64> {
    let body_normals = body.face_normals();
    triangles
        .iter()
        .map(|tri| {
            let [a, b, c] = tri.map(|v| positions[v as usize]);
            let normal = (b - a).cross(c - a).normalize_or_zero();
            bvh.closest_point((a + b + c) / 3.0).map_or(0.0, |hit| normal.dot(body_normals[hit.point.face as usize]))
        })
        .collect()
}

/// Per garment triangle (#Fg): turned over against the body under it (SPEC section 5): facing the
/// body's outside (cosine > 0.5) on the source and its inside (< -0.5) on the result, or the other way.
/// `before` are the source garment's `body_cosines` on the source body.
pub fn turned_triangles(before: &[f64], result: &[DVec3], triangles: &[[u32; 3]], (target_body, target_bvh): (&Mesh, &Bvh)) -> Vec<bool> {
    let after = body_cosines(result, triangles, target_body, target_bvh);
    before.iter().zip(&after).map(|(&s, &o)| turned_over(s, o)).collect()
}

/// SPEC section 5's test for one garment triangle: its `body_cosines` on the source (`source`) and
/// on the result (`result`) face opposite sides of the body.
pub fn turned_over(source: f64, result: f64) -> bool {
    (source > 0.5 && result < -0.5) || (source < -0.5 && result > 0.5)
}

/// Signed distances (#P) of `points` to `body` (negative inside): by the closest point's outward
/// normal on a closed body, by generalized winding number on an open one.
///
/// # Errors
/// `Error::Input` for an empty body.
pub fn signed_distances(points: &[DVec3], body: &Mesh, bvh: &Bvh) -> Result<Vec<f64>> {
    let closed = Topology::new(body).is_closed();
    let face_normals = body.face_normals();
    let normals = vertex_normals(&body.positions, &body.triangles);
    points
        .iter()
        .map(|&p| {
            let hit = bvh.closest_point(p).ok_or_else(|| Error::input(format!("{}: the body has no triangles", body.name)))?;
            let inside = if closed {
                let tri = body.triangles[hit.point.face as usize];
                let normal = surface_normal(face_normals[hit.point.face as usize], tri.map(|v| normals[v as usize]), hit.point.barycentric);
                (p - hit.position).dot(normal) < 0.0
            } else {
                winding_number(p, body) > 0.5
            };
            Ok(if inside { -hit.distance } else { hit.distance })
        })
        .collect()
}

/// Generalized winding number of `body` at `p`: the sum of its triangles' signed solid angles over 4 pi
/// (Van Oosterom and Strackee's formula).
pub fn winding_number(p: DVec3, body: &Mesh) -> f64 {
    let mut total = 0.0;
    for tri in &body.triangles {
        let [a, b, c] = tri.map(|v| body.positions[v as usize] - p);
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        let numerator = a.dot(b.cross(c));
        let denominator = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        total += 2.0 * numerator.atan2(denominator);
    }
    total / (4.0 * std::f64::consts::PI)
}

/// RMS distance of `points` to their best-fit plane over their mean distance to their centroid.
pub fn planarity(points: &[DVec3]) -> f64 {
    if points.is_empty() {
        return 0.0;
    }
    let (centroid, normal) = best_fit_plane(points);
    let count = points.len() as f64;
    let rms = (points.iter().map(|p| (*p - centroid).dot(normal).powi(2)).sum::<f64>() / count).sqrt();
    let radius = points.iter().map(|p| (*p - centroid).length()).sum::<f64>() / count;
    if radius > 0.0 {
        rms / radius
    } else {
        0.0
    }
}

fn median(values: &mut [f64]) -> f64 {
    percentile(values, 0.5)
}

/// The `q` quantile (nearest rank) of `values`; 0 when empty.
fn percentile(values: &mut [f64], q: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_unstable_by(f64::total_cmp);
    let rank = ((q * values.len() as f64).ceil() as usize).clamp(1, values.len());
    values[rank - 1]
}
