//! A job from its files to what is written: the meshes a job names are read, the transfer runs, a
//! skinned target rigs the garments to its skeleton, and the result is exported. The command line
//! (through wasm), the app's transfer worker and the native runner (`examples/run_job.rs`) all go
//! through `run_job_file`, so a job loads and exports the same way everywhere (issue 19: the loader
//! was written four times).
//!
//! Files come through `fetch(uri)`, relative to the job: `Ok(Some(bytes))`, `Ok(None)` for a file
//! that is not there, `Err(why)` for one that could not be read (a resolver that threw, a permission
//! error): the two are said differently to the user.

use glam::DVec3;
use serde_json::Value;

use crate::error::{Error, Result};
use crate::gltf_export::{write_glb, ExportItem};
use crate::import::read_mesh;
use crate::job::Job;
use crate::mesh::Mesh;
use crate::transfer::{job_context, TransferResult, TransferSession};

/// Reads a file a job names: `Ok(None)` when it is not there, `Err(why)` when reading it failed.
pub type Fetch<'a> = &'a dyn Fn(&str) -> std::result::Result<Option<Vec<u8>>, String>;

/// The meshes a job names.
pub struct JobMeshes {
    pub source: Mesh,
    pub target: Mesh,
    /// Job order.
    pub garments: Vec<Mesh>,
}

/// Reads the source body, the target body and the garments of `job` (`job_name` in messages), with
/// the side files each names (a `.gltf`'s buffers, an OBJ's `.mtl`) relative to it.
///
/// # Errors
/// `Error::Input` naming the role and the file: missing, unreadable (with why), or not a mesh.
pub fn load_job_meshes(job: &Job, job_name: &str, fetch: Fetch) -> Result<JobMeshes> {
    let load = |uri: &str, role: &str| -> Result<Mesh> {
        let bytes = match fetch(uri) {
            Ok(Some(bytes)) => bytes,
            Ok(None) => return Err(Error::input(format!("{job_name}: the {role} file '{uri}' is missing"))),
            Err(why) => return Err(Error::input(format!("{job_name}: the {role} file '{uri}' could not be read ({why})"))),
        };
        let folder = folder_of(uri);
        read_mesh(uri, &bytes, &|side: &str| fetch(&format!("{folder}{side}")).ok().flatten())
    };
    let source = load(&job.source_body.uri, "source body")?;
    let target = load(&job.target_body.uri, "target body")?;
    let garments = job.garments.iter().map(|g| load(&g.uri, "garment")).collect::<Result<_>>()?;
    Ok(JobMeshes { source, target, garments })
}

/// What a job writes, and what it was made from (for the app's texture editor).
pub struct JobOutput {
    pub job: Job,
    pub meshes: JobMeshes,
    pub result: TransferResult,
    /// The result `.glb` (SPEC section 3): the garments in job order, then the target body when
    /// asked for; rigged to the target's skeleton where it has a usable skin.
    pub glb: Vec<u8>,
    /// The source body in the target's shape (same triangles, same order).
    pub deformed_body_glb: Vec<u8>,
    /// SPEC section 4, every figure measured on what `glb` holds.
    pub report: Value,
}

/// Parses the job file `job_text` (`job_name` in messages), reads its meshes through `fetch`, runs it
/// in `session` (in the solve context its `backend` option asks for), rigs it to a skinned target and
/// exports it, with the target body after the garments when `with_body`. `progress` receives one line
/// per stage; `now_ms` is a monotonic clock (the report's `timings_ms.load` is the parse and the reads).
///
/// # Errors
/// As `Job::parse`, `load_job_meshes`, `TransferSession::run` and the export.
pub fn run_job_file(
    session: &mut TransferSession,
    job_text: &str,
    job_name: &str,
    fetch: Fetch,
    with_body: bool,
    now_ms: &dyn Fn() -> f64,
    progress: &mut dyn FnMut(&str),
) -> Result<JobOutput> {
    let load_start = now_ms();
    let mut job = Job::parse(job_text, job_name)?;
    let meshes = load_job_meshes(&job, job_name, fetch)?;
    // issue 17: targets the job leaves out are suggested before the run
    let suggested = crate::suggest::complete_job(&mut job, &meshes.source, &meshes.target).map_err(|e| Error::input(format!("{job_name}: {e}")))?;
    if !suggested.is_empty() {
        progress(&suggested.summary());
    }
    let JobMeshes { source, target, garments } = &meshes;
    // the bodies' own textures, read before the run so that a bad reference fails at once
    let target_texture = body_texture(job.target_body.texture.as_deref(), target, fetch)?;
    let source_texture = body_texture(job.source_body.texture.as_deref(), source, fetch)?;
    let load_ms = now_ms() - load_start;
    let context_start = now_ms();
    let context = job_context(&job, source);
    let context_ms = now_ms() - context_start;
    let mut result = session.run(&job, source, target, garments, &context, now_ms, progress)?;
    // rigging (issue 9): a skinned target rigs the garments to its skeleton
    let (rigged, rigging_report) = rig_transfer(&job, target, garments, &result, fetch, progress);
    // the figures are those of what is written: the rigged rest shape where there is one
    if let Some((_, rigged)) = &rigged {
        result.remeasure(&job, target, garments, &rigged.positions, "rigged rest shape")?;
    }
    let mut items: Vec<ExportItem> = Vec::with_capacity(garments.len() + 1);
    for (k, (g, positions)) in garments.iter().zip(&result.garments).enumerate() {
        let positions = rigged.as_ref().map_or(positions, |(_, r)| &r.positions[k]);
        // the texture stage's UVs, and the job's texture (built-in, data URI or file) or the garment's own
        let uvs = result.garment_uvs.get(k).filter(|uvs| !uvs.is_empty()).unwrap_or(&g.uvs);
        let dab = job.texture_weights.iter().find(|d| d.garment == k);
        let texture = match job.garments[k].texture.as_deref() {
            Some(reference) => Some(crate::procedural_texture::garment_texture(reference, g, dab, &|uri: &str| fetch(uri).ok().flatten())?),
            None => g.texture.clone(),
        };
        items.push(ExportItem { name: g.name.clone(), buffers: g.render_buffers_with(positions, uvs), texture, material_name: g.material_name.clone() });
    }
    if with_body {
        items.push(ExportItem { name: "target_body".into(), buffers: target.render_buffers(), texture: target_texture, material_name: target.material_name.clone() });
    }
    let glb = rigged_glb(rigged.as_ref(), &items, with_body)?;
    let deformed = ExportItem {
        name: format!("{}_deformed", source.name),
        buffers: source.render_buffers_with(&result.deformed_body, &source.uvs),
        texture: source_texture,
        material_name: source.material_name.clone(),
    };
    let deformed_body_glb = write_glb(&[deformed])?;
    let mut report = result.report.clone();
    report["rigging"] = rigging_report;
    if !suggested.is_empty() {
        let (markers, loops) = suggested.report();
        report["markers_suggested"] = markers;
        report["loops_suggested"] = loops;
    }
    crate::transfer::add_time(&mut report, "load", load_ms);
    crate::transfer::add_time(&mut report, "backend", context_ms);
    Ok(JobOutput { job, meshes, result, glb, deformed_body_glb, report })
}

/// A body's texture for the export: the one its mesh file brings, else the job's `texture` for it
/// (read as a garment's is), else none. The job's is read even where the file brings one, so that a
/// bad reference is refused whatever the file.
///
/// # Errors
/// As `procedural_texture::garment_texture`: a file that is missing, a data URI that does not decode,
/// bytes that are not PNG or JPEG, each naming the body and the reference.
fn body_texture(reference: Option<&str>, body: &Mesh, fetch: Fetch) -> Result<Option<crate::mesh::Texture>> {
    let from_job = match reference {
        Some(reference) => Some(crate::procedural_texture::garment_texture(reference, body, None, &|uri: &str| fetch(uri).ok().flatten())?),
        None => None,
    };
    Ok(body.texture.clone().or(from_job))
}

/// The folder part of a job-relative uri (`"a/b.gltf"` -> `"a/"`), where its side files are.
fn folder_of(uri: &str) -> &str {
    uri.rfind('/').map(|i| &uri[..=i]).unwrap_or("")
}

// ---- rigging (issue 9): skin weights from a skinned target, rigged export ----

type Rigged = (crate::skin::BodyRig, crate::rigging::RiggedGarments);

/// The target's rig and the rigged garments, and the report's `rigging` section: `null` for a target
/// without a skin; `{"skipped": why}` when its skin cannot be used (the transfer still stands, static).
fn rig_transfer(job: &Job, target: &Mesh, garments: &[Mesh], result: &TransferResult, fetch: Fetch, progress: &mut dyn FnMut(&str)) -> (Option<Rigged>, Value) {
    let uri = &job.target_body.uri;
    let Ok(Some(bytes)) = fetch(uri) else { return (None, Value::Null) };
    let folder = folder_of(uri);
    let body_rig = match crate::skin::read_body_rig(&bytes, uri, &|side: &str| fetch(&format!("{folder}{side}")).ok().flatten(), target) {
        Ok(Some(rig)) => rig,
        Ok(None) => return (None, Value::Null),
        Err(e) => return (None, serde_json::json!({ "skipped": e.to_string() })),
    };
    progress("rigging: skin weights from the target's skin");
    let inputs: Vec<(&[DVec3], &[[u32; 3]])> = result.garments.iter().zip(garments).map(|(p, g)| (p.as_slice(), g.triangles.as_slice())).collect();
    let names: Vec<String> = garments.iter().map(|g| g.name.clone()).collect();
    match crate::rigging::rig_garments(target, &body_rig, &inputs, &names) {
        Ok(rigged) => {
            let report = rigged.report.clone();
            (Some((body_rig, rigged)), report)
        }
        Err(e) => (None, serde_json::json!({ "skipped": e.to_string() })),
    }
}

/// The result `.glb`: `items` (the garments, then the target body when `with_body`), bound to the
/// target's skeleton with its clips when `rigged`.
fn rigged_glb(rigged: Option<&Rigged>, items: &[ExportItem], with_body: bool) -> Result<Vec<u8>> {
    let Some((body_rig, garments)) = rigged else { return write_glb(items) };
    let mut skins: Vec<Option<&crate::skin::VertexSkin>> = garments.fitted.iter().map(|f| Some(&f.skin)).collect();
    if with_body {
        skins.push(Some(&body_rig.skin));
    }
    crate::gltf_export::write_rigged_glb(items, &crate::gltf_export::ExportRig { rig: &body_rig.rig, skins: &skins })
}

/// The `suggest` verb (issue 17): `job_text` with every target it leaves out suggested, as job text
/// (pretty JSON), and what was suggested (`{"markers_suggested": [...], "loops_suggested": [...],
/// "body_plan": ...}`).
///
/// # Errors
/// As `Job::parse`, `load_job_meshes` and `suggest::complete_job`.
pub fn suggest_job_file(job_text: &str, job_name: &str, fetch: Fetch) -> Result<(String, Value)> {
    let mut job = Job::parse(job_text, job_name)?;
    let meshes = load_job_meshes(&job, job_name, fetch)?;
    let suggested = crate::suggest::complete_job(&mut job, &meshes.source, &meshes.target).map_err(|e| Error::input(format!("{job_name}: {e}")))?;
    let (markers, loops) = suggested.report();
    let text = serde_json::to_string_pretty(&job).map_err(|e| Error::input(format!("{job_name}: the completed job could not be written ({e})")))?;
    Ok((text, serde_json::json!({ "markers_suggested": markers, "loops_suggested": loops, "body_plan": suggested.plan.map(|p| p.name()), "summary": suggested.summary() })))
}

/// A marker move's preview (issue 18) of the job file `job_text` (`job_name` in messages) from what
/// `session`'s last run left (`TransferSession::keep_for_marker_edits`): per garment (job order) its
/// render-vertex positions and normals in the `.glb`'s vertex order, and what was done (JSON).
///
/// # Errors
/// `Error::Input` when there is no run to preview from or the job differs from its job in more than
/// its markers' targets; as `Job::parse` and `marker_preview::EditState::preview`.
pub fn preview_job_file(session: &TransferSession, job_text: &str, job_name: &str, now_ms: &dyn Fn() -> f64) -> Result<(Vec<(Vec<f32>, Vec<f32>)>, Value)> {
    let job = Job::parse(job_text, job_name)?;
    let edits = session.edits().ok_or_else(|| Error::input(format!("{job_name}: no transfer to preview from: transfer first")))?;
    let preview = edits.preview(&job, now_ms)?;
    Ok((edits.render_positions(&preview.garments), preview.report))
}
