//! The job file (`*.job.json`, SPEC section 2, version 1): parsed strictly, so a typo is an error
//! that names the key rather than a silently ignored option.
//!
//! Defaults of the optional keys: `markers`, `loops`, `texture_weights` empty; `options` all default
//! (`JobOptions`); a loop's `measure` is `geodesic`; a garment's `texture` is none.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::correspondence::CorrespondenceOptions;
use crate::error::{Error, Result};
use crate::geodesic::LoopMeasure;
use crate::scale_field::ScaleEnergy;
use crate::texture::TextureOptions;

/// A mesh reference: a path relative to the job file, a URL, or a data URI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshRef {
    pub uri: String,
}

/// A garment: its mesh and optional texture (a file, a data URI, or a built-in name).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GarmentRef {
    pub uri: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub texture: Option<String>,
}

/// A marker pair in each model's own coordinates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerPair {
    pub source: [f64; 3],
    pub target: [f64; 3],
    /// Optional label ("left hand"), kept for the app.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
}

/// A loop pair: ordered points on each body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopPair {
    pub name: String,
    pub source: Vec<[f64; 3]>,
    pub target: Vec<[f64; 3]>,
    #[serde(default)]
    pub measure: LoopMeasure,
}

/// A texture-weight brush dab in garment space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightDab {
    pub garment: usize,
    pub center: [f64; 3],
    pub radius: f64,
    pub weight: f64,
}

/// Solver options; each has a documented default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct JobOptions {
    /// How the loop ratios spread (default harmonic).
    pub scale_energy: ScaleEnergy,
    pub correspondence: CorrespondenceOptions,
    /// The texture stage: `mode` (`keep_world_size` | `scale_with_garment`, default keep), `iterations`
    /// (default 200), `tolerance` (default 1e-5), `damping` (default 0.01); see `texture.rs`.
    pub texture: TextureOptions,
}

/// A whole job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Job {
    pub version: u32,
    pub source_body: MeshRef,
    pub garments: Vec<GarmentRef>,
    pub target_body: MeshRef,
    #[serde(default)]
    pub markers: Vec<MarkerPair>,
    #[serde(default)]
    pub loops: Vec<LoopPair>,
    #[serde(default)]
    pub texture_weights: Vec<WeightDab>,
    #[serde(default)]
    pub options: JobOptions,
}

impl Job {
    /// Parses and checks a job file's text; `name` is used in messages.
    ///
    /// # Errors
    /// `Error::Input` naming the file and the problem: invalid JSON, an unknown key (named), a wrong
    /// type, an unsupported version, no garments, a non-finite point, a loop with one side missing, a
    /// dab out of range.
    pub fn parse(text: &str, name: &str) -> Result<Job> {
        let job: Job = serde_json::from_str(text).map_err(|e| Error::input(format!("{name}: {}", describe(&e))))?;
        job.check(name)?;
        Ok(job)
    }

    fn check(&self, name: &str) -> Result<()> {
        if self.version != 1 {
            return Err(Error::input(format!("{name}: job version {} is not supported (this build reads version 1)", self.version)));
        }
        if self.garments.is_empty() {
            return Err(Error::input(format!("{name}: \"garments\" is empty: name at least one garment")));
        }
        let finite = |p: &[f64; 3]| p.iter().all(|v| v.is_finite());
        for (k, m) in self.markers.iter().enumerate() {
            if !finite(&m.source) || !finite(&m.target) {
                return Err(Error::input(format!("{name}: marker {k} has a non-finite coordinate")));
            }
        }
        for (k, l) in self.loops.iter().enumerate() {
            for (side, points) in [("source", &l.source), ("target", &l.target)] {
                if points.is_empty() {
                    return Err(Error::input(format!("{name}: loop {k} ('{}') has no {side} points: draw its partner on the {side} body", l.name)));
                }
                if points.iter().any(|p| !finite(p)) {
                    return Err(Error::input(format!("{name}: loop {k} ('{}') has a non-finite {side} point", l.name)));
                }
            }
        }
        for (k, d) in self.texture_weights.iter().enumerate() {
            if d.garment >= self.garments.len() {
                return Err(Error::input(format!("{name}: texture weight {k} names garment {}, but the job has {}", d.garment, self.garments.len())));
            }
            if !finite(&d.center) || !(d.radius.is_finite() && d.radius > 0.0) || !(d.weight.is_finite() && d.weight >= 0.0) {
                return Err(Error::input(format!(
                    "{name}: texture weight {k} needs a finite centre, a positive radius and a weight >= 0 (got radius {}, weight {})",
                    d.radius, d.weight
                )));
            }
        }
        Ok(())
    }
}

/// A point of the job as a vector.
pub fn point(p: &[f64; 3]) -> DVec3 {
    DVec3::from_array(*p)
}

fn describe(error: &serde_json::Error) -> String {
    let message = error.to_string();
    // serde's own wording names the key: "unknown field `colour`, expected one of ...".
    if message.starts_with("unknown field") {
        return format!("{message} (line {})", error.line());
    }
    match error.classify() {
        serde_json::error::Category::Syntax | serde_json::error::Category::Eof => format!("not valid JSON: {message}"),
        _ => message,
    }
}
