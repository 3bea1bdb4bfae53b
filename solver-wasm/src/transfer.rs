//! A whole job, stage after stage (SPEC section 1): scale, correspondence, then for each garment
//! (inner first) shape transfer and fitting against the body and the garments under it, and the
//! report of SPEC section 4. Used alike by the command line and the browser's Worker.

use glam::{DVec2, DVec3};
use serde_json::{json, Value};

use crate::correspondence::{Correspondence, CorrespondenceCache, Marker};
use crate::error::{Error, Result};
use crate::fitting::{garment_clearances, CollisionSurface, Fitting};
use crate::garment_metrics::{body_cosines, garment_metrics, MetricsInput};
use crate::job::{point, Job};
use crate::mesh::Mesh;
use crate::scale_stage::{scale_solver, scale_stage, PreparedBody, ScaleStage};
use crate::shape_transfer::{BodyBinding, ShapeTransfer, ShapeTransferOptions};
use crate::solve_context::SolveContext;
use crate::texture::{vertex_weights, TextureSolver};
use crate::texture_metrics::{texture_figures, TextureInput};

/// A marker farther than this share of its body's diagonal from the surface is off the mesh (the
/// correspondence's own rule, which its marker previews apply too).
pub use crate::correspondence::MARKER_SNAP_RELATIVE;
/// A garment whose farthest vertex is farther than this share of the source body's diagonal from it
/// does not sit on that body.
pub const GARMENT_DISTANCE_RELATIVE: f64 = 0.1;

/// The result of a job.
#[derive(Debug, Clone)]
pub struct TransferResult {
    /// Per garment (job order), #Vg transferred positions.
    pub garments: Vec<Vec<DVec3>>,
    /// Per garment (job order), #Wg UV wedges re-solved by the texture stage (empty for a garment
    /// without UVs).
    pub garment_uvs: Vec<Vec<DVec2>>,
    /// #Vb source body vertices in the target's shape.
    pub deformed_body: Vec<DVec3>,
    /// Per source-body triangle: flipped or collapsed against the target (SPEC section 5).
    pub deformed_body_flipped: Vec<bool>,
    /// Per source-body triangle: nearest to a garment vertex (the `flipped_under_garments` region).
    pub under_garments: Vec<bool>,
    /// SPEC section 4.
    pub report: Value,
    /// Per garment (job order), what its figures are measured from (`remeasure`).
    pub measures: Vec<GarmentMeasure>,
}

/// What a garment's SPEC section 5 figures are measured from, besides its positions: the scale field
/// and the source clearance at its vertices, and the texture stage's weighted triangles.
#[derive(Debug, Clone)]
pub struct GarmentMeasure {
    /// #Vg `s_i`.
    pub scale: Vec<f64>,
    /// #Vg `eps_i`.
    pub source_distances: Vec<f64>,
    /// #Fg triangles inside a brushed region, when there is one.
    pub weighted: Option<Vec<bool>>,
    /// #Fg cosines of the source garment against the source body (`body_cosines`).
    pub source_cosines: Vec<f64>,
    /// The source body and the source garments under this one, when there are any (for
    /// `layers_crossed`).
    pub source_layers: Option<CollisionSurface>,
}

/// Runs one job alone on loaded meshes, in the solve context its `backend` option asks for
/// (`job_context`), remembering nothing for a next job. `now_ms` is a monotonic clock; `progress`
/// receives one line per stage.
///
/// # Errors
/// As `TransferSession::run`.
pub fn run_transfer(job: &Job, source: &Mesh, target: &Mesh, garments: &[Mesh], now_ms: &dyn Fn() -> f64, progress: &mut dyn FnMut(&str)) -> Result<TransferResult> {
    TransferSession::new().run(job, source, target, garments, &job_context(job, source), now_ms, progress)
}

/// The solve context that `job`'s `backend` option asks for, sized by its largest system: the
/// correspondence's (#V + #F of the source body).
pub fn job_context(job: &Job, source: &Mesh) -> SolveContext {
    SolveContext::for_job(job.options.backend, source.vertex_count() + source.triangle_count())
}

/// Runs transfers one after another and keeps what the next one can reuse: the correspondence of
/// the last body pair (the trousers after the shirt in the app, a wardrobe's jobs in a batch worker).
/// Owned by its caller (the app's transfer worker, a batch worker): no state of the solver lives in
/// a thread-local.
#[derive(Default)]
pub struct TransferSession {
    correspondences: CorrespondenceCache,
    /// What the last run leaves for previews of its markers' moves (issue 18), when kept.
    edits: Option<crate::marker_preview::EditState>,
}

impl TransferSession {
    /// A session that remembers nothing yet.
    pub fn new() -> TransferSession {
        TransferSession::default()
    }

    /// Forgets the remembered correspondence (the benchmark times the solve itself).
    pub fn forget_correspondence(&mut self) {
        self.correspondences.clear();
    }

    /// Keeps, from every run on, what previews of a marker's move need (`marker_preview`): the
    /// markers-only factor of the correspondence and each garment's factored stages. For the app's
    /// transfer worker; a batch run does without (the memory of a few factors per job).
    pub fn keep_for_marker_edits(&mut self) {
        self.correspondences.keep_for_edits = true;
    }

    /// What the last run left for previews of its markers' moves (none when not kept or it failed).
    pub fn edits(&self) -> Option<&crate::marker_preview::EditState> {
        self.edits.as_ref()
    }

    /// Runs `job` on loaded meshes with its solves in `context`. `now_ms` is a monotonic clock;
    /// `progress` receives one line per stage.
    ///
    /// # Errors
    /// `Error::Input` naming the marker, loop or garment at fault; solver errors naming the stage.
    pub fn run(
        &mut self,
        job: &Job,
        source: &Mesh,
        target: &Mesh,
        garments: &[Mesh],
        context: &SolveContext,
        now_ms: &dyn Fn() -> f64,
        progress: &mut dyn FnMut(&str),
    ) -> Result<TransferResult> {
        let keep = self.correspondences.keep_for_edits;
        self.edits = None;
        let mut kits = Vec::new();
        let result = transfer_in(job, source, target, garments, context, &mut self.correspondences, keep.then_some(&mut kits), now_ms, progress)?;
        if let (true, Some(body)) = (keep, self.correspondences.last_edit()) {
            self.edits = Some(crate::marker_preview::EditState::new(job, target, garments, body, kits));
        }
        Ok(result)
    }
}

fn transfer_in(
    job: &Job,
    source: &Mesh,
    target: &Mesh,
    garments: &[Mesh],
    context: &SolveContext,
    correspondences: &mut CorrespondenceCache,
    mut kits: Option<&mut Vec<crate::marker_preview::GarmentKit>>,
    now_ms: &dyn Fn() -> f64,
    progress: &mut dyn FnMut(&str),
) -> Result<TransferResult> {
    let start = now_ms();
    let mut timings = serde_json::Map::new();
    let mut lap = {
        let mut last = start;
        move |name: &str, timings: &mut serde_json::Map<String, Value>| {
            let now = now_ms();
            let entry = timings.entry(name.to_owned()).or_insert(json!(0.0));
            *entry = json!(entry.as_f64().unwrap_or(0.0) + (now - last));
            last = now;
        }
    };
    timings.insert("load".into(), json!(0.0));
    // `prepare`: the bodies' BVHs and topology, which every stage uses (issue 19: they were booked
    // to the scale stage)
    let source_body = PreparedBody::new(source);
    if let Some(&k) = job.loops_without_target().first() {
        return Err(Error::input(format!(
            "loop {k} ('{}') has no target points: suggest them first (`garment-transfer suggest`, or `transfer`, which suggests what a job leaves out)",
            job.loops[k].name
        )));
    }
    let target_body = PreparedBody::new(target);
    let target_vertex_normals = if job.options.fitting.untangle_rings > 0 { target.vertex_normals() } else { Vec::new() };
    lap("prepare", &mut timings);

    for warning in job.loop_warnings() {
        progress(&format!("warning: {warning}")); // robustness (issue 8): a loop out of order is reported, not refused
    }
    progress("scale: measuring loops");
    let mut scale_field_solver = scale_solver(source, job.options.scale_energy)?.routed(context);
    let scale = scale_stage(&source_body, &target_body, &job.loops, &mut scale_field_solver)?;
    crate::sparse::check_finite_vector(&scale.field.values, "scale field: source body vertex")?; // robustness (issue 8)
    lap("scale", &mut timings);

    progress("correspondence: deforming the source body into the target's shape");
    let markers = snap_markers(job, &source_body, &target_body)?;
    let (body, correspondence_cached) = correspondences.get_or_compute(source, target, &markers, &job.options.correspondence, context, now_ms)?;
    crate::error::check_finite_points("correspondence", &format!("{} vertex", source.name), &body.positions)?; // robustness (issue 8): NaN where it first appears
    lap("correspondence", &mut timings);

    let mut fitted: Vec<Vec<DVec3>> = Vec::with_capacity(garments.len());
    let mut metrics = Vec::with_capacity(garments.len());
    let mut under_garments = vec![false; source.triangle_count()];
    let mut iterations = json!({});
    // SPEC section 4: the final relative residual of each stage's solves (largest over its right-hand
    // sides; the texture stage's is its last iteration's change, eq. 4 being a fixed-point iteration).
    let mut residuals = json!({});
    let mut garment_uvs: Vec<Vec<DVec2>> = Vec::with_capacity(garments.len());
    let mut measures: Vec<GarmentMeasure> = Vec::with_capacity(garments.len());
    for (k, garment) in garments.iter().enumerate() {
        progress(&format!("garment {} of {} ({}): shape transfer", k + 1, garments.len(), garment.name));
        check_garment_on_body(garment, &source_body)?;
        let binding = BodyBinding::new(&garment.positions, &garment.triangles, source, &source_body.bvh)?;
        for p in &binding.vertex_points {
            under_garments[p.face as usize] = true;
        }
        let transfer = ShapeTransfer::new(&garment.positions, &garment.triangles, &ShapeTransferOptions::default())?.routed(context);
        let transferred = transfer.transfer(&binding, &body.positions)?;
        crate::error::check_finite_points("shape transfer", &format!("{} vertex", garment.name), &transferred.positions)?; // robustness (issue 8)
        lap("shape_transfer", &mut timings);

        progress(&format!("garment {} of {} ({}): fitting", k + 1, garments.len(), garment.name));
        let s = binding.vertex_field(&scale.field.values)?;
        let source_surface = CollisionSurface::new(&source.positions, &source.triangles)?;
        let eps = garment_clearances(&garment.positions, &garment.triangles, &source_surface)?;
        let clearances: Vec<f64> = s.iter().zip(&eps).map(|(s, e)| s * e).collect();
        let inner: Vec<(&[DVec3], &[[u32; 3]])> = fitted.iter().zip(garments).map(|(p, g)| (p.as_slice(), g.triangles.as_slice())).collect();
        let surface = CollisionSurface::with_layers((&target.positions, &target.triangles), &inner)?;
        let source_cosines = body_cosines(&garment.positions, &garment.triangles, source, &source_body.bvh);
        let mut fitting = Fitting::new(&garment.positions, &garment.triangles, &job.options.fitting)?.with_source_facing(&source_cosines)?.routed(context);
        let mut result = fitting.fit(&transferred.positions, &clearances, &surface)?;
        if let Some(kits) = kits.as_deref_mut() {
            // after its fit: the fitting keeps its factor's ordering and symbolic analysis for the previews
            kits.push(crate::marker_preview::GarmentKit { binding: binding.clone(), transfer: transfer.clone(), clearances: clearances.clone(), fitting: fitting.clone() });
        }
        let untangling = if job.options.fitting.untangle_rings > 0 {
            let on = crate::correspondence::surface_untangle::Surface { mesh: target, bvh: &target_body.bvh, vertex_normals: &target_vertex_normals };
            let min_height = job.options.fitting.min_clearance * surface.extent();
            Some(crate::garment_untangle::untangle_garment(&mut result.positions, garment, &source_cosines, &on, &surface, job.options.fitting.untangle_rings, min_height))
        } else {
            None
        };
        crate::error::check_finite_points("fitting", &format!("{} vertex", garment.name), &result.positions)?; // robustness (issue 8)
        lap("fitting", &mut timings);

        let source_inner: Vec<(&[DVec3], &[[u32; 3]])> = garments[..k].iter().map(|g| (g.positions.as_slice(), g.triangles.as_slice())).collect();
        let source_layers = if k == 0 { None } else { Some(CollisionSurface::with_layers((&source.positions, &source.triangles), &source_inner)?) };
        // SPEC section 5's eps_i for clearance_error: the plain distance of the source vertex to the
        // source body (the fitting's own clearances above are signed and normal-compatible)
        let source_distances: Vec<f64> = garment.positions.iter().map(|&p| source_body.bvh.closest_point(p).map_or(0.0, |hit| hit.distance)).collect();
        let mut measure = GarmentMeasure { scale: s, source_distances, weighted: None, source_cosines, source_layers };
        let mut entry = garment_figures(garment, &result.positions, &measure, &surface, &target_body)?;
        entry["pushed_out"] = json!(result.pushed_out);
        entry["projected"] = json!(result.projected);
        if let Some(u) = untangling {
            entry["untangling"] = json!(u);
        }
        metrics.push(entry);
        // the SPEC section 5 figures of the fitted garment are timed apart from the stages (at a
        // 1.7M-triangle target they take seconds: penetration and clearance against the whole body)
        lap("figures", &mut timings);
        iterations[format!("shape_transfer_{k}")] = json!(transferred.iterations);
        iterations[format!("fitting_{k}")] = json!(result.pcg_iterations);
        residuals[format!("shape_transfer_{k}")] = json!(transferred.relative_residual);
        residuals[format!("fitting_{k}")] = json!(result.pcg_residuals);

        // texture stage (eq. 4)
        if garment.has_uvs() {
            progress(&format!("garment {} of {} ({}): texture", k + 1, garments.len(), garment.name));
        }
        let entry = metrics.last_mut().ok_or_else(|| Error::internal("metrics entry missing"))?;
        let textured = texture_stage(job, k, garment, &result.positions, entry)?;
        if let Some(t) = &textured {
            iterations[format!("texture_{k}")] = json!(t.iterations);
            residuals[format!("texture_{k}")] = json!(t.final_change);
        }
        measure.weighted = textured.as_ref().and_then(|t| t.weighted.clone());
        garment_uvs.push(textured.map(|t| t.uvs).unwrap_or_default());
        lap("texture", &mut timings);
        fitted.push(result.positions);
        measures.push(measure);
    }

    let solver = context.report();
    let mut report = report(&scale, &body, &under_garments, timings, now_ms() - start, [iterations, residuals], metrics, solver);
    report["correspondence"]["cached"] = json!(correspondence_cached);
    progress("done");
    Ok(TransferResult { garments: fitted, garment_uvs, deformed_body: body.positions, deformed_body_flipped: body.flipped, under_garments, report, measures })
}

impl TransferResult {
    /// Settles the result on the geometry that is written when it is not the fitted one (the rigged
    /// rest shape of a skinned target, `positions` per garment in job order): the texture stage is
    /// solved again on it, every SPEC section 5 figure of the report's `metrics` is replaced by the
    /// one of `positions`, and each entry says what it was measured on (`measured_on`). `job`,
    /// `garments` and `target` as given to `run_transfer`.
    ///
    /// # Errors
    /// `Error::Input` when the garment counts or sizes differ; as `garment_metrics`.
    pub fn remeasure(&mut self, job: &Job, target: &Mesh, garments: &[Mesh], positions: &[Vec<DVec3>], measured_on: &str) -> Result<()> {
        if positions.len() != garments.len() || self.measures.len() != garments.len() {
            return Err(Error::internal(format!("remeasure: {} garments, {} position sets, {} measures", garments.len(), positions.len(), self.measures.len())));
        }
        let target_body = PreparedBody::new(target);
        let entries = self.report["metrics"].as_array_mut().ok_or_else(|| Error::internal("report without metrics"))?;
        for (k, garment) in garments.iter().enumerate() {
            let inner: Vec<(&[DVec3], &[[u32; 3]])> = positions[..k].iter().zip(garments).map(|(p, g)| (p.as_slice(), g.triangles.as_slice())).collect();
            let surface = CollisionSurface::with_layers((&target.positions, &target.triangles), &inner)?;
            let fresh = garment_figures(garment, &positions[k], &self.measures[k], &surface, &target_body)?;
            let entry = entries.get_mut(k).ok_or_else(|| Error::internal("metrics entry missing"))?;
            for (key, value) in fresh.as_object().into_iter().flatten() {
                entry[key] = value.clone();
            }
            // the texture is solved again on the written shape, so the print keeps its look there
            if let Some(textured) = texture_stage(job, k, garment, &positions[k], entry)? {
                self.garment_uvs[k] = textured.uvs;
            }
            entry["measured_on"] = json!(measured_on);
        }
        Ok(())
    }
}

/// What the texture stage gave one garment.
struct Textured {
    uvs: Vec<DVec2>,
    weighted: Option<Vec<bool>>,
    iterations: usize,
    final_change: f64,
}

/// The texture stage (eq. 4) of garment `k` of `job` at `positions` (#Vg), its figures and how the
/// solve went into its report `entry`; `None` for a garment without UVs.
///
/// # Errors
/// `Error::Input` for a garment without UVs that the job gives a texture or weights; as the solver.
fn texture_stage(job: &Job, k: usize, garment: &Mesh, positions: &[DVec3], entry: &mut Value) -> Result<Option<Textured>> {
    let dabs: Vec<(usize, &crate::job::WeightDab)> = job.texture_weights.iter().enumerate().filter(|(_, d)| d.garment == k).collect();
    let wants_texture = job.garments.get(k).is_some_and(|g| g.texture.is_some()) || !dabs.is_empty() || garment.texture.is_some();
    if !garment.has_uvs() {
        if wants_texture {
            return Err(Error::input(format!(
                "{}: the garment has no texture coordinates (UVs), but the job gives it a texture or texture weights: give it UVs (unwrap it) in a modelling tool, or drop its texture and weights from the job",
                garment.name
            )));
        }
        return Ok(None);
    }
    let weights = vertex_weights(&garment.positions, &garment.name, &dabs)?;
    let mut texture = TextureSolver::new(garment, positions, &weights, &job.options.texture)?;
    let solution = texture.solve(None)?;
    let weighted = texture.heavy_triangles().iter().any(|&h| h).then(|| texture.heavy_triangles().to_vec());
    set_texture_figures(entry, garment, positions, &solution.uvs, weighted.as_deref())?;
    entry["texture_solve"] = json!({
        "mode": job.options.texture.mode,
        "iterations": solution.iterations,
        "final_change": solution.final_change,
        "tolerance": job.options.texture.tolerance,
        "converged": solution.converged,
        "stiffened_triangles": solution.stiffened,
        "step_backs": solution.step_backs,
        "sigma": solution.sigma,
        "growth": texture.growth(),
    });
    Ok(Some(Textured { uvs: solution.uvs, weighted, iterations: solution.iterations, final_change: solution.final_change }))
}

/// The SPEC section 5 figures of `garment` at `positions` (#Vg) on the target, as a report entry;
/// `surface` is the body and the inner garments it was fitted against.
fn garment_figures(garment: &Mesh, positions: &[DVec3], measure: &GarmentMeasure, surface: &CollisionSurface, target_body: &PreparedBody) -> Result<Value> {
    let figures = garment_metrics(
        &MetricsInput {
            result: positions,
            source: &garment.positions,
            triangles: &garment.triangles,
            scale: &measure.scale,
            source_distances: &measure.source_distances,
            source_cosines: &measure.source_cosines,
        },
        target_body.mesh,
        &target_body.bvh,
    )?;
    // Layered clothing: vertices of this garment inside a garment under it (the body is layer 0).
    let inside_inner = if surface.layer_count() <= 1 { 0 } else { surface.signed_distances(positions).iter().filter(|&&d| d < -1e-4 * surface.extent()).count() };
    let mut entry = serde_json::to_value(&figures).map_err(|e| Error::internal(e.to_string()))?;
    entry["vertices_inside_inner_garments"] = json!(inside_inner);
    let (near, crossed) = measure.source_layers.as_ref().map_or((0, 0), |layers| layers_crossed(&garment.positions, positions, layers, surface));
    entry["layers_near"] = json!(near);
    entry["layers_crossed"] = json!(if near == 0 { 0.0 } else { crossed as f64 / near as f64 });
    entry["garment"] = json!(garment.name);
    Ok(entry)
}

/// Layer order (SPEC section 2: an outer garment stays outside the inner one): of the vertices of a
/// garment that lie over an inner garment on the source (outside it, within its shell band
/// `GARMENT_SHELL_DEPTH`), how many, and how many of those lie beneath that garment in the result.
fn layers_crossed(source: &[DVec3], result: &[DVec3], source_layers: &CollisionSurface, result_layers: &CollisionSurface) -> (usize, usize) {
    let band = crate::fitting::GARMENT_SHELL_DEPTH * source_layers.extent();
    let mut near = vec![false; source.len()];
    let mut crossed = vec![false; source.len()];
    for k in 1..source_layers.layer_count().min(result_layers.layer_count()) {
        let (before, after) = (source_layers.layer_sides(k, source), result_layers.layer_sides(k, result));
        for v in 0..source.len() {
            if before[v].is_some_and(|d| d > 0.0 && d <= band) {
                near[v] = true;
                crossed[v] |= after[v].is_some_and(|d| d < 0.0);
            }
        }
    }
    (near.iter().filter(|&&n| n).count(), crossed.iter().filter(|&&c| c).count())
}

/// The texture figures of `garment` at `positions` with `uvs` (and with its own UVs, `texture_before`)
/// into its report entry.
fn set_texture_figures(entry: &mut Value, garment: &Mesh, positions: &[DVec3], uvs: &[DVec2], weighted: Option<&[bool]>) -> Result<()> {
    let base = TextureInput {
        source_positions: &garment.positions,
        source_uvs: &garment.uvs,
        positions,
        uvs: &garment.uvs,
        triangles: &garment.triangles,
        triangle_uvs: &garment.triangle_uvs,
        weighted,
    };
    let (before, after) = (texture_figures(&TextureInput { uvs: &garment.uvs, ..base })?, texture_figures(&TextureInput { uvs, ..base })?);
    entry["texture_anisotropy"] = json!(after.texture_anisotropy);
    entry["texture_anisotropy_weighted"] = json!(after.texture_anisotropy_weighted);
    entry["texture_scale_spread"] = json!(after.texture_scale_spread);
    entry["uv_flips"] = json!(after.uv_flips);
    entry["texture_before"] = serde_json::to_value(&before).map_err(|e| Error::internal(e.to_string()))?;
    entry["texture_after"] = serde_json::to_value(&after).map_err(|e| Error::internal(e.to_string()))?;
    Ok(())
}

fn snap_markers(job: &Job, source: &PreparedBody, target: &PreparedBody) -> Result<Vec<Marker>> {
    let (source_limit, target_limit) = (MARKER_SNAP_RELATIVE * source.mesh.diagonal(), MARKER_SNAP_RELATIVE * target.mesh.diagonal());
    job.markers
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let label = m.name.as_ref().map(|n| format!("marker {k} ('{n}')")).unwrap_or_else(|| format!("marker {k}"));
            let on_source = source.bvh.closest_point(point(&m.source)).ok_or_else(|| Error::input("the source body is empty"))?;
            if on_source.distance > source_limit {
                return Err(Error::input(format!(
                    "{label}: the source point {:?} is {:.3} from the source body, off its surface (limit {:.3})",
                    m.source, on_source.distance, source_limit
                )));
            }
            let Some(wanted) = &m.target else {
                return Err(Error::input(format!("{label} has no target: suggest it first (`garment-transfer suggest`, or `transfer`, which suggests what a job leaves out)")));
            };
            let on_target = target.bvh.closest_point(point(wanted)).ok_or_else(|| Error::input("the target body is empty"))?;
            if on_target.distance > target_limit {
                return Err(Error::input(format!(
                    "{label}: the target point {:?} is {:.3} from the target body, off its surface (limit {:.3})",
                    wanted, on_target.distance, target_limit
                )));
            }
            Ok(Marker { source_vertex: on_source.point.nearest_vertex(source.mesh), target: on_target.position })
        })
        .collect()
}

fn check_garment_on_body(garment: &Mesh, body: &PreparedBody) -> Result<()> {
    let limit = GARMENT_DISTANCE_RELATIVE * body.mesh.diagonal();
    let farthest = garment.positions.iter().map(|&p| body.bvh.closest_point(p).map_or(f64::INFINITY, |h| h.distance)).fold(0.0, f64::max);
    if farthest > limit {
        return Err(Error::input(format!(
            "{}: the garment does not sit on the source body: a vertex is {:.3} from it ({:.0}% of the body's size; the limit is {:.0}%)",
            garment.name,
            farthest,
            100.0 * farthest / body.mesh.diagonal(),
            100.0 * GARMENT_DISTANCE_RELATIVE
        )));
    }
    Ok(())
}

/// Adds `ms` to the report's `timings_ms[stage]` and to its `total`: the time spent outside
/// `run_transfer` on this job (`load`: parsing the job and reading its meshes; `backend`: deciding
/// where the solves run, opening a GPU device where one is asked for).
pub fn add_time(report: &mut Value, stage: &str, ms: f64) {
    for key in [stage, "total"] {
        let slot = &mut report["timings_ms"][key];
        *slot = json!(slot.as_f64().unwrap_or(0.0) + ms);
    }
}

#[allow(clippy::too_many_arguments)]
fn report(
    scale: &ScaleStage,
    body: &Correspondence,
    under_garments: &[bool],
    mut timings: serde_json::Map<String, Value>,
    total_ms: f64,
    [iterations, mut residuals]: [Value; 2],
    metrics: Vec<Value>,
    mut solver: Value,
) -> Value {
    let under: Vec<bool> = body.flipped.iter().zip(under_garments).filter(|(_, &u)| u).map(|(&f, _)| f).collect();
    let flipped_under = under.iter().filter(|&&f| f).count() as f64 / under.len().max(1) as f64;
    for stage in ["load", "scale", "correspondence", "shape_transfer", "fitting", "texture"] {
        timings.entry(stage.to_owned()).or_insert(json!(0.0));
    }
    timings.insert("total".into(), json!(total_ms));
    // solver: backend, why, requested, adapter, solves (SolveContext::report) and the counts
    solver["iterations"] = iterations;
    residuals["correspondence"] = json!(body.steps.iter().map(|s| s.relative_residual).fold(0.0, f64::max));
    solver["residuals"] = residuals;
    solver["correspondence_steps"] = json!(body.steps);
    solver["correspondence_phases_ms"] = json!(body.phases_ms);
    solver["correspondence_folds"] =
        json!({ "relaxation": body.relaxation, "untangling": body.untangling, "surface_untangling": body.surface_untangling, "crease_repair": body.crease_repair });
    let f = &body.figures;
    json!({
        "timings_ms": timings,
        "solver": solver,
        "loops": scale.loops,
        "scale": {
            "min": scale.field.min,
            "max": scale.field.max,
            "mean": scale.field.mean,
            "default_ratio": scale.default_ratio,
            "iterations": scale.field.iterations,
            // Per source-body vertex, in the body file's vertex order (after welding), for display.
            "values": scale.field.values,
        },
        "correspondence": {
            "marker_residual_max": f.marker_residual_max,
            "distance_mean": f.distance_mean,
            "distance_p95": f.distance_p95,
            "flipped_triangles": f.flipped_triangles,
            "flipped_under_garments": flipped_under,
            "area_ratio": f.area_ratio,
        },
        "metrics": metrics,
    })
}
