//! Previews while a marker is dragged (issue 18): the garments re-made from the last run's stages,
//! with the deformed body moved by `correspondence::marker_edit` instead of solved again.
//!
//! A run kept for edits (`TransferSession::keep_for_marker_edits`) leaves an `EditState`: the
//! correspondence's markers-only factor and, per garment, its binding to the source body, its
//! factored shape transfer, its clearances and its fitting (with its last factor: the previews'
//! rounds refactor without a new ordering). A preview of the same job with markers' targets moved
//! then costs one factored solve for the body, and per garment the shape transfer's and the
//! fitting's solves (no factorization of the schedule, no matches, no scale field, no texture
//! stage, no figures). What it leaves out, and so what the final run (the whole transfer,
//! when the drag ends) may change: the schedule's re-matching and the fold repairs of the body, the
//! garment's untangling (`fitting.untangle_rings`), the texture's re-solve (the preview keeps the
//! last result's UVs) and a skinned target's rigged rest shape.

use std::rc::Rc;

use glam::DVec3;
use serde_json::{json, Value};

use crate::correspondence::marker_edit::MarkerEdit;
use crate::error::{Error, Result};
use crate::fitting::{CollisionSurface, Fitting};
use crate::job::{point, Job};
use crate::mesh::Mesh;
use crate::shape_transfer::{BodyBinding, ShapeTransfer};

/// One garment's stages as the last run left them.
#[derive(Clone)]
pub struct GarmentKit {
    pub binding: BodyBinding,
    pub transfer: ShapeTransfer,
    /// #Vg clearances (scale field times source clearance).
    pub clearances: Vec<f64>,
    pub fitting: Fitting,
}

/// What a run leaves for previews of its markers' moves.
pub struct EditState {
    /// The job as JSON with every marker's target left out: a preview's job must match it.
    job_key: String,
    /// The run's markers' targets as the job gave them (a preview moves those that differ).
    job_targets: Vec<Option<[f64; 3]>>,
    body: Rc<MarkerEdit>,
    kits: Vec<GarmentKit>,
    target: Mesh,
    /// The target body alone as the first garment's fitting meets it (built at the first preview,
    /// kept for the next ones: a run that is never previewed holds no second copy of the target's tree).
    body_surface: std::cell::OnceCell<CollisionSurface>,
    /// The garments (job order): the layers each next one is fitted outside, and their render order.
    garments: Vec<Mesh>,
}

/// A preview: per garment (job order) its positions, the body it was fitted to, and what was done.
pub struct Preview {
    pub garments: Vec<Vec<DVec3>>,
    /// The previewed deformed body (#V source-body vertices, target coordinates).
    pub body: Vec<DVec3>,
    pub report: Value,
}

impl EditState {
    /// The state `job`'s run onto `target` with `garments` leaves, with the correspondence's
    /// `body` edit and the garments' `kits` (job order).
    pub fn new(job: &Job, target: &Mesh, garments: &[Mesh], body: Rc<MarkerEdit>, kits: Vec<GarmentKit>) -> EditState {
        EditState {
            job_key: job_key(job),
            job_targets: job.markers.iter().map(|m| m.target).collect(),
            body,
            kits,
            target: target.clone(),
            body_surface: std::cell::OnceCell::new(),
            garments: garments.to_vec(),
        }
    }

    /// The garments of `job`, which differs from the run's job in its markers' targets only.
    /// `now_ms` is a monotonic clock.
    ///
    /// # Errors
    /// `Error::Input` when `job` differs in more than its markers' targets, or a target is missing
    /// or off the target body; solver errors naming the stage.
    pub fn preview(&self, job: &Job, now_ms: &dyn Fn() -> f64) -> Result<Preview> {
        let start = now_ms();
        if job_key(job) != self.job_key {
            return Err(Error::input(
                "a preview follows the last transfer's job with only markers' targets moved: this one changed more (a marker's source point, a loop, a garment, an option); transfer again",
            ));
        }
        let targets: Vec<Option<DVec3>> = job
            .markers
            .iter()
            .zip(&self.job_targets)
            .enumerate()
            .map(|(k, (m, was))| match m.target {
                None => Err(Error::input(format!("marker {k} has no target: a preview moves placed markers"))),
                Some(t) if Some(t) == *was => Ok(None),
                Some(t) => Ok(Some(point(&t))),
            })
            .collect::<Result<_>>()?;
        let body = self.body.preview(&targets)?;
        crate::error::check_finite_points("marker preview", "source body vertex", &body.positions)?;
        let body_ms = now_ms() - start;
        let mut garments: Vec<Vec<DVec3>> = Vec::with_capacity(self.kits.len());
        let mut iterations = Vec::with_capacity(self.kits.len());
        for kit in &self.kits {
            let transferred = kit.transfer.transfer(&kit.binding, &body.positions)?;
            let inner: Vec<(&[DVec3], &[[u32; 3]])> = garments.iter().zip(&self.garments).map(|(p, g)| (p.as_slice(), g.triangles.as_slice())).collect();
            let layered = if inner.is_empty() { None } else { Some(CollisionSurface::with_layers((&self.target.positions, &self.target.triangles), &inner)?) };
            let surface = match &layered {
                Some(surface) => surface,
                None => match self.body_surface.get() {
                    Some(surface) => surface,
                    None => {
                        let built = CollisionSurface::new(&self.target.positions, &self.target.triangles)?;
                        self.body_surface.get_or_init(|| built)
                    }
                },
            };
            let mut fitting: Fitting = kit.fitting.clone();
            let fitted = fitting.fit(&transferred.positions, &kit.clearances, surface)?;
            crate::error::check_finite_points("marker preview", "garment vertex", &fitted.positions)?;
            iterations.push(json!({ "shape_transfer": transferred.iterations, "fitting": fitted.pcg_iterations }));
            garments.push(fitted.positions);
        }
        let report = json!({
            "markers_moved": body.moved,
            "body": {
                "region_vertices": body.region_vertices,
                "factored": body.factored,
                "displaced": body.displaced,
                "projected": body.projected,
                "pcg_iterations": body.pcg_iterations,
                "relative_residual": body.relative_residual,
            },
            "iterations": iterations,
            "timings_ms": { "body": body_ms, "garments": now_ms() - start - body_ms, "total": now_ms() - start },
        });
        Ok(Preview { garments, body: body.positions, report })
    }

    /// Per garment (job order), `positions` as the export writes them: render-vertex positions and
    /// normals (`Mesh::render_buffers_with`, the `.glb`'s vertex order).
    pub fn render_positions(&self, positions: &[Vec<DVec3>]) -> Vec<(Vec<f32>, Vec<f32>)> {
        self.garments
            .iter()
            .zip(positions)
            .map(|(g, p)| {
                let buffers = g.render_buffers_with(p, &[]);
                (buffers.positions, buffers.normals)
            })
            .collect()
    }
}

/// `job` as JSON with its markers' targets left out.
fn job_key(job: &Job) -> String {
    let mut key = job.clone();
    for marker in &mut key.markers {
        marker.target = None;
        marker.name = None;
    }
    serde_json::to_string(&key).unwrap_or_default()
}
