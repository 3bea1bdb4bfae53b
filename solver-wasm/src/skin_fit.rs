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
use crate::garment_metrics::{signed_distances, winding_number};
use crate::mesh::Mesh;
use crate::pcg::SpdSolver;
use crate::preconditioner::PreconditionerKind;
use crate::shape_transfer::surface_normal;
use crate::skin::{skin_positions, BodyRig, VertexSkin};
use crate::sparse::Triplets;
use crate::topology::Topology;

/// Options of `fit_to_clips`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionFitOptions {
    /// Frames per clip (mid-interval times). Default 32 (16 until 13 Dec 2026: on the shirt moved onto
    /// the fox by the untangled correspondence, 16 left a frame of Run between two fitted ones at 2.2%
    /// penetration; 32 gives 1.4% at the worst of the test's frames, for about 0.4 s more).
    pub frames_per_clip: usize,
    /// Weight of `|w - w_initial|^2`, relative to the mean squared skinned position. Default 1e-4.
    pub regularization: f64,
    /// A target closer than this share of the body's diagonal to the posed body (or inside it) is
    /// pushed out to it. Default 0.004 (four times SPEC's penetration depth).
    pub margin_relative: f64,
    /// Weight of a pushed target against 1 for the others. Default 10.
    pub pushed_weight: f64,
    /// The largest rest offset `rest_offsets` applies, as a share of the diagonal. Default 0.035.
    pub max_offset_relative: f64,
    /// `rest_offsets` keeps every posed vertex this share of the diagonal outside the posed body.
    /// Default 0.002 (twice SPEC's penetration depth).
    pub offset_margin_relative: f64,
    /// Rounds of `rest_offsets`. Default 24.
    pub offset_rounds: usize,
    /// Weight `mu` of the offsets' membrane energy `sum_edges |o_u - o_v|^2` in `rest_offsets`, against
    /// 1 for a pose's half-space, in the first round of `rest_offsets`. Default 0.5.
    pub smoothness: f64,
    /// Each round of `rest_offsets` divides `smoothness` by this (a penalty method's growing penalty:
    /// the field first spreads smoothly, then meets the half-spaces more and more exactly). Default 1.2.
    pub penalty_growth: f64,
    /// `rest_offsets` keeps each posed vertex within `1 + far_ratio` times the farthest rest vertex's
    /// distance from the posed body. Default 0.25.
    pub far_ratio: f64,
    /// Weight of the rest pose's half-space in `rest_offsets` against 1 for a clip's. Default 100.
    pub rest_weight: f64,
    /// The last rounds of `rest_offsets` that meet the half-spaces still violated vertex by vertex
    /// (least-norm steps) instead of solving the smooth field. Default 2.
    pub polish_rounds: usize,
    /// At most this many poses per clip for `rest_offsets` (key times and midpoints). Default 128.
    pub max_frames_per_clip: usize,
}

impl Default for MotionFitOptions {
    fn default() -> Self {
        MotionFitOptions {
            frames_per_clip: 32,
            regularization: 1e-4,
            margin_relative: 0.004,
            pushed_weight: 10.0,
            max_offset_relative: 0.035,
            offset_margin_relative: 0.002,
            offset_rounds: 24,
            smoothness: 0.5,
            penalty_growth: 1.2,
            far_ratio: 0.25,
            rest_weight: 100.0,
            polish_rounds: 2,
            max_frames_per_clip: 128,
        }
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
        let initial_w: Vec<f64> =
            candidates.iter().map(|&j| (0..4).filter(|&k| initial.joints[v][k] == j && initial.weights[v][k] > 0.0).map(|k| initial.weights[v][k] as f64).sum()).collect();
        let scale = targets.iter().map(|t| t.length_squared()).sum::<f64>() / targets.len() as f64;
        let lambda = options.regularization * scale.max(f64::MIN_POSITIVE) * frames.len() as f64;
        let residual = |w: &[f64]| -> f64 { (0..frames.len()).map(|f| (0..m).map(|k| columns[k][f] * w[k]).sum::<DVec3>().distance_squared(targets[f])).sum() };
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
        let (joints, weights) =
            VertexSkin::strongest_four(&mut influences).ok_or_else(|| Error::NonFinite { what: format!("motion fit: garment vertex {v} lost every weight ({w:?})") })?;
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

/// Where the rest offsets come from and how well they did.
#[derive(Debug, Clone)]
pub struct RestOffsets {
    /// #Vg rigged rest positions: the garment moved by its offsets.
    pub positions: Vec<DVec3>,
    /// The largest offset, in the body's units.
    pub max: f64,
    /// Vertices that moved.
    pub vertices: usize,
    /// Body poses the offsets were solved over (the rest pose, every key time of every clip and the
    /// midpoints between keys).
    pub frames: usize,
    /// Rounds of (half-spaces, field solve) run.
    pub rounds: usize,
    /// (vertex, frame) pairs still closer than the margin to the posed body (or inside it) after the
    /// last round.
    pub remaining: usize,
    /// Vertices whose offsets were shortened so that no triangle turns over (`keep_orientation`).
    pub held_back: usize,
}

/// Keeps every opening of the garment (`positions` / `triangles`, its boundary loops) as flat as it
/// is when its vertices move by `offsets` (#Vg): along the normal of the opening's best-fit plane,
/// each vertex of the loop takes the loop's mean offset, so the loop moves out of its plane as a
/// whole; in the plane (widening the opening away from the body) each keeps its own. Without it the
/// rest offsets left the shirt's collar on the Fox 3 times less flat than the fitted one.
pub fn keep_hems_flat(positions: &[DVec3], triangles: &[[u32; 3]], offsets: &mut [DVec3]) {
    let mesh = crate::fitting::plain_mesh("garment", positions, triangles);
    for cycle in Topology::new(&mesh).boundary_loops.iter().filter(|c| c.len() >= 3) {
        let points: Vec<DVec3> = cycle.iter().map(|&v| positions[v as usize]).collect();
        let (_, normal) = crate::fitting::best_fit_plane(&points);
        let mean = cycle.iter().map(|&v| offsets[v as usize].dot(normal)).sum::<f64>() / cycle.len() as f64;
        for &v in cycle {
            let o = &mut offsets[v as usize];
            *o += normal * (mean - o.dot(normal));
        }
    }
}

/// Shortens the offsets of the garment vertices `which` that move into the rest body: `keep_hems_flat`
/// gives an opening's vertex the loop's mean offset along the loop's plane normal, which can take it
/// back under the body that its own offset kept it out of (a shirt's sleeve on the Fox, 0.0075 D
/// inside, once the crumple under it was untangled). Halved while inside, up to 30 times, then
/// dropped: the fitted position itself is outside.
///
/// # Errors
/// As `signed_distances`.
pub fn keep_outside(body: &Mesh, positions: &[DVec3], which: &[usize], offsets: &mut [DVec3]) -> Result<()> {
    if which.is_empty() {
        return Ok(());
    }
    let bvh = Bvh::new(body);
    let mut inside: Vec<usize> = which.to_vec();
    for halving in 0..=30 {
        let at: Vec<DVec3> = inside.iter().map(|&v| positions[v] + offsets[v]).collect();
        let distances = signed_distances(&at, body, &bvh)?;
        inside = inside.into_iter().zip(distances).filter(|&(_, d)| d < 0.0).map(|(v, _)| v).collect();
        if inside.is_empty() {
            break;
        }
        for &v in &inside {
            offsets[v] = if halving == 30 { DVec3::ZERO } else { offsets[v] * 0.5 };
        }
    }
    Ok(())
}

/// Shortens `offsets` (#Vg) until no triangle of the garment `positions` / `triangles` turns over or
/// collapses when its corners move by them: the offsets of a turned triangle's corners are halved,
/// and again while any triangle is turned; after 30 halvings (a billionth) a corner's offset is
/// dropped, which leaves a triangle whose corners are all dropped as it was. The rigged rest shape is what the file carries and
/// what the report measures, so its triangles face the way the fitted garment's do (the generality
/// issue found 68 of the shirt's 1,528 turned over on the Fox by the offsets alone). Returns the
/// vertices whose offsets were shortened.
pub fn keep_orientation(positions: &[DVec3], triangles: &[[u32; 3]], offsets: &mut [DVec3]) -> usize {
    let normal = |tri: &[u32; 3], offsets: &[DVec3]| {
        let [a, b, c] = tri.map(|v| positions[v as usize] + offsets.get(v as usize).copied().unwrap_or(DVec3::ZERO));
        (b - a).cross(c - a)
    };
    let rest: Vec<DVec3> = triangles.iter().map(|t| normal(t, &[])).collect();
    let mut halvings = vec![0u8; positions.len()];
    // ends: every round halves the offsets of a turned triangle's corners, a corner halved 30 times
    // drops its offset, and a triangle whose corners have none is the fitted one, not turned
    loop {
        // turned: the moved normal against the rest one; collapsed: under 1% of the rest area along it
        let turned: Vec<usize> =
            (0..triangles.len()).filter(|&f| rest[f].length_squared() > 0.0 && normal(&triangles[f], offsets).dot(rest[f]) <= 0.01 * rest[f].length_squared()).collect();
        if turned.is_empty() {
            break;
        }
        let mut touched = vec![false; positions.len()];
        for f in turned {
            for v in triangles[f] {
                touched[v as usize] = true;
            }
        }
        for (v, _) in touched.iter().enumerate().filter(|(_, t)| **t) {
            halvings[v] = halvings[v].saturating_add(1);
            offsets[v] = if halvings[v] > 30 { DVec3::ZERO } else { offsets[v] * 0.5 };
        }
    }
    halvings.iter().filter(|&&h| h > 0).count()
}

/// Where the body's own skinning folds its surface over the garment (an upper leg swinging into the
/// chest, the armpit closing), no convex weights keep the garment out. There the garment is moved at
/// rest by an offset field `o` (one vector per vertex), solved over every body pose of `pose_frames`.
/// Linear-blend skinning is affine in the rest position: `p_f(g + o) = p_f(g) + A_f o` with
/// `A_f = sum_k w_k L_kf` (`L_kf` the linear part of joint `k`'s skinning matrix at frame `f`), so
/// keeping the posed vertex `offset_margin_relative` outside the posed body at its closest point
/// (outward normal `n_f`, signed distance `d_f`) is, to first order, the half-space
/// `(A_f^T n_f) . o >= margin - d_f` in rest space. Likewise no vertex should fly off: `d_f <=
/// (1 + far_ratio)` times the farthest vertex's distance at rest, the opposite half-space (a vertex
/// whose blended joints lag behind the body, e.g. on the chest between two swinging legs, would
/// otherwise hang off it). Each round
/// 1. poses the garment at every frame and collects, for each vertex, the half-spaces of the poses
///    where it is within a quarter of the largest offset of a bound (the rest pose's weighted
///    `rest_weight` times);
/// 2. solves for the whole field at once (`smooth_offsets`): the violated half-spaces as squared
///    penalties, plus `mu` times the membrane energy `sum_edges |o_u - o_v|^2` and a small `|o|^2`,
///    `mu` starting at `smoothness` and divided by `penalty_growth` every round (a penalty method: the
///    early rounds spread a smooth bulge, the later ones meet the half-spaces ever more exactly). The
///    membrane term is why it does not crumple: a vertex pushed out drags its neighbours along instead
///    of shearing against them. Where the half-spaces of several poses cannot all hold (a vertex
///    squeezed between two body parts) the penalties balance them.
///
/// A half-space not met after a round is taken again, relative to the new offsets, so its target moves
/// out until it is met (as in an augmented Lagrangian method); re-linearising every round follows the
/// normals and closest points that change as the vertex moves. The last `polish_rounds` rounds meet
/// what is still violated vertex by vertex, by the least-norm step into each vertex's half-spaces
/// (`offset_step`). Offsets are capped at `max_offset_relative` of the diagonal.
///
/// Measured on the shirt moved onto the Fox (examples/rig_probe, 9 frames per clip, 1528 triangles):
/// vertex-by-vertex steps alone (with Laplacian sweeps between rounds) keep Run under 1.5% but turn
/// 130-160 triangles over; a fixed `mu` turns 20-40 over but leaves Run at 0.9-2.4%; this schedule
/// gives 1.1-1.4% in Run and turns 70-100 over, also with the shirt moved 0.5 out or 0.3 in.
///
/// # Errors
/// As `fit_to_clips`.
pub fn rest_offsets(body: &Mesh, body_rig: &BodyRig, positions: &[DVec3], triangles: &[[u32; 3]], skin: &VertexSkin, options: &MotionFitOptions) -> Result<RestOffsets> {
    let n = positions.len();
    if skin.len() != n {
        return Err(Error::input(format!("rest offsets: {} weights for {n} garment vertices", skin.len())));
    }
    let margin = options.offset_margin_relative * body.diagonal();
    let cap = options.max_offset_relative * body.diagonal();
    let frames = pose_frames(body_rig, options.max_frames_per_clip)?;
    let posed_bodies: Vec<(Mesh, Bvh)> = frames
        .iter()
        .map(|matrices| {
            let mut posed = body.clone();
            posed.positions = skin_positions(&body.positions, &body_rig.skin, matrices)?;
            let bvh = Bvh::new(&posed);
            Ok((posed, bvh))
        })
        .collect::<Result<_>>()?;
    let normals: Vec<(Vec<DVec3>, Vec<DVec3>)> = posed_bodies.iter().map(|(m, _)| (m.face_normals(), m.vertex_normals())).collect();
    let neighbours = vertex_neighbours(n, triangles);
    let mut offset = vec![DVec3::ZERO; n];
    // Half-spaces are taken from the poses where a vertex is within `band` of a bound; a vertex
    // farther than that from both in a pose is looked at again only once its offset has moved enough
    // to get there (`stretch`: the largest joint's Frobenius norm bounds how far a rest displacement
    // moves the posed vertex, and the distance to the body changes by at most that much).
    let band = 0.25 * cap;
    let closed = Topology::new(body).is_closed();
    let stretch: Vec<f64> = frames.iter().map(|m| m.iter().map(|x| DMat3::from_mat4(*x).to_cols_array().iter().map(|e| e * e).sum::<f64>().sqrt()).fold(0.0, f64::max)).collect();
    let mut last: Vec<Vec<(f64, DVec3)>> = vec![vec![(f64::NAN, DVec3::ZERO); n]; frames.len()];
    let mut limit = f64::INFINITY;
    let (mut rounds, mut remaining) = (0, 0);
    for round in 0..options.offset_rounds {
        rounds = round + 1;
        let mut constraints: Vec<Vec<(DVec3, f64, f64)>> = vec![Vec::new(); n];
        for (f, (((posed, bvh), matrices), (face_normals, vertex_normals))) in posed_bodies.iter().zip(&frames).zip(&normals).enumerate() {
            // (vertex, signed distance, outward normal, blended linear part) of the vertices this frame
            // needs: all at rest; elsewhere those that can have come within a band since last seen.
            let mut seen = Vec::new();
            for v in 0..n {
                let (d_last, o_last) = last[f][v];
                let reach = stretch[f] * offset[v].distance(o_last);
                if f > 0 && !d_last.is_nan() && d_last - reach >= margin + band && d_last + reach <= limit - band {
                    continue;
                }
                let rest = positions[v] + offset[v];
                let (mut moved, mut blend) = (DVec3::ZERO, DMat3::ZERO);
                for k in (0..4).filter(|&k| skin.weights[v][k] > 0.0) {
                    let m = matrices
                        .get(skin.joints[v][k] as usize)
                        .ok_or_else(|| Error::input(format!("rest offsets: vertex {v} names joint {} of {}", skin.joints[v][k], matrices.len())))?;
                    let w = f64::from(skin.weights[v][k]);
                    moved += m.transform_point3(rest) * w;
                    blend += DMat3::from_mat4(*m) * w;
                }
                let hit = bvh.closest_point(moved).ok_or_else(|| Error::input(format!("{}: the body has no triangles", body.name)))?;
                let tri = posed.triangles[hit.point.face as usize];
                let normal = surface_normal(face_normals[hit.point.face as usize], tri.map(|c| vertex_normals[c as usize]), hit.point.barycentric);
                // Inside as `garment_metrics::signed_distances` tells it (the SPEC figure's test).
                let inside = if closed { (moved - hit.position).dot(normal) < 0.0 } else { winding_number(moved, posed) > 0.5 };
                let d = if inside { -hit.distance } else { hit.distance };
                last[f][v] = (d, offset[v]);
                seen.push((v, d, normal, blend));
            }
            if f == 0 {
                // No vertex farther from the posed body than `1 + far_ratio` times the farthest at rest.
                limit = (1.0 + options.far_ratio) * seen.iter().map(|s| s.1).fold(0.0, f64::max);
            }
            for (v, d, normal, blend) in seen {
                let (near, far) = (d < margin + band, d > limit - band);
                let direction = blend.transpose() * normal;
                if (!near && !far) || direction.length_squared() == 0.0 {
                    continue;
                }
                if near {
                    constraints[v].push((direction, margin - d, if f == 0 { options.rest_weight } else { 1.0 }));
                }
                if far {
                    constraints[v].push((-direction, d - limit, 1.0));
                }
            }
        }
        remaining = constraints.iter().flatten().filter(|(_, b, _)| *b > 0.0).count();
        if remaining == 0 {
            break;
        }
        if round + options.polish_rounds < options.offset_rounds {
            let mu = options.smoothness / options.penalty_growth.powi(round as i32);
            offset = smooth_offsets(&offset, &constraints, &neighbours, mu, cap)?;
            continue;
        }
        // Polish: what the penalties left violated (shallow, mostly) is met vertex by vertex.
        for v in 0..n {
            if constraints[v].iter().any(|c| c.1 > 0.0) {
                let mut step = (offset[v] + offset_step(&constraints[v])).clamp_length_max(cap) - offset[v];
                // Capped, the step may no longer keep the rest pose out: that half-space comes first.
                if let Some(&(a, b, _)) = constraints[v].iter().find(|c| c.2 == options.rest_weight) {
                    if a.dot(step) < b {
                        step += a * ((b - a.dot(step)) / a.length_squared());
                    }
                }
                offset[v] = (offset[v] + step).clamp_length_max(cap);
            }
        }
    }
    let flat = offset.clone();
    keep_hems_flat(positions, triangles, &mut offset);
    let changed: Vec<usize> = (0..n).filter(|&v| offset[v] != flat[v]).collect();
    keep_outside(body, positions, &changed, &mut offset)?;
    let held_back = keep_orientation(positions, triangles, &mut offset);
    let moved: Vec<DVec3> = positions.iter().zip(&offset).map(|(p, o)| *p + *o).collect();
    let lengths: Vec<f64> = offset.iter().map(|o| o.length()).collect();
    Ok(RestOffsets {
        held_back,
        positions: moved,
        max: lengths.iter().copied().fold(0.0, f64::max),
        vertices: lengths.iter().filter(|&&l| l > 1e-9 * body.diagonal()).count(),
        frames: frames.len(),
        rounds,
        remaining,
    })
}

/// The step `x` into the half-spaces `a . x >= b` of `halfspaces` (`(a, b, weight)`): the minimiser
/// of `sum_i weight_i max(0, b_i - a_i . x)^2 + eps |x|^2` (`eps` 1e-6 of the mean `|a|^2`), by
/// Newton steps on the active set (the violated half-spaces; a 3 x 3 solve each, 30 at most). Where the
/// half-spaces meet this is their least-norm point to within `eps`; where they cannot all hold (a vertex
/// squeezed between two parts of the body in one pose) it balances the violations by weight, so the
/// rest pose, weighted up, is kept first.
fn offset_step(halfspaces: &[(DVec3, f64, f64)]) -> DVec3 {
    let eps = 1e-6 * halfspaces.iter().map(|(a, _, _)| a.length_squared()).sum::<f64>() / halfspaces.len().max(1) as f64;
    let mut x = DVec3::ZERO;
    let mut active: Vec<bool> = vec![false; halfspaces.len()];
    for _ in 0..30 {
        let now: Vec<bool> = halfspaces.iter().map(|(a, b, _)| a.dot(x) < *b).collect();
        if now == active {
            break;
        }
        active = now;
        let (mut h, mut g) = (DMat3::from_diagonal(DVec3::splat(eps)), DVec3::ZERO);
        for ((a, b, w), _) in halfspaces.iter().zip(&active).filter(|(_, &on)| on) {
            h += DMat3::from_cols(*a * a.x, *a * a.y, *a * a.z) * *w;
            g += *a * (*b * *w);
        }
        if h.determinant().abs() <= f64::MIN_POSITIVE {
            break;
        }
        x = h.inverse() * g;
    }
    x
}

/// The offset field of one round: `argmin_o mu sum_edges |o_u - o_v|^2 + eps sum_v |o_v|^2 + sum w_i
/// (a_i . o_v - b_i - a_i . c_v)^2` over the half-spaces `(a_i, b_i, w_i)` of each vertex `v` that are
/// violated now (`b_i > 0`; they were taken at the current offsets `c`), `eps` 1e-3; each offset then
/// capped at `cap`. One sparse SPD system of 3 #Vg unknowns (PCG, Cholesky-preconditioned, warm
/// started from `c`).
fn smooth_offsets(current: &[DVec3], constraints: &[Vec<(DVec3, f64, f64)>], neighbours: &[Vec<usize>], mu: f64, cap: f64) -> Result<Vec<DVec3>> {
    let n = current.len();
    let eps = 1e-3;
    let mut t = Triplets::with_capacity(3 * n, 3 * n, 3 * n * 12);
    let mut rhs = vec![0.0; 3 * n];
    for (u, around) in neighbours.iter().enumerate() {
        for &v in around {
            if u < v {
                for c in 0..3 {
                    t.push(3 * u + c, 3 * u + c, mu);
                    t.push(3 * v + c, 3 * v + c, mu);
                    t.push(3 * u + c, 3 * v + c, -mu);
                    t.push(3 * v + c, 3 * u + c, -mu);
                }
            }
        }
        for c in 0..3 {
            t.push(3 * u + c, 3 * u + c, eps);
        }
        for &(a, b, w) in constraints[u].iter().filter(|c| c.1 > 0.0) {
            let target = b + a.dot(current[u]);
            for r in 0..3 {
                for c in 0..3 {
                    t.push(3 * u + r, 3 * u + c, w * a[r] * a[c]);
                }
                rhs[3 * u + r] += w * target * a[r];
            }
        }
    }
    let matrix = t.to_csr("rest offsets")?;
    let solver = SpdSolver::new(matrix, PreconditionerKind::Cholesky)?.named("rest offsets");
    let warm: Vec<f64> = current.iter().flat_map(|o| o.to_array()).collect();
    let solution = solver.solve(&rhs, Some(&warm))?;
    Ok((0..n).map(|v| DVec3::new(solution.x[3 * v], solution.x[3 * v + 1], solution.x[3 * v + 2]).clamp_length_max(cap)).collect())
}

/// Each vertex's neighbours over the edges of `triangles`.
fn vertex_neighbours(n: usize, triangles: &[[u32; 3]]) -> Vec<Vec<usize>> {
    let mut neighbours = vec![Vec::new(); n];
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            if a < n && b < n && a != b && !neighbours[a].contains(&b) {
                neighbours[a].push(b);
                neighbours[b].push(a);
            }
        }
    }
    neighbours
}

/// Skinning matrices of the rest pose and, per clip, every key time and the midpoint between
/// consecutive keys (at most `max_per_clip` per clip, evenly subsampled): between two keys every
/// channel interpolates, so a pose sampled anywhere lies between two of these.
fn pose_frames(body_rig: &BodyRig, max_per_clip: usize) -> Result<Vec<Vec<DMat4>>> {
    let rig = &body_rig.rig;
    let mut frames: Vec<Vec<DMat4>> = vec![rig.skinning_matrices(None, 0.0)?];
    for (c, clip) in rig.clips.iter().enumerate() {
        let mut keys: Vec<f64> = clip.channels.iter().flat_map(|ch| ch.times.iter().map(|&t| f64::from(t))).collect();
        keys.push(0.0);
        keys.sort_by(f64::total_cmp);
        keys.dedup_by(|a, b| (*a - *b).abs() <= 1e-6);
        let mut times: Vec<f64> = Vec::with_capacity(2 * keys.len());
        for (k, &t) in keys.iter().enumerate() {
            times.push(t);
            if let Some(&next) = keys.get(k + 1) {
                times.push(0.5 * (t + next));
            }
        }
        let step = times.len().div_ceil(max_per_clip.max(1)).max(1);
        for t in times.into_iter().step_by(step) {
            frames.push(rig.skinning_matrices(Some(c), t)?);
        }
    }
    Ok(frames)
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
