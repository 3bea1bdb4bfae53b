//! The fitted garment's crumples untangled over the body: what the drape leaves turned over against
//! the body (SPEC section 5's `garment_turned`: a crumple where a human's shoulder lands on a leg's
//! top, a bunched armpit) is unfolded a region at a time by the foldover-free untangling that
//! `surface_untangle` runs on the body map, here run on the garment as the body sees it.
//!
//! 1. Every garment vertex is put on the body (its closest point, its "foot") and keeps its height
//!    over it. On the feet a garment triangle that faces the body's outside has `det J > 0` in the
//!    body's tangent plane, and one turned over has `det J < 0`.
//! 2. The region: the triangles turned over in the fitted garment (SPEC's measure), grown by `rings`
//!    rings of vertices (`surface_untangle::untangle_on_surface`). On the feet, triangles can also lie
//!    turned where the garment itself is not (a garment that bridges a crease of the body has
//!    neighbouring feet on both sides of it). Those are not seeds and do not count: the pass is
//!    judged by the garment's own crumples.
//! 3. The feet of the region slide in the body's tangent planes under the foldover-free energy
//!    (Garanzha et al. 2021), with the source garment's triangles as rest shapes; each connected part
//!    is kept only where fewer of its triangles are turned.
//! 4. Each vertex whose foot slid is lifted off the body again along the body's normal at its new
//!    foot, by the height it had. One that comes out nearer the body (or an inner garment) than the
//!    fitting's least clearance is put out along the surface's normal, as the fitting's last resort
//!    does. The result is kept only where it turns fewer triangles than the drape's.
//!
//! Held: the garment's openings (their vertices do not move, so every hem stays exactly as flat as the
//! fitting left it) and every triangle that faced the body's inside on the source (a lining, a
//! turned-up cuff: the untangling knows one side of the body only).
//!
//! ## What it did (25 Dec 2026; off by default, `options.fitting.untangle_rings`)
//! The 35 zoo characters (`tests/it/support/zoo.rs`, written by `examples/zoo.rs`, run by
//! `examples/run_job`, the shirt from the demo human, native, this 2-core container), without the pass
//! and with 2 rings:
//! - `garment_turned` within 1%: 15 -> 32 of 35 (median 1.18 -> 0.59%, worst 4.32 -> 1.18%);
//!   openings within 1.5 on 28 both (held, they do not change); penetration 0 on every case; texture
//!   anisotropy median 1.220 -> 1.224, worst 1.618 -> 1.576; edge stretch p95 median 1.98 both, worst
//!   3.45 -> 3.53; p95 over median within 2 on 7 -> 6; the fitting stage 107 -> 156 ms median.
//! - Presets: the fox 2.81 -> 0.39% turned (the crumple where the sleeve meets the front leg, gone in
//!   the renders), the cow 1.37 -> 0.79%, the shirt over the cow's trousers 2.09 -> 0.98%; human to
//!   human 0 both. Texture anisotropy: cow 1.359 -> 1.345, fox 1.197 -> 1.211, the shirt over the
//!   trousers 1.374 -> 1.396; edge stretch spread (p95 over median): cow 1.95 -> 2.00, the shirt over
//!   the trousers 1.97 -> 2.04, fox 1.88 both.
//! - Why it is off: unfolding a crumple spreads its material, which the print then shows. A chest
//!   dab on the cow (`tests/it/texture_logo.rs`, brushed after the transfer, as in the app) keeps
//!   its region's anisotropy at 1.047 without the pass and 1.068 with it (the texture issue asks
//!   <= 1.05), and the cow preset's stretch spread goes past 2.
//! - `rings` 1, 2, 3: 24, 32, 34 zoo cases within 1% (worst 2.16, 1.18, 1.05%), anisotropy worst
//!   1.746, 1.576, 1.806; the dab 1.206, 1.068, 1.066; 3 rings untangled the shirt over the cow's
//!   trousers less (1.57% turned).
//! - The anchor (`SurfaceUntangleOptions::anchor`, what a slide costs) 0.1 (the body map's), 1, 3,
//!   10: 32 zoo cases within 1% at 0.1, 1 and 3; anisotropy worst 3.52, 1.58, 1.69 (0.1 lets the
//!   region slide far and shear the print: the cow preset 1.36 -> 1.57); the dab 1.085 (at 0.3),
//!   1.068, 1.056, 1.058.
//! - Rest shapes from the fitted garment's own triangles instead of the source's: 32 within 1%
//!   (worst 1.77%), the dab 1.054. Seeds only where a run of turned triangles meets a fold of the
//!   garment's own surface (a bridge over a hollow of the body left alone): 31, the dab 1.069.
//!   Capping the slide at 2 or 4 mean edges: the dab unchanged.
//! - Freeing the openings' vertices that a turned triangle touches (to unroll rolled hems): 33 within
//!   1%, but openings within 1.5 on 22 instead of 28. Holding the openings' first ring too: the cow
//!   1.05% turned, the fox 1.24%.
//! - Without setting the bridged-crease triangles aside, the region grew to 300-600 vertices (the
//!   cow: 13 turned triangles, 68 turned on the feet) and every opening came out warped (none within
//!   1.5) when they were free; held, the stretch spread stayed within 2 on 2 cases instead of 6
//!   (both at anchor 0.1). Lifting the moved vertices by their clearance goal instead of their height
//!   kept nothing on the cow and let the fox's sleeve into the body.
//! - Fitting again from the untangled garment brought crumples back and sheared the print (the cow
//!   preset's anisotropy 2.66).
//!
//! - (25 Dec, session 11, same zoo and build) Untangling the shape-transferred garment before the
//!   fitting as well, so the fitting's reference is unfolded: within 1% on 34 of 35 (median 0.33%,
//!   worst 1.05%), but openings within 1.5 on 26 (worst 3.60) and anisotropy worst 1.903; before the
//!   fitting only: 24 (worst 3.01%). Lifting the moved vertices by heights smoothed from the region's
//!   rim (harmonic, 200 Jacobi sweeps) instead of their own: 30 within 1% (worst 1.90%), anisotropy
//!   the same. Keeping the untangling only where the moved triangles' mean 3D anisotropy against the
//!   source does not grow: 17 within 1% (a crumple is a near-isometric fold, so unfolding it into the
//!   room the body gives it always stretches it).
//!
//! Next: let the fitting's drape take the untangled garment as its start and its rest, with the
//! material spread over a wider region (a pleat that stays outside), so the print is not sheared.

use glam::DVec3;

use crate::correspondence::surface_untangle::{self, Surface, SurfaceUntangleOptions};
use crate::fitting::CollisionSurface;
use crate::garment_metrics::{turned_over, turned_triangles};
use crate::mesh::Mesh;
use crate::topology::Topology;

/// What a slide costs: a slide by one mean rest edge costs this share of a mean triangle's least
/// energy (see the module's note for 0.1, 3 and 10).
const ANCHOR: f64 = 1.0;

/// What the pass did (in the garment's metrics entry, `untangling`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct GarmentUntangling {
    /// Triangles turned over against the body (SPEC's measure) before and after.
    pub turned_before: usize,
    pub turned_after: usize,
    /// Vertices that moved.
    pub moved: usize,
    /// Whether the untangled garment was kept (false: it turned no fewer triangles).
    pub kept: bool,
}

/// Untangles `positions`, the fitted `garment` (its source shape and triangles), over `body`; see
/// the module's note. `source_cosines` are the garment's `body_cosines` on the source body,
/// `surface` the fitting's collision surface (the body and the inner garments) and `min_height`
/// its least clearance.
pub fn untangle_garment(
    positions: &mut [DVec3],
    garment: &Mesh,
    source_cosines: &[f64],
    body: &Surface,
    surface: &CollisionSurface,
    rings: usize,
    min_height: f64,
) -> GarmentUntangling {
    let triangles = &garment.triangles;
    let turned = turned_triangles(source_cosines, positions, triangles, (body.mesh, body.bvh));
    let turned_before = turned.iter().filter(|&&t| t).count();
    let mut report = GarmentUntangling { turned_before, turned_after: turned_before, ..Default::default() };
    if turned_before == 0 || rings == 0 {
        return report;
    }
    let topology = Topology::new(garment);
    let (mut feet, heights): (Vec<DVec3>, Vec<f64>) = positions.iter().map(|&p| body.at(p).map_or((p, 0.0), |(foot, normal)| (foot, (p - foot).dot(normal)))).unzip();

    // Turned as the report counts it (the cosine against the nearest body face), on the feet.
    let face_normals = body.mesh.face_normals();
    let turned_on_feet = |p: &[DVec3], f: usize| -> bool {
        let [a, b, c] = triangles[f].map(|v| p[v as usize]);
        let normal = (b - a).cross(c - a).normalize_or_zero();
        let cosine = body.bvh.closest_point((a + b + c) / 3.0).map_or(0.0, |hit| normal.dot(face_normals[hit.point.face as usize]));
        turned_over(source_cosines[f], cosine)
    };
    let bridged: Vec<bool> = (0..triangles.len()).map(|f| !turned[f] && turned_on_feet(&feet, f)).collect();
    let counts = |p: &[DVec3], f: usize| !bridged[f] && turned_on_feet(p, f);

    let mut fixed = vec![false; positions.len()];
    for cycle in &topology.boundary_loops {
        for &v in cycle {
            fixed[v as usize] = true;
        }
    }
    for (f, t) in triangles.iter().enumerate() {
        if source_cosines[f] < -0.5 {
            for &v in t {
                fixed[v as usize] = true;
            }
        }
    }
    let start = feet.clone();
    let on = surface_untangle::Target { surface: *body, flipped: &counts };
    surface_untangle::untangle_on_surface(
        &mut feet,
        &garment.positions,
        triangles,
        &topology,
        &fixed,
        &on,
        &SurfaceUntangleOptions { rings, anchor: ANCHOR, ..Default::default() },
    );

    // A foot the pass put back on the body has moved by round-off only: a vertex moved when its foot
    // slid by more than a thousandth of the garment's mean edge.
    let mean_edge = topology.edges.iter().map(|e| garment.positions[e[0] as usize].distance(garment.positions[e[1] as usize])).sum::<f64>() / topology.edges.len().max(1) as f64;
    let still = 1e-3 * mean_edge;
    let moved: Vec<usize> = (0..positions.len()).filter(|&v| feet[v].distance_squared(start[v]) > still * still).collect();
    if moved.is_empty() {
        return report;
    }
    let mut untangled = positions.to_vec();
    for &v in &moved {
        untangled[v] = body.at(feet[v]).map_or(feet[v], |(foot, normal)| foot + normal * heights[v].max(min_height));
    }
    // Lifted into the body or an inner garment (a foot slid round a thin leg, lifted into the torso
    // beside it): out along the surface's normal.
    let lifted: Vec<DVec3> = moved.iter().map(|&v| untangled[v]).collect();
    for (&v, &height) in moved.iter().zip(&surface.signed_distances(&lifted)) {
        if height < min_height {
            if let Some(hit) = surface.closest(untangled[v], None) {
                untangled[v] = hit.position + hit.normal * min_height;
            }
        }
    }
    let turned_after = turned_triangles(source_cosines, &untangled, triangles, (body.mesh, body.bvh)).iter().filter(|&&t| t).count();
    if turned_after < turned_before {
        positions.copy_from_slice(&untangled);
        report = GarmentUntangling { turned_before, turned_after, moved: moved.len(), kept: true };
    }
    report
}
