//! The rigging stage, after a transfer onto a skinned target: the garments' skin weights
//! (`skin_weights`, then refined against the body's clips by `skin_fit`), and how the rigged garments follow the body at sampled frames of every clip
//! (the SPEC section 5 penetration figure on the skinned meshes, and the farthest garment vertex from
//! the posed body), for the report's `rigging` section.

use glam::DVec3;
use serde::Serialize;
use serde_json::{json, Value};

use crate::bvh::Bvh;
use crate::error::{Error, Result};
use crate::garment_metrics::signed_distances;
use crate::mesh::Mesh;
use crate::skin::{skin_positions, BodyRig, VertexSkin};
use crate::skin_fit::{fit_to_clips, rest_offsets, MotionFit, MotionFitOptions};
use crate::skin_weights::{garment_skin, GarmentSkin, GarmentSkinOptions};

/// Frames sampled per clip for the report (first and last key included).
pub const REPORT_FRAMES_PER_CLIP: usize = 9;

/// The garments and the body at one pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseFigures {
    /// Clip name, or "rest".
    pub clip: String,
    pub time_s: f64,
    /// Per garment: share of vertices deeper than `0.001 D` inside the posed body (`D` its diagonal).
    pub penetration_rate: Vec<f64>,
    /// Per garment: the largest distance of a vertex to the posed body, in the body's units.
    pub max_distance: Vec<f64>,
}

/// The body and garments (#Vg positions with their weights) posed at `time_s` of `clip` (`None`:
/// rest), and their figures.
///
/// # Errors
/// `Error::Input` for a clip out of range or weights that do not match; `Error::NonFinite` for a
/// pose that comes out non-finite.
pub fn pose_figures(body: &Mesh, body_rig: &BodyRig, garments: &[(&[DVec3], &VertexSkin)], clip: Option<usize>, time_s: f64) -> Result<(PoseFigures, Vec<Vec<DVec3>>)> {
    let matrices = body_rig.rig.skinning_matrices(clip, time_s)?;
    let mut posed_body = body.clone();
    posed_body.positions = skin_positions(&body.positions, &body_rig.skin, &matrices)?;
    let clip_name = clip.and_then(|c| body_rig.rig.clips.get(c)).map_or_else(|| "rest".to_owned(), |c| c.name.clone());
    if let Some(v) = posed_body.positions.iter().position(|p| !p.is_finite()) {
        return Err(Error::NonFinite { what: format!("{}: posed body vertex {v} at {time_s} s of '{clip_name}'", body.name) });
    }
    let bvh = Bvh::new(&posed_body);
    let threshold = -0.001 * posed_body.diagonal();
    let mut figures = PoseFigures { clip: clip_name, time_s, penetration_rate: Vec::new(), max_distance: Vec::new() };
    let mut posed = Vec::with_capacity(garments.len());
    for (positions, skin) in garments {
        let moved = skin_positions(positions, skin, &matrices)?;
        let signed = signed_distances(&moved, &posed_body, &bvh)?;
        figures.penetration_rate.push(signed.iter().filter(|&&d| d < threshold).count() as f64 / signed.len().max(1) as f64);
        figures.max_distance.push(signed.iter().map(|d| d.abs()).fold(0.0, f64::max));
        posed.push(moved);
    }
    Ok((figures, posed))
}

/// `frames` evenly spaced times over `[0, duration]` (one frame, 0, for a still clip).
pub fn sampled_times(duration_s: f64, frames: usize) -> Vec<f64> {
    if frames <= 1 || duration_s <= 0.0 {
        return vec![0.0];
    }
    (0..frames).map(|k| duration_s * k as f64 / (frames - 1) as f64).collect()
}

/// The rigged garments and the report's `rigging` section.
#[derive(Debug, Clone)]
pub struct RiggedGarments {
    /// Per garment (job order): the closest-point and inpainted weights, and why.
    pub skins: Vec<GarmentSkin>,
    /// Per garment: the weights refined against the body's clips (`skin_fit`): the ones to use.
    pub fitted: Vec<MotionFit>,
    /// Per garment: the rigged rest positions (#Vg): the fitted garment, moved out where the body's
    /// skinning folds over it (`skin_fit::rest_offsets`).
    pub positions: Vec<Vec<DVec3>>,
    pub report: Value,
}

/// Weights for every fitted garment (`positions` #Vg, `triangles`) on the skinned `body`, and the
/// figures at the rest pose and at `REPORT_FRAMES_PER_CLIP` frames of each clip.
///
/// # Errors
/// As `garment_skin` and `pose_figures`.
pub fn rig_garments(body: &Mesh, body_rig: &BodyRig, garments: &[(&[DVec3], &[[u32; 3]])], names: &[String]) -> Result<RiggedGarments> {
    let bvh = Bvh::new(body);
    let options = GarmentSkinOptions::default();
    let fit_options = MotionFitOptions::default();
    let (mut skins, mut fitted, mut positions, mut offsets) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (p, t) in garments {
        let first = garment_skin(body, &bvh, &body_rig.skin, p, t, &options)?;
        let first_fit = fit_to_clips(body, body_rig, &bvh, p, &first.skin, &fit_options)?;
        // Where the body folds over the garment, move it out at rest (solved over every key pose).
        let offset = rest_offsets(body, body_rig, p, t, &first_fit.skin, &fit_options)?;
        skins.push(first);
        fitted.push(first_fit);
        positions.push(offset.positions.clone());
        offsets.push(offset);
    }
    let posed_inputs: Vec<(&[DVec3], &VertexSkin)> = positions.iter().zip(&fitted).map(|(p, s)| (p.as_slice(), &s.skin)).collect();
    let (rest, _) = pose_figures(body, body_rig, &posed_inputs, None, 0.0)?;
    let mut clips = Vec::new();
    for (c, clip) in body_rig.rig.clips.iter().enumerate() {
        let mut frames = Vec::new();
        for t in sampled_times(clip.duration, REPORT_FRAMES_PER_CLIP) {
            frames.push(pose_figures(body, body_rig, &posed_inputs, Some(c), t)?.0);
        }
        let worst = |f: &dyn Fn(&PoseFigures) -> &Vec<f64>| -> Vec<f64> { (0..garments.len()).map(|g| frames.iter().map(|p| f(p)[g]).fold(0.0, f64::max)).collect() };
        clips.push(json!({
            "name": clip.name,
            "duration_s": clip.duration,
            "frames_sampled": frames.len(),
            "worst_penetration_rate": worst(&|p| &p.penetration_rate),
            "worst_max_distance": worst(&|p| &p.max_distance),
        }));
    }
    let garment_entries: Vec<Value> = skins
        .iter()
        .zip(&fitted)
        .zip(&offsets)
        .zip(names)
        .map(|(((s, fit), offset), name)| {
            json!({
                "garment": name,
                "vertices": s.skin.len(),
                "inpainted": s.inpainted.iter().filter(|&&i| i).count(),
                "far_from_body": s.far,
                "normal_disagrees": s.normal_disagrees,
                "closest_point_jumps": s.jumps,
                "max_influences": fit.skin.weights.iter().map(|w| w.iter().filter(|&&x| x > 0.0).count()).max().unwrap_or(0),
                "rest_offset": { "vertices": offset.vertices, "max": offset.max, "frames": offset.frames, "rounds": offset.rounds, "remaining": offset.remaining, "held_back": offset.held_back },
                "motion_fit": { "frames": fit.frames, "rms_before": fit.rms_before, "rms_after": fit.rms_after },
            })
        })
        .collect();
    let report = json!({
        "joints": body_rig.rig.joints.len(),
        "skin": body_rig.rig.skin_name,
        "garments": garment_entries,
        "rest": { "penetration_rate": rest.penetration_rate, "max_distance": rest.max_distance },
        "clips": clips,
        "warnings": body_rig.warnings,
    });
    Ok(RiggedGarments { skins, fitted, positions, report })
}
