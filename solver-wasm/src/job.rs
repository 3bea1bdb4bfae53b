//! The job file (`*.job.json`, SPEC section 2, version 1): parsed strictly, so a typo is an error
//! that names the key rather than a silently ignored option.
//!
//! Defaults of the optional keys: `markers`, `loops`, `texture_weights`, a garment's `seams` empty;
//! `options` all default (`JobOptions`); a loop's `measure` is `geodesic`; a garment's or a body's
//! `texture` is none (a body then keeps its file's own).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::correspondence::CorrespondenceOptions;
use crate::error::{Error, Result};
use crate::geodesic::LoopMeasure;
use crate::scale_field::ScaleEnergy;
pub use crate::solve_context::SolverBackend;
use crate::texture::TextureOptions;
pub use crate::texture::WeightDab;

/// A body's mesh reference: a path relative to the job file, a URL, or a data URI, and optionally
/// the body's own texture (a file, a data URI, or a built-in name) for a mesh file that names none
/// (`spot.obj` has no `.mtl`): the target's is exported on the body in a `--with-body` result, the
/// source's on the deformed body. A texture the mesh file brings is kept (the app shows that one).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshRef {
    pub uri: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub texture: Option<String>,
}

/// A garment: its mesh, optional texture (a file, a data URI, or a built-in name) and the seams the
/// user marked on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GarmentRef {
    pub uri: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub texture: Option<String>,
    /// Extra cut lines for the sewing pattern, each a polyline of points in the garment's own
    /// coordinates (as loaded), snapped to the nearest garment vertex; consecutive points are joined
    /// by the shortest edge path (`pattern::user_seams`). Default none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub seams: Vec<Vec<[f64; 3]>>,
}

/// A marker pair in each model's own coordinates. `target` may be left out: the transfer then
/// suggests it (`suggest.rs`, by the marker's `name`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerPair {
    pub source: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<[f64; 3]>,
    /// Optional label ("left hand"), kept for the app.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
}

/// A loop pair: ordered points on each body. `target` may be left out (or empty): the transfer then
/// suggests the loop's target points (by its `name`); a loop has all its target points or none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopPair {
    pub name: String,
    pub source: Vec<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub target: Vec<[f64; 3]>,
    #[serde(default)]
    pub measure: LoopMeasure,
}

/// Solver options; each has a documented default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct JobOptions {
    /// How the loop ratios spread (default harmonic).
    pub scale_energy: ScaleEnergy,
    pub correspondence: CorrespondenceOptions,
    /// The fitting (eq. 3 and the drape); see `fitting::FittingOptions`.
    pub fitting: crate::fitting::FittingOptions,
    /// The texture stage: `mode` (`keep_world_size` | `scale_with_garment`, default keep), `iterations`
    /// (default 400), `tolerance` (default 1e-5), `damping` (default 0.01); see `texture.rs`.
    pub texture: TextureOptions,
    /// Where the big linear solves run: `auto` (default: the GPU where an adapter exists and the
    /// system is above the measured crossover, else the CPU), `cpu`, or `gpu` (the GPU wherever one
    /// is usable; the CPU, with the reason in the report, where not). See `solve_context`.
    pub backend: SolverBackend,
    /// Metres per model unit (0.01 for a model in centimetres), for what is made in real units: the
    /// sewing pattern (`pattern`). None: not given (the pattern then asks for it).
    pub units: Option<f64>,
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
    /// Markers (by index) whose target is left out, to be suggested.
    pub fn markers_without_target(&self) -> Vec<usize> {
        (0..self.markers.len()).filter(|&k| self.markers[k].target.is_none()).collect()
    }

    /// Loops (by index) whose target points are left out, to be suggested.
    pub fn loops_without_target(&self) -> Vec<usize> {
        (0..self.loops.len()).filter(|&k| self.loops[k].target.is_empty()).collect()
    }

    /// Parses and checks a job file's text; `name` is used in messages.
    ///
    /// # Errors
    /// `Error::Input` naming the file and the problem: invalid JSON, an unknown key (named), a wrong
    /// type, an unsupported version, no garments, a non-finite point, a loop without source points
    /// (a loop's or a marker's left-out target is not an error: it is suggested), a dab out of range.
    pub fn parse(text: &str, name: &str) -> Result<Job> {
        let job: Job = serde_json::from_str(text).map_err(|e| Error::input(format!("{name}: {}", describe(&e, text))))?;
        job.check(name)?;
        Ok(job)
    }

    /// What is odd about the job but not refused: loops whose points are out of order (they cross
    /// themselves seen across the loop's plane). Not an error: the shipped human presets' chest loop
    /// goes front, side, front, side (its third point is on the chest, not the back).
    pub fn loop_warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (k, l) in self.loops.iter().enumerate() {
            for (side, points) in [("source", &l.source), ("target", &l.target)] {
                if let Some((a, b)) = self_crossing(points) {
                    out.push(format!(
                        "loop {k} ('{}') crosses itself on the {side} body: the segments from point {a} and from point {b} cross; put the points in order around the body",
                        l.name
                    ));
                }
            }
        }
        out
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
            if !finite(&m.source) || m.target.as_ref().is_some_and(|t| !finite(t)) {
                return Err(Error::input(format!("{name}: marker {k} has a non-finite coordinate")));
            }
        }
        for (k, l) in self.loops.iter().enumerate() {
            if l.source.is_empty() {
                return Err(Error::input(format!("{name}: loop {k} ('{}') has no source points: draw it on the source body", l.name)));
            }
            // a left-out target (empty) is suggested; given points are checked as the source's
            let sides: &[(&str, &Vec<[f64; 3]>)] = if l.target.is_empty() { &[("source", &l.source)] } else { &[("source", &l.source), ("target", &l.target)] };
            for &(side, points) in sides {
                if points.iter().any(|p| !finite(p)) {
                    return Err(Error::input(format!("{name}: loop {k} ('{}') has a non-finite {side} point", l.name)));
                }
                if points.len() < MIN_LOOP_POINTS {
                    return Err(Error::input(format!(
                        "{name}: loop {k} ('{}') has {} {side} point(s); a loop needs at least {MIN_LOOP_POINTS} (3 or more go round the body)",
                        l.name,
                        points.len()
                    )));
                }
            }
        }
        self.options.correspondence.check().map_err(|why| Error::input(format!("{name}: options.correspondence.{why}")))?;
        self.options.fitting.check().map_err(|why| Error::input(format!("{name}: options.fitting.{why}")))?;
        if let Some(units) = self.options.units.filter(|u| !(u.is_finite() && *u > 0.0)) {
            return Err(Error::input(format!("{name}: options.units is {units}: it takes metres per model unit, a number > 0 (0.01 for a model in centimetres)")));
        }
        for (g, garment) in self.garments.iter().enumerate() {
            for (k, seam) in garment.seams.iter().enumerate() {
                if seam.len() < 2 {
                    return Err(Error::input(format!("{name}: garment {g} seam {k} has {} point(s); a seam needs at least 2", seam.len())));
                }
                if let Some(p) = seam.iter().position(|p| !finite(p)) {
                    return Err(Error::input(format!("{name}: garment {g} seam {k} point {p} has a non-finite coordinate")));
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

/// Fewest points on each side of a loop, as the app's loop tool asks (two measure there and back; three
/// or more go round).
pub const MIN_LOOP_POINTS: usize = 2;

/// The first two segments (named by their start points) of the closed loop `points` that cross, seen
/// across the loop's plane; `None` for a loop that goes round once without crossing.
/// A girth loop is nearly planar, so a crossing in that projection means points out of order.
pub fn self_crossing(points: &[[f64; 3]]) -> Option<(usize, usize)> {
    let n = points.len();
    if n < 4 {
        return None;
    }
    let p: Vec<DVec3> = points.iter().map(point).collect();
    let center = p.iter().copied().sum::<DVec3>() / n as f64;
    // The loop's plane from its spread (not its signed area, which a figure eight cancels): the
    // point farthest from the centre, then the one farthest from that line.
    let far = p.iter().map(|&q| q - center).fold(DVec3::ZERO, |best, d| if d.length_squared() > best.length_squared() { d } else { best });
    let normal = p.iter().map(|&q| far.cross(q - center)).fold(DVec3::ZERO, |best, c| if c.length_squared() > best.length_squared() { c } else { best });
    if !(normal.length() > 0.0) {
        return None; // collinear points: the measure reports that in its own words
    }
    let normal = normal.normalize();
    let u = normal.any_orthonormal_vector();
    let v = normal.cross(u);
    let flat: Vec<[f64; 2]> = p.iter().map(|&q| [(q - center).dot(u), (q - center).dot(v)]).collect();
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    for a in 0..n {
        for b in a + 2..n {
            if a == 0 && b == n - 1 {
                continue; // neighbours through the closing segment
            }
            let (a0, a1, b0, b1) = (flat[a], flat[(a + 1) % n], flat[b], flat[(b + 1) % n]);
            let (d1, d2) = (cross(a0, a1, b0), cross(a0, a1, b1));
            let (d3, d4) = (cross(b0, b1, a0), cross(b0, b1, a1));
            if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
                return Some((a, b));
            }
        }
    }
    None
}

/// A point of the job as a vector.
pub fn point(p: &[f64; 3]) -> DVec3 {
    DVec3::from_array(*p)
}

fn describe(error: &serde_json::Error, text: &str) -> String {
    let message = error.to_string();
    // serde's own wording names the key: "unknown field `colour`, expected one of ...".
    if message.starts_with("unknown field") {
        return format!("{message} (line {})", error.line());
    }
    match error.classify() {
        serde_json::error::Category::Syntax | serde_json::error::Category::Eof => format!("not valid JSON: {message}"),
        // serde does not name the key of a wrong value: the last key before the error's place does.
        _ => match key_before(text, error.line(), error.column()) {
            Some(key) if !message.starts_with("missing field") => format!("\"{key}\": {message}"),
            _ => message,
        },
    }
}

/// The last `"key":` in `text` before (1-based) `line`, `column`.
fn key_before(text: &str, line: usize, column: usize) -> Option<String> {
    let mut offset = 0;
    for (k, l) in text.split_inclusive('\n').enumerate() {
        if k + 1 == line {
            offset += column.min(l.len());
            break;
        }
        offset += l.len();
    }
    let before = text.get(..offset.min(text.len()))?;
    let colon = before.rfind(':')?;
    let head = before[..colon].trim_end().strip_suffix('"')?;
    let start = head.rfind('"')?;
    Some(head[start + 1..].to_owned())
}
