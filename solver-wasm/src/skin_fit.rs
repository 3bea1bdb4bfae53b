//! Garment skin weights refined against the body's own motion (example-based skinning).
//!
//! Why: closest-point weights (`skin_weights`) move a garment vertex with the blend of its body
//! triangle's weights, but the body's posed surface is the blend of its corners' *posed positions*;
//! linear-blend skinning is bilinear in weights and positions, so the two differ by a term that grows
//! with the triangle's size and the spread of its corners' weights. On the low-poly Fox (triangles
//! of 5-10 units, shirt clearance 0.04-7 units, median 1.8) that term pushed 9% of the shirt's
//! vertices more than 0.001 D inside the body at frames of the Run clip (measured with
//! `rig_probe`, pure closest-point weights; inpainting changes it by under 1%).
//!
//! What: for each garment vertex `g` with rest closest point `c` on body triangle `t`, the motion
//! it should have at frame `f` is `T_f = c_f + R_f (g - c)`: `c_f` the same barycentric point of the
//! posed triangle and `R_f` the rotation of the triangle's frame (edge, normal). The weights are the
//! convex combination (>= 0, sum 1) of the candidate joints (those of the triangle's corners, of
//! the initial weights, and of the posed triangles a target was pushed out of) whose skinned positions `sum_j w_j S_jf g` best match `T_f` in least squares
//! over the frames (a target that lands inside the posed body, where the body's own skinning folds
//! its surface over the garment, is first pushed out to `margin_relative` outside it and counts
//! `pushed_weight` times), plus `regularization` times the squared distance to the initial weights (which
//! settles joints that move alike). The frames are the rest pose and `frames_per_clip` evenly spaced
//! mid-interval times of every clip; with no clip the initial weights are kept. Solved per vertex by
//! projected gradient on the simplex (a few to a few dozen unknowns), then again on its 4 strongest joints, as
//! James and Twigg (2005) and Le and Deng (2012) fit weights to example poses.

use glam::{DMat3, DMat4, DVec3};

use crate::bvh::Bvh;
use crate::error::{Error, Result};
use crate::garment_metrics::signed_distances;
use crate::mesh::Mesh;
use crate::shape_transfer::surface_normal;
use crate::skin::{skin_positions, BodyRig, VertexSkin};

/// Options of `fit_to_clips`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionFitOptions {
    /// Frames per clip (mid-interval times). Default 16.
    pub frames_per_clip: usize,
    /// Weight of `|w - w_initial|^2`, relative to the mean squared skinned position. Default 1e-4.
    pub regularization: f64,
    /// A target closer than this share of the body's diagonal to the posed body (or inside it) is
    /// pushed out to it. Default 0.004 (four times SPEC's penetration depth).
    pub margin_relative: f64,
    /// Weight of a pushed target against 1 for the others. Default 10.
    pub pushed_weight: f64,
    /// The largest rest offset `clearance_offsets` applies, as a share of the diagonal. Default 0.03.
    pub max_offset_relative: f64,
}

impl Default for MotionFitOptions {
    fn default() -> Self {
        MotionFitOptions { frames_per_clip: 16, regularization: 1e-4, margin_relative: 0.004, pushed_weight: 10.0, max_offset_relative: 0.03 }
    }
}

/// The refined weights and how far the skinned garment is from the motion it should follow.
#[derive(Debug, Clone)]
pub struct MotionFit {
    pub skin: VertexSkin,
    /// RMS over vertices and frames of `|skinned - T_f|` with the initial weights.
    pub rms_before: f64,
    /// The same with the refined weights.
    pub rms_after: f64,
    /// Frames fitted.
    pub frames: usize,
    /// (vertex, frame) targets that were inside the posed body and pushed out.
    pub pushed_targets: usize,
}

/// Refines `initial` (#Vg) for the garment `positions` (#Vg) on `body` (with its `bvh`) against
/// the rest pose and every clip of `body_rig`.

///
/// # Errors
/// `Error::Input` when sizes do not match; `Error::NonFinite` for a pose or weight that is not finite.
pub fn fit_to_clips(body: &Mesh, body_rig: &BodyRig, bvh: &Bvh, positions: &[DVec3], initial: &VertexSkin, options: &MotionFitOptions) -> Result<MotionFit> {
    let n = positions.len();
    if initial.len() != n {
        return Err(Error::input(format!("motion fit: {} weights for {n} garment vertices", initial.len())));
    }
    let frames = fit_frames(body_rig, options)?;
    if frames.len() == 1 {
        return Ok(MotionFit { skin: initial.clone(), rms_before: 0.0, rms_after: 0.0, frames: 1, pushed_targets: 0 });
    }
    let posed_bodies: Vec<Vec<DVec3>> = frames.iter().map(|m| skin_positions(&body.positions, &body_rig.skin, m)).collect::<Result<_>>()?;

    // Targets: each vertex on its rest triangle, moved rigidly with it; where that lands inside the
    // posed body (a fold of the body's own skinning), pushed out to `margin` outside it and weighted up.
    let hits: Vec<_> = positions.iter().map(|&g| bvh.closest_point(g).ok_or_else(|| Error::input(format!("{}: the body has no triangles", body.name)))).collect::<Result<_>>()?;
    let margin = options.margin_relative * body.diagonal();
    let mut targets = vec![Vec::with_capacity(frames.len()); n];
    let mut frame_weight = vec![Vec::with_capacity(frames.len()); n];
    let mut pushed = 0usize;
    // Joints of the posed triangles a vertex was pushed out of: the body part that moved over it
    // (a swinging leg) is one the vertex may need to follow.
    let mut extra_joints: Vec<Vec<u16>> = vec![Vec::new(); n];
    for posed in &posed_bodies {
        let mut posed_mesh = body.clone();
        posed_mesh.positions = posed.clone();
        let posed_bvh = Bvh::new(&posed_mesh);
        let ideal: Vec<DVec3> = positions
            .iter()
            .zip(&hits)
            .map(|(&g, hit)| {
                let tri = body.triangles[hit.point.face as usize].map(|c| c as usize);
                let b = hit.point.barycentric;
                let corners = tri.map(|c| posed[c]);
                let on_surface = corners[0] * b[0] + corners[1] * b[1] + corners[2] * b[2];
                let rotation = match (triangle_frame(tri.map(|c| body.positions[c])), triangle_frame(corners)) {
                    (Some(rest), Some(posed)) => posed * rest.transpose(),
                    _ => DMat3::IDENTITY,
                };
                on_surface + rotation * (g - hit.position)
            })
            .collect();
        let signed = signed_distances(&ideal, &posed_mesh, &posed_bvh)?;
        let face_normals = posed_mesh.face_normals();
        let vertex_normals = posed_mesh.vertex_normals();
        for v in 0..n {
            let (mut target, mut weight) = (ideal[v], 1.0);
            if signed[v] < margin {
                if let Some(hit) = posed_bvh.closest_point(ideal[v]) {
                    let tri = posed_mesh.triangles[hit.point.face as usize];
                    let normal = surface_normal(face_normals[hit.point.face as usize], tri.map(|c| vertex_normals[c as usize]), hit.point.barycentric);
                    target = hit.position + normal * margin;
                    weight = options.pushed_weight;
                    pushed += 1;
                    for &c in &tri {
                        let (joints, weights) = (&body_rig.skin.joints[c as usize], &body_rig.skin.weights[c as usize]);
                        for k in 0..4 {
                            if weights[k] > 0.0 && !extra_joints[v].contains(&joints[k]) {
                                extra_joints[v].push(joints[k]);
                            }
                        }
                    }
                }
            }
            targets[v].push(target);
            frame_weight[v].push(weight);
        }
    }

    let mut skin = VertexSkin::default();
    let (mut before, mut after) = (0.0, 0.0);
    for (v, &g) in positions.iter().enumerate() {
        let tri = body.triangles[hits[v].point.face as usize].map(|c| c as usize);
        let (targets, frame_weight) = (&targets[v], &frame_weight[v]);
        // Candidate joints: the corners' and the initial weights'.
        let mut candidates: Vec<u16> = Vec::new();
        for source in tri.iter().map(|&c| (&body_rig.skin.joints[c], &body_rig.skin.weights[c])).chain(std::iter::once((&initial.joints[v], &initial.weights[v]))) {
            for k in 0..4 {
                if source.1[k] > 0.0 && !candidates.contains(&source.0[k]) {
                    candidates.push(source.0[k]);
                }
            }
        }
        for &j in &extra_joints[v] {
            if !candidates.contains(&j) {
                candidates.push(j);
            }
        }
        let m = candidates.len();
        // A (3F x m) and the targets (3F), as columns of points per frame.
        let mut columns: Vec<Vec<DVec3>> = vec![Vec::with_capacity(frames.len()); m];
        for (f, matrices) in frames.iter().enumerate() {
            for (k, &j) in candidates.iter().enumerate() {
                let matrix = matrices.get(j as usize).ok_or_else(|| Error::internal(format!("motion fit: joint {j} past the rig's {}", matrices.len())))?;
                // Frame weights enter as sqrt on both sides of the least squares.
                columns[k].push(matrix.transform_point3(g) * frame_weight[f].sqrt());
            }
        }
        let targets: Vec<DVec3> = targets.iter().zip(frame_weight).map(|(t, w)| *t * w.sqrt()).collect();
        let initial_w: Vec<f64> = candidates
            .iter()
            .map(|&j| (0..4).filter(|&k| initial.joints[v][k] == j && initial.weights[v][k] > 0.0).map(|k| initial.weights[v][k] as f64).sum())
            .collect();
        let scale = targets.iter().map(|t| t.length_squared()).sum::<f64>() / targets.len() as f64;
        let lambda = options.regularization * scale.max(f64::MIN_POSITIVE) * frames.len() as f64;
        let residual = |w: &[f64]| -> f64 {
            (0..frames.len()).map(|f| (0..m).map(|k| columns[k][f] * w[k]).sum::<DVec3>().distance_squared(targets[f])).sum()
        };
        before += residual(&initial_w);
        let mut w = simplex_least_squares(&columns, &targets, &initial_w, lambda, &(0..m).collect::<Vec<_>>());
        // Four strongest, solved again on those alone.
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&a, &b| w[b].total_cmp(&w[a]));
        order.truncate(4);
        if m > 4 {
            w = simplex_least_squares(&columns, &targets, &initial_w, lambda, &order);
        }
        after += residual(&w);
        let mut influences: Vec<(u16, f64)> = candidates.iter().zip(&w).map(|(&j, &x)| (j, x)).collect();
        let (joints, weights) = VertexSkin::strongest_four(&mut influences)
            .ok_or_else(|| Error::NonFinite { what: format!("motion fit: garment vertex {v} lost every weight ({w:?})") })?;
        skin.joints.push(joints);
        skin.weights.push(weights);
    }
    let count = (n * frames.len()).max(1) as f64;
    Ok(MotionFit { skin, rms_before: (before / count).sqrt(), rms_after: (after / count).sqrt(), frames: frames.len(), pushed_targets: pushed })
}

/// Skinning matrices of the rest pose and of `frames_per_clip` mid-interval times of every clip.
fn fit_frames(body_rig: &BodyRig, options: &MotionFitOptions) -> Result<Vec<Vec<DMat4>>> {
    let rig = &body_rig.rig;
    let mut frames: Vec<Vec<DMat4>> = vec![rig.skinning_matrices(None, 0.0)?];
    for (c, clip) in rig.clips.iter().enumerate() {
        for k in 0..options.frames_per_clip {
            frames.push(rig.skinning_matrices(Some(c), clip.duration * (k as f64 + 0.5) / options.frames_per_clip as f64)?);
        }
    }
    Ok(frames)
}

/// Where the body's own skinning folds its surface over the garment, no weights keep the garment out
/// (the fitted targets above are pushed out, but linear blending cannot follow them all): those
/// vertices are moved out at rest, along the body's normal at their closest point, by the deepest
/// they go inside the posed body at any fitted frame plus `margin_relative`, at most
/// `max_offset_relative` of the diagonal; the offsets are then spread to the neighbours (two passes
/// of `max(own, half the neighbours' mean)`) so the garment bulges smoothly rather than in spikes.
/// Returns the moved positions (#Vg), the largest offset and how many vertices moved.
///
/// # Errors
/// As `fit_to_clips`.
pub fn clearance_offsets(body: &Mesh, body_rig: &BodyRig, bvh: &Bvh, positions: &[DVec3], triangles: &[[u32; 3]], skin: &VertexSkin, options: &MotionFitOptions) -> Result<(Vec<DVec3>, f64, usize)> {
    let n = positions.len();
    let margin = options.margin_relative * body.diagonal();
    let cap = options.max_offset_relative * body.diagonal();
    let mut need = vec![0.0f64; n];
    for matrices in fit_frames(body_rig, options)? {
        let mut posed = body.clone();
        posed.positions = skin_positions(&body.positions, &body_rig.skin, &matrices)?;
        let posed_bvh = Bvh::new(&posed);
        let moved = skin_positions(positions, skin, &matrices)?;
        for (v, d) in signed_distances(&moved, &posed, &posed_bvh)?.into_iter().enumerate() {
            if d < 0.0 {
                need[v] = need[v].max((margin - d).min(cap));
            }
        }
    }
    let mut neighbours = vec![Vec::new(); n];
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            if a < n && b < n && !neighbours[a].contains(&b) {
                neighbours[a].push(b);
                neighbours[b].push(a);
            }
        }
    }
    for _ in 0..2 {
        need = (0..n)
            .map(|v| {
                let around = &neighbours[v];
                let mean = if around.is_empty() { 0.0 } else { around.iter().map(|&u| need[u]).sum::<f64>() / around.len() as f64 };
                need[v].max(0.5 * mean)
            })
            .collect();
    }
    let face_normals = body.face_normals();
    let vertex_normals = body.vertex_normals();
    let mut out = positions.to_vec();
    let mut count = 0;
    for v in 0..n {
        if need[v] > 0.0 {
            let hit = bvh.closest_point(positions[v]).ok_or_else(|| Error::input(format!("{}: the body has no triangles", body.name)))?;
            let tri = body.triangles[hit.point.face as usize];
            let normal = surface_normal(face_normals[hit.point.face as usize], tri.map(|c| vertex_normals[c as usize]), hit.point.barycentric);
            out[v] += normal * need[v];
            count += 1;
        }
    }
    Ok((out, need.iter().copied().fold(0.0, f64::max), count))
}

/// Orthonormal frame (first edge, in-plane perpendicular, normal) of a triangle; `None` if degenerate.
fn triangle_frame([a, b, c]: [DVec3; 3]) -> Option<DMat3> {
    let e = (b - a).try_normalize()?;
    let n = (b - a).cross(c - a).try_normalize()?;
    Some(DMat3::from_cols(e, n.cross(e), n))
}

/// `argmin sum_f |sum_k w_k columns[k][f] - targets[f]|^2 + lambda |w - prior|^2` over `w >= 0`,
/// `sum w = 1`, with `w` zero outside `support`, by projected gradient (step `1 / L`, `L` a
/// Gershgorin bound on the Hessian).
fn simplex_least_squares(columns: &[Vec<DVec3>], targets: &[DVec3], prior: &[f64], lambda: f64, support: &[usize]) -> Vec<f64> {
    let m = columns.len();
    let s = support.len();
    let mut h = vec![vec![0.0; s]; s];
    let mut q = vec![0.0; s];
    for (a, &i) in support.iter().enumerate() {
        for (b, &j) in support.iter().enumerate() {
            h[a][b] = columns[i].iter().zip(&columns[j]).map(|(x, y)| x.dot(*y)).sum::<f64>();
        }
        h[a][a] += lambda;
        q[a] = columns[i].iter().zip(targets).map(|(x, t)| x.dot(*t)).sum::<f64>() + lambda * prior[i];
    }
    let lipschitz = h.iter().map(|row| row.iter().map(|x| x.abs()).sum::<f64>()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let prior_mass: f64 = support.iter().map(|&i| prior[i]).sum();
    let mut w: Vec<f64> = if prior_mass > 0.0 { support.iter().map(|&i| prior[i] / prior_mass).collect() } else { vec![1.0 / s as f64; s] };
    for _ in 0..400 {
        let step: Vec<f64> = (0..s).map(|a| w[a] - ((0..s).map(|b| h[a][b] * w[b]).sum::<f64>() - q[a]) / lipschitz).collect();
        w = project_to_simplex(&step);
    }
    let mut full = vec![0.0; m];
    for (a, &i) in support.iter().enumerate() {
        full[i] = w[a];
    }
    full
}

/// Euclidean projection onto `{x >= 0, sum x = 1}` (sort and threshold).
fn project_to_simplex(y: &[f64]) -> Vec<f64> {
    let mut sorted = y.to_vec();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let mut cumulative = 0.0;
    let mut theta = 0.0;
    for (k, &value) in sorted.iter().enumerate() {
        cumulative += value;
        let t = (cumulative - 1.0) / (k + 1) as f64;
        if value - t > 0.0 {
            theta = t;
        }
    }
    y.iter().map(|&x| (x - theta).max(0.0)).collect()
}
