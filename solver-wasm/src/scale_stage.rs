//! The scale stage of a job (paper section 3.1): measure each loop pair on both bodies, take the
//! ratios, and spread them into the scale field on the source body.

use serde::Serialize;

use crate::bvh::Bvh;
use crate::error::{Error, Result};
use crate::geodesic::{snap_points, LoopMeasure};
use crate::girth::measure_loop;
use crate::job::{point, LoopPair};
use crate::mesh::Mesh;
use crate::scale_field::{default_ratio, LoopConstraint, ScaleEnergy, ScaleField, ScaleFieldSolver};
use crate::topology::Topology;

/// A body with what the stages query on it, built once.
pub struct PreparedBody<'a> {
    pub mesh: &'a Mesh,
    pub topology: Topology,
    pub bvh: Bvh,
}

impl<'a> PreparedBody<'a> {
    pub fn new(mesh: &'a Mesh) -> Self {
        Self { mesh, topology: Topology::new(mesh), bvh: Bvh::new(mesh) }
    }
}

/// One loop pair's report line (SPEC section 4).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopReport {
    pub name: String,
    pub measure: LoopMeasure,
    pub source_length: f64,
    pub target_length: f64,
    pub ratio: f64,
}

/// The stage's result.
#[derive(Debug, Clone, Serialize)]
pub struct ScaleStage {
    pub loops: Vec<LoopReport>,
    pub field: ScaleField,
    /// The ratio for parts no loop reaches: the median loop ratio, or the bodies' diagonal ratio.
    pub default_ratio: f64,
}

/// An input error of one side of a loop, saying which side (the geodesic and tape messages name the
/// loop, "loop 'chest': ...").
fn on_side(error: Error, side: &str) -> Error {
    match error {
        Error::Input(message) => Error::input(format!("{message} (the loop's {side} side)")),
        other => other,
    }
}

/// Measures `loops` on `source` and `target` and solves the field with `solver` (built for `source`).
///
/// # Errors
/// `Error::Input` naming the loop for a bad loop (see `geodesic`); solver errors.
pub fn scale_stage(source: &PreparedBody, target: &PreparedBody, loops: &[LoopPair], solver: &mut ScaleFieldSolver) -> Result<ScaleStage> {
    let mut reports = Vec::with_capacity(loops.len());
    let mut constraints = Vec::with_capacity(loops.len());
    for (k, pair) in loops.iter().enumerate() {
        let bare = if pair.name.is_empty() { format!("{}", k + 1) } else { pair.name.clone() };
        let name = format!("loop '{bare}'");
        // The geodesic and tape messages name the loop ("loop 'chest': ..."); the side is said after.
        let measure = |body: &PreparedBody, points: &[[f64; 3]], side: &str| {
            let positions: Vec<_> = points.iter().map(point).collect();
            let snapped = snap_points(body.mesh, &body.bvh, &positions, &bare).map_err(|e| on_side(e, side))?;
            measure_loop(body.mesh, &body.topology, &bare, &snapped, pair.measure).map_err(|e| on_side(e, side))
        };
        let on_source = measure(source, &pair.source, "source")?;
        let on_target = measure(target, &pair.target, "target")?;
        if !(on_source.length > 0.0) {
            return Err(Error::input(format!("{name}: the source loop has zero length")));
        }
        let ratio = on_target.length / on_source.length;
        constraints.push(LoopConstraint::from_crossings(&source.mesh.triangles, &on_source.crossed_faces(), ratio));
        reports.push(LoopReport { name: pair.name.clone(), measure: pair.measure, source_length: on_source.length, target_length: on_target.length, ratio });
    }
    let diagonal_ratio = target.mesh.diagonal() / source.mesh.diagonal().max(f64::MIN_POSITIVE);
    let fallback = default_ratio(&reports.iter().map(|r| r.ratio).collect::<Vec<_>>(), diagonal_ratio);
    let field = solver.solve(&constraints, fallback)?;
    Ok(ScaleStage { loops: reports, field, default_ratio: fallback })
}

/// A scale-field solver for `body` with the job's energy.
///
/// # Errors
/// As `ScaleFieldSolver::new`.
pub fn scale_solver(body: &Mesh, energy: ScaleEnergy) -> Result<ScaleFieldSolver> {
    ScaleFieldSolver::new(body.vertex_count(), &body.triangles, energy)
}
