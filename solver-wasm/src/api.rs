//! The WebAssembly boundary: the only file with `#[wasm_bindgen]`.
//!
//! A `Session` owns the meshes a user loaded (in the browser's Worker or in the Node command line).
//! Everything crosses as flat typed arrays, strings and JSON; the core never sees a JS type. Core
//! errors become JS `Error`s carrying the core's message, so the app can show them as they are.

use std::collections::HashMap;

use glam::DVec3;
use js_sys::{Function, Uint8Array};
use wasm_bindgen::prelude::*;

use crate::bvh::Bvh;
use crate::error::Error;
use crate::gltf_export::{write_glb, ExportItem};
use crate::import::read_mesh;
use crate::inspect::mesh_figures;
use crate::mesh::{Mesh, RenderBuffers};
use crate::topology::Topology;

/// The core's error as a JS `Error` carrying its message and, as `kind`, `Error::kind_name`, so that
/// the app and the command line tell bad input (the user's to fix) from a solver failure (ours).
fn to_js(error: Error) -> JsError {
    let thrown = JsError::new(&error.to_string());
    let value: JsValue = thrown.clone().into();
    let _ = js_sys::Reflect::set(&value, &JsValue::from_str("kind"), &JsValue::from_str(error.kind_name()));
    thrown
}

struct LoadedMesh {
    mesh: Mesh,
    topology: Topology,
    render: RenderBuffers,
    bvh: Option<Bvh>,
}

/// The solver's state for one user: loaded meshes and the side files they may refer to.
#[wasm_bindgen]
pub struct Session {
    meshes: Vec<Option<LoadedMesh>>,
    files: HashMap<String, Vec<u8>>,
}

impl Default for Session {
    fn default() -> Self {
        Self::new()
    }
}

#[wasm_bindgen]
impl Session {
    #[wasm_bindgen(constructor)]
    pub fn new() -> Session {
        console_error_panic_hook::set_once();
        Session { meshes: Vec::new(), files: HashMap::new() }
    }

    /// Registers a side file (a `.gltf`'s `.bin` or images, an OBJ's `.mtl` and textures) by name.
    pub fn add_file(&mut self, name: &str, bytes: &[u8]) {
        self.files.insert(name.to_owned(), bytes.to_vec());
    }

    /// Forgets every side file.
    pub fn clear_files(&mut self) {
        self.files.clear();
    }

    /// Loads a mesh file (`.obj`, `.glb`, `.gltf` by extension) and returns its id. Side files come
    /// from `add_file`, then from `resolve(name) -> Uint8Array | undefined` when given.
    pub fn load_mesh(&mut self, name: &str, bytes: &[u8], resolve: Option<Function>) -> Result<u32, JsError> {
        let files = &self.files;
        let lookup = |file: &str| -> Option<Vec<u8>> {
            if let Some(bytes) = files.get(file) {
                return Some(bytes.clone());
            }
            let resolve = resolve.as_ref()?;
            let value = resolve.call1(&JsValue::NULL, &JsValue::from_str(file)).ok()?;
            value.dyn_ref::<Uint8Array>().map(Uint8Array::to_vec)
        };
        let mesh = read_mesh(name, bytes, &lookup).map_err(to_js)?;
        let topology = Topology::new(&mesh);
        let render = mesh.render_buffers();
        self.meshes.push(Some(LoadedMesh { mesh, topology, render, bvh: None }));
        Ok((self.meshes.len() - 1) as u32)
    }

    /// Releases a mesh; its id is not reused.
    pub fn free_mesh(&mut self, id: u32) {
        if let Some(slot) = self.meshes.get_mut(id as usize) {
            *slot = None;
        }
    }

    /// The sewing pattern of a loaded garment (issue 22, `pattern.rs`) at `metres_per_unit`, with a
    /// seam allowance in metres, each chart cut in two up to `cut_depth` times where it flattens
    /// badly: JSON `{ "svg": sheet, "figures": per panel and seam }`.
    pub fn pattern(&self, id: u32, metres_per_unit: f64, seam_allowance: f64, cut_depth: u32) -> Result<String, JsError> {
        let pattern = self.pattern_of(id, metres_per_unit, seam_allowance, cut_depth)?;
        serde_json::to_string(&serde_json::json!({ "svg": crate::pattern::svg(&pattern), "figures": crate::pattern::figures(&pattern) })).map_err(|e| JsError::new(&e.to_string()))
    }

    /// The sewing pattern of `pattern` tiled on `paper` ("a4" or "letter") as PDF bytes.
    pub fn pattern_pdf(&self, id: u32, metres_per_unit: f64, seam_allowance: f64, cut_depth: u32, paper: &str) -> Result<Vec<u8>, JsError> {
        let paper = match paper {
            "a4" => crate::pattern::Paper::A4,
            "letter" => crate::pattern::Paper::Letter,
            other => return Err(to_js(Error::input(format!("pattern: the paper '{other}' is not known; give a4 or letter")))),
        };
        Ok(crate::pattern::pdf(&self.pattern_of(id, metres_per_unit, seam_allowance, cut_depth)?, paper))
    }

    /// The mesh's figures as JSON (see `inspect::MeshFigures`).
    pub fn inspect(&self, id: u32) -> Result<String, JsError> {
        let loaded = self.loaded(id)?;
        serde_json::to_string(&mesh_figures(&loaded.mesh, &loaded.topology)).map_err(|e| JsError::new(&e.to_string()))
    }

    /// #R x 3 render positions (one render vertex per UV wedge).
    pub fn render_positions(&self, id: u32) -> Result<Vec<f32>, JsError> {
        Ok(self.loaded(id)?.render.positions.clone())
    }

    /// #R x 3 unit normals.
    pub fn render_normals(&self, id: u32) -> Result<Vec<f32>, JsError> {
        Ok(self.loaded(id)?.render.normals.clone())
    }

    /// #R x 2 UVs (glTF convention: v down); empty without UVs.
    pub fn render_uvs(&self, id: u32) -> Result<Vec<f32>, JsError> {
        Ok(self.loaded(id)?.render.uvs.clone())
    }

    /// #F x 3 render indices; render triangle k is solver triangle k.
    pub fn render_indices(&self, id: u32) -> Result<Vec<u32>, JsError> {
        Ok(self.loaded(id)?.render.indices.clone())
    }

    /// #R solver vertex of each render vertex.
    pub fn render_vertex_to_vertex(&self, id: u32) -> Result<Vec<u32>, JsError> {
        Ok(self.loaded(id)?.render.render_to_vertex.clone())
    }

    /// The encoded base-colour texture, empty when there is none.
    pub fn texture_bytes(&self, id: u32) -> Result<Vec<u8>, JsError> {
        Ok(self.loaded(id)?.mesh.texture.as_ref().map(|t| t.bytes.clone()).unwrap_or_default())
    }

    /// "image/png", "image/jpeg", or "" without a texture.
    pub fn texture_mime(&self, id: u32) -> Result<String, JsError> {
        Ok(self.loaded(id)?.mesh.texture.as_ref().map(|t| t.mime_type.clone()).unwrap_or_default())
    }

    /// The surface point nearest to (x, y, z) as JSON
    /// `{face, barycentric: [a, b, c], position: [x, y, z], vertex, distance}`.
    pub fn closest_point(&mut self, id: u32, x: f64, y: f64, z: f64) -> Result<String, JsError> {
        let query = DVec3::new(x, y, z);
        if !query.is_finite() {
            return Err(JsError::new(&format!("closest_point: the query point ({x}, {y}, {z}) is not finite")));
        }
        let loaded = self.loaded_mut(id)?;
        if loaded.bvh.is_none() {
            loaded.bvh = Some(Bvh::new(&loaded.mesh));
        }
        let hit = loaded.bvh.as_ref().and_then(|bvh| bvh.closest_point(query)).ok_or_else(|| JsError::new(&format!("{}: the mesh has no triangles", loaded.mesh.name)))?;
        let vertex = hit.point.nearest_vertex(&loaded.mesh);
        Ok(serde_json::json!({
            "face": hit.point.face,
            "barycentric": hit.point.barycentric,
            "position": hit.position.to_array(),
            "vertex": vertex,
            "distance": hit.distance,
        })
        .to_string())
    }

    /// A `.glb` holding the given meshes, one node each, in order.
    pub fn export_glb(&self, ids: &[u32]) -> Result<Vec<u8>, JsError> {
        let mut items = Vec::with_capacity(ids.len());
        for &id in ids {
            let loaded = self.loaded(id)?;
            items.push(ExportItem {
                name: loaded.mesh.name.clone(),
                buffers: loaded.render.clone(),
                texture: loaded.mesh.texture.clone(),
                material_name: loaded.mesh.material_name.clone(),
            });
        }
        write_glb(&items).map_err(to_js)
    }
}

/// A monotonic clock in milliseconds: `performance.now()` where the host has it (browsers, Node).
fn now_ms() -> f64 {
    let performance = js_sys::Reflect::get(&js_sys::global(), &JsValue::from_str("performance")).ok();
    let now = performance.as_ref().and_then(|p| js_sys::Reflect::get(p, &JsValue::from_str("now")).ok());
    match (performance, now.and_then(|f| f.dyn_into::<Function>().ok())) {
        (Some(performance), Some(now)) => now.call0(&performance).ok().and_then(|v| v.as_f64()).unwrap_or_else(js_sys::Date::now),
        _ => js_sys::Date::now(),
    }
}

/// Runs the sparse-solver benchmark (`bench_systems`) on the given body and shirt OBJ files and
/// returns the report as JSON; `options` is a JSON `BenchOptions` (or empty for the defaults).
#[cfg(feature = "bench")]
#[wasm_bindgen]
pub fn run_solver_benchmark(body_obj: &[u8], shirt_obj: &[u8], options: &str) -> Result<String, JsError> {
    let options: crate::bench_systems::BenchOptions =
        if options.trim().is_empty() { Default::default() } else { serde_json::from_str(options).map_err(|e| JsError::new(&format!("benchmark options: {e}")))? };
    let report = crate::bench_systems::run_benchmark_suite(body_obj, shirt_obj, &options, &now_ms).map_err(to_js)?;
    serde_json::to_string(&report).map_err(|e| JsError::new(&e.to_string()))
}

/// Times the scale stage (`bench_stages::scale_stage_benchmark`) and returns the medians as JSON.
#[cfg(feature = "bench")]
#[wasm_bindgen]
pub fn run_scale_benchmark(body_obj: &[u8], preset_json: &str, runs: u32) -> Result<String, JsError> {
    let timings = crate::bench_stages::scale_stage_benchmark(body_obj, preset_json, runs as usize, &now_ms).map_err(to_js)?;
    serde_json::to_string(&timings).map_err(|e| JsError::new(&e.to_string()))
}

/// Times the texture stage on a job's first garment (`texture_bench::texture_benchmark`): the
/// whole stage and the re-solve after one more dab, medians of `runs`, as JSON.
#[cfg(feature = "bench")]
#[wasm_bindgen]
pub fn run_texture_benchmark(job_text: &str, job_name: &str, resolve: &Function, runs: u32) -> Result<String, JsError> {
    let fetch = |uri: &str| -> Option<Vec<u8>> { resolve.call1(&JsValue::NULL, &JsValue::from_str(uri)).ok()?.dyn_ref::<Uint8Array>().map(Uint8Array::to_vec) };
    let job = crate::job::Job::parse(job_text, job_name).map_err(to_js)?;
    let load = |uri: &str| -> Result<Mesh, Error> {
        let bytes = fetch(uri).ok_or_else(|| Error::input(format!("{job_name}: the file '{uri}' is missing")))?;
        let folder = uri.rfind('/').map(|i| &uri[..=i]).unwrap_or("");
        read_mesh(uri, &bytes, &|side: &str| fetch(&format!("{folder}{side}")))
    };
    let (source, target) = (load(&job.source_body.uri).map_err(to_js)?, load(&job.target_body.uri).map_err(to_js)?);
    let garments: Vec<Mesh> = job.garments.iter().map(|g| load(&g.uri)).collect::<Result<_, _>>().map_err(to_js)?;
    let report = crate::texture_bench::texture_benchmark(&job, &source, &target, &garments, runs as usize, &now_ms).map_err(to_js)?;
    Ok(report.to_string())
}

/// What `transfer_job` returns: the result `.glb`, the report, and the deformed source body.
#[wasm_bindgen]
pub struct TransferOutput {
    glb: Vec<u8>,
    report: String,
    deformed_body_glb: Vec<u8>,
    /// Per garment, what its texture editor needs (texture editor block below).
    texture_seeds: Vec<Option<TextureSeed>>,
}

#[wasm_bindgen]
impl TransferOutput {
    /// The transferred garments (and the target body when asked) as a `.glb`.
    pub fn glb(&self) -> Vec<u8> {
        self.glb.clone()
    }

    /// The report (SPEC section 4) as JSON.
    pub fn report(&self) -> String {
        self.report.clone()
    }

    /// The source body deformed into the target's shape, as a `.glb` (same triangles, same order).
    pub fn deformed_body_glb(&self) -> Vec<u8> {
        self.deformed_body_glb.clone()
    }
}

/// Runs a job file (SPEC section 2). `resolve(uri) -> Uint8Array | undefined` returns the bytes of a
/// file the job names, relative to the job; `progress(line)` receives one line per stage.
/// Empties the correspondence cache of this thread, so that the next transfer solves it again (for
/// the benchmark, which times the solve itself).
#[wasm_bindgen]
pub fn forget_cached_correspondence() {
    crate::correspondence::forget_cached_correspondence();
}

#[wasm_bindgen]
pub fn transfer_job(job_text: &str, job_name: &str, resolve: &Function, progress: Option<Function>, with_body: bool) -> Result<TransferOutput, JsError> {
    // A resolver that throws is not a missing file: what it threw is kept and said (issue 19).
    let thrown: std::cell::RefCell<Option<String>> = std::cell::RefCell::new(None);
    let fetch = |uri: &str| -> Option<Vec<u8>> {
        match resolve.call1(&JsValue::NULL, &JsValue::from_str(uri)) {
            Ok(value) => value.dyn_ref::<Uint8Array>().map(Uint8Array::to_vec),
            Err(error) => {
                let why = error.dyn_ref::<js_sys::Error>().map_or_else(|| format!("{error:?}"), |e| String::from(e.message()));
                thrown.borrow_mut().get_or_insert(format!("reading '{uri}' failed: {why}"));
                None
            }
        }
    };
    let load_start = now_ms();
    let job = crate::job::Job::parse(job_text, job_name).map_err(to_js)?;
    let load = |uri: &str, role: &str| -> Result<Mesh, Error> {
        let bytes = fetch(uri).ok_or_else(|| match thrown.borrow_mut().take() {
            Some(why) => Error::input(format!("{job_name}: the {role} file '{uri}' could not be read ({why})")),
            None => Error::input(format!("{job_name}: the {role} file '{uri}' is missing")),
        })?;
        let folder = uri.rfind('/').map(|i| &uri[..=i]).unwrap_or("");
        read_mesh(uri, &bytes, &|side: &str| fetch(&format!("{folder}{side}")))
    };
    let source = load(&job.source_body.uri, "source body").map_err(to_js)?;
    let target = load(&job.target_body.uri, "target body").map_err(to_js)?;
    let garments: Vec<Mesh> = job.garments.iter().map(|g| load(&g.uri, "garment")).collect::<Result<_, _>>().map_err(to_js)?;
    // SPEC section 4's `load`: parsing the job and reading its meshes, which happen here, before the
    // stages run_transfer times
    let load_ms = now_ms() - load_start;
    let mut report_progress = |line: &str| {
        if let Some(callback) = &progress {
            let _ = callback.call1(&JsValue::NULL, &JsValue::from_str(line));
        }
    };
    let mut result = crate::transfer::run_transfer(&job, &source, &target, &garments, &now_ms, &mut report_progress).map_err(to_js)?;
    // rigging (issue 9): a skinned target rigs the garments to its skeleton
    let (rigged, rigging_report) = rig_transfer(&job, &target, &garments, &result, &fetch, &mut report_progress);
    // the figures are those of what is written: the rigged rest shape where there is one
    if let Some((_, rigged)) = &rigged {
        result.remeasure(&job, &target, &garments, &rigged.positions, "rigged rest shape").map_err(to_js)?;
    }
    let mut items: Vec<ExportItem> = Vec::with_capacity(garments.len() + 1);
    for (k, (g, positions)) in garments.iter().zip(&result.garments).enumerate() {
        let positions = rigged.as_ref().map_or(positions, |(_, r)| &r.positions[k]); // rigging: the rigged rest shape
                                                                                     // texture stage: the new UVs, and the job's texture (built-in, data URI or file) or the garment's own
        let uvs = result.garment_uvs.get(k).filter(|uvs| !uvs.is_empty()).unwrap_or(&g.uvs);
        let dab = job.texture_weights.iter().find(|d| d.garment == k);
        let texture = match job.garments[k].texture.as_deref() {
            Some(reference) => Some(crate::procedural_texture::garment_texture(reference, g, dab, &fetch).map_err(to_js)?),
            None => g.texture.clone(),
        };
        items.push(ExportItem { name: g.name.clone(), buffers: g.render_buffers_with(positions, uvs), texture, material_name: g.material_name.clone() });
    }
    if with_body {
        items.push(ExportItem { name: "target_body".into(), buffers: target.render_buffers(), texture: target.texture.clone(), material_name: target.material_name.clone() });
    }
    let glb = rigged_glb(rigged.as_ref(), &items, with_body).map_err(to_js)?;
    let deformed =
        ExportItem { name: format!("{}_deformed", source.name), buffers: source.render_buffers_with(&result.deformed_body, &source.uvs), texture: None, material_name: None };
    let deformed_body_glb = write_glb(&[deformed]).map_err(to_js)?;
    let mut report = result.report.clone();
    report["rigging"] = rigging_report;
    crate::transfer::add_load_time(&mut report, load_ms);
    let report = serde_json::to_string_pretty(&report).map_err(|e| JsError::new(&e.to_string()))?;
    let texture_seeds = texture_seeds(&job, &garments, &result);
    Ok(TransferOutput { glb, report, deformed_body_glb, texture_seeds })
}

// ---- rigging (issue 9): skin weights from a skinned target, rigged export ----

type Rigged = (crate::skin::BodyRig, crate::rigging::RiggedGarments);

/// The target's rig and the rigged garments, and the report's `rigging` section: `null` for a target
/// without a skin; `{"skipped": why}` when its skin cannot be used (the transfer still stands, static).
fn rig_transfer(
    job: &crate::job::Job,
    target: &Mesh,
    garments: &[Mesh],
    result: &crate::transfer::TransferResult,
    fetch: &dyn Fn(&str) -> Option<Vec<u8>>,
    progress: &mut dyn FnMut(&str),
) -> (Option<Rigged>, serde_json::Value) {
    let uri = &job.target_body.uri;
    let Some(bytes) = fetch(uri) else { return (None, serde_json::Value::Null) };
    let folder = uri.rfind('/').map(|i| &uri[..=i]).unwrap_or("");
    let body_rig = match crate::skin::read_body_rig(&bytes, uri, &|side: &str| fetch(&format!("{folder}{side}")), target) {
        Ok(Some(rig)) => rig,
        Ok(None) => return (None, serde_json::Value::Null),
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
fn rigged_glb(rigged: Option<&Rigged>, items: &[ExportItem], with_body: bool) -> Result<Vec<u8>, Error> {
    let Some((body_rig, garments)) = rigged else { return write_glb(items) };
    let mut skins: Vec<Option<&crate::skin::VertexSkin>> = garments.fitted.iter().map(|f| Some(&f.skin)).collect();
    if with_body {
        skins.push(Some(&body_rig.skin));
    }
    crate::gltf_export::write_rigged_glb(items, &crate::gltf_export::ExportRig { rig: &body_rig.rig, skins: &skins })
}

// ---- app tools: loops and markers ----

/// The loop tool's solver for one body (the browser's live loop editing): the geodesic data and the
/// BVH are built once, then `measure` solves a loop and `move_point` re-solves only the two segments
/// next to the moved point (`geodesic::LoopPath`). Owns a copy of the mesh, so the session's mesh
/// can be freed meanwhile.
#[wasm_bindgen]
pub struct LoopEditor {
    mesh: Mesh,
    topology: Topology,
    bvh: Bvh,
    solver: crate::geodesic_path::GeodesicSolver,
    /// The last geodesic loop measured, which `move_point` edits.
    live: Option<crate::geodesic::LoopPath>,
}

#[wasm_bindgen]
impl Session {
    /// A loop editor for mesh `id`.
    pub fn loop_editor(&self, id: u32) -> Result<LoopEditor, JsError> {
        let loaded = self.loaded(id)?;
        let mesh = loaded.mesh.clone();
        let topology = Topology::new(&mesh);
        let bvh = Bvh::new(&mesh);
        let solver = crate::geodesic_path::GeodesicSolver::new(&mesh, &topology);
        Ok(LoopEditor { mesh, topology, bvh, solver, live: None })
    }
}

#[wasm_bindgen]
impl LoopEditor {
    /// Measures the closed loop `name` through `points_flat` (#P x 3 positions, snapped to the
    /// surface) the `measure` way ("geodesic" or "tape"; empty = geodesic). Returns JSON
    /// `{length, path: #Q x 3 polyline positions (closed, first not repeated), points: #P x 3 snapped}`.
    pub fn measure(&mut self, name: &str, points_flat: &[f64], measure: &str) -> Result<String, JsError> {
        let measure: crate::geodesic::LoopMeasure = match measure {
            "" | "geodesic" => crate::geodesic::LoopMeasure::Geodesic,
            "tape" => crate::geodesic::LoopMeasure::Tape,
            other => return Err(JsError::new(&format!("loop '{name}': unknown measure '{other}' (geodesic or tape)"))),
        };
        let points = self.snapped(name, points_flat)?;
        self.live = None;
        let measured = match measure {
            crate::geodesic::LoopMeasure::Geodesic => {
                let path = crate::geodesic::LoopPath::new(&self.solver, name, &points).map_err(to_js)?;
                let measured = path.to_surface_loop();
                self.live = Some(path);
                measured
            }
            crate::geodesic::LoopMeasure::Tape => crate::geodesic::measure_loop(&self.mesh, &self.topology, name, &points, measure).map_err(to_js)?,
        };
        Ok(self.loop_json(&measured))
    }

    /// Moves point `index` of the last geodesic loop measured to the surface point nearest
    /// (x, y, z), re-solving its two segments; returns the JSON of `measure`. On error the loop is
    /// left as it was.
    pub fn move_point(&mut self, index: u32, x: f64, y: f64, z: f64) -> Result<String, JsError> {
        let live = self.live.as_ref().ok_or_else(|| JsError::new("move_point: no geodesic loop is being edited (call measure first)"))?;
        let name = live.name.clone();
        let point = self.snapped(&name, &[x, y, z])?[0];
        let live = self.live.as_mut().ok_or_else(|| JsError::new("move_point: no loop is being edited"))?;
        live.move_point(&self.solver, index as usize, point).map_err(to_js)?;
        let measured = live.to_surface_loop();
        Ok(self.loop_json(&measured))
    }
}

impl LoopEditor {
    fn snapped(&self, name: &str, points_flat: &[f64]) -> Result<Vec<crate::mesh::SurfacePoint>, JsError> {
        if points_flat.len() % 3 != 0 {
            return Err(JsError::new(&format!("loop '{name}': {} coordinates is not a list of 3D points", points_flat.len())));
        }
        let positions: Vec<DVec3> = points_flat.chunks_exact(3).map(|c| DVec3::new(c[0], c[1], c[2])).collect();
        crate::geodesic::snap_points(&self.mesh, &self.bvh, &positions, name).map_err(to_js)
    }

    fn loop_json(&self, measured: &crate::geodesic::SurfaceLoop) -> String {
        let flat = |points: &[crate::mesh::SurfacePoint]| -> Vec<f64> { points.iter().flat_map(|p| p.position(&self.mesh).to_array()).collect() };
        serde_json::json!({ "length": measured.length, "path": flat(&measured.path), "points": flat(&measured.points) }).to_string()
    }
}

impl Session {
    /// The sewing pattern of loaded mesh `id` (for `pattern` and `pattern_pdf`).
    fn pattern_of(&self, id: u32, metres_per_unit: f64, seam_allowance: f64, cut_depth: u32) -> Result<crate::pattern::Pattern, JsError> {
        let mesh = &self.loaded(id)?.mesh;
        let options = crate::pattern::PatternOptions { seam_allowance, max_cut_depth: cut_depth as usize, ..crate::pattern::PatternOptions::new(metres_per_unit) };
        crate::pattern::make_pattern(mesh, &mesh.positions, &options).map_err(to_js)
    }

    fn loaded(&self, id: u32) -> Result<&LoadedMesh, JsError> {
        self.meshes.get(id as usize).and_then(Option::as_ref).ok_or_else(|| JsError::new(&format!("no mesh with id {id} is loaded")))
    }

    fn loaded_mut(&mut self, id: u32) -> Result<&mut LoadedMesh, JsError> {
        self.meshes.get_mut(id as usize).and_then(Option::as_mut).ok_or_else(|| JsError::new(&format!("no mesh with id {id} is loaded")))
    }
}

// ==== texture editor (TEXTURE helper; issue 5) ====================================================
//
// The app's live texture brushing on one transferred garment. `transfer_job` keeps, per garment with
// UVs, what the editor needs (`TextureSeed`: the source garment, its fitted positions, the job's
// dabs and texture options, the stage's UVs). JS:
//
//   const editor = output.texture_editor(0);          // garment index in the job
//   editor.set_dabs(JSON.stringify(job.texture_weights)); // SPEC section 2 dabs, garment space
//   const figures = JSON.parse(editor.solve());        // eq. 4 re-solve (warm start, see solve)
//   geometry.attributes.uv.array.set(editor.uvs());   // #R x 2, the glb primitive's vertex order
//   const overlay = editor.weights();                   // #R vertex weights (1 = unbrushed)
//
// `set_dabs` takes the job's whole `texture_weights` list: dabs of other garments are skipped, and a
// refused dab is named by its index in that list; on error the editor keeps its previous dabs.
// `solve` returns JSON `{garment, iterations, final_change, converged, tolerance, stiffened_triangles,
// step_backs, accelerated, weighted_triangles, ms, before, after}` (see `TextureSolution`), `before`/`after` being SPEC section 5
// `TextureFigures` (`texture_anisotropy`, `texture_anisotropy_weighted` over the brushed region or
// null, `texture_scale_spread`, `uv_flips`, `seam_density_mismatch`, `degenerate`) of the source UVs
// and of the new UVs on the fitted garment. The editor owns copies: the `TransferOutput` may be freed.

/// What `TransferOutput::texture_editor` needs of one garment.
struct TextureSeed {
    garment: Mesh,
    positions: Vec<DVec3>,
    uvs: Vec<glam::DVec2>,
    dabs: Vec<crate::job::WeightDab>,
    options: crate::texture::TextureOptions,
}

/// Per garment of `job` (job order), the texture editor's seed (`None` without UVs).
fn texture_seeds(job: &crate::job::Job, garments: &[Mesh], result: &crate::transfer::TransferResult) -> Vec<Option<TextureSeed>> {
    garments
        .iter()
        .enumerate()
        .map(|(k, g)| {
            let uvs = result.garment_uvs.get(k).filter(|u| !u.is_empty())?;
            Some(TextureSeed {
                garment: g.clone(),
                positions: result.garments.get(k)?.clone(),
                uvs: uvs.clone(),
                dabs: job.texture_weights.iter().filter(|d| d.garment == k).cloned().collect(),
                options: job.options.texture.clone(),
            })
        })
        .collect()
}

/// Live texture re-solves of one transferred garment after brush strokes (see the block comment).
#[wasm_bindgen]
pub struct TextureEditor {
    index: usize,
    garment_count: usize,
    garment: Mesh,
    positions: Vec<DVec3>,
    solver: crate::texture::TextureSolver,
    /// #W current UVs (the stage's until the first `solve`).
    uvs: Vec<glam::DVec2>,
    /// The dabs in use (this garment's), for the weighted region.
    dabs: Vec<crate::job::WeightDab>,
}

#[wasm_bindgen]
impl TransferOutput {
    /// The texture editor of garment `garment` (job order), starting from the job's dabs and the
    /// texture stage's UVs. Errors for an index out of range or a garment without UVs.
    pub fn texture_editor(&self, garment: u32) -> Result<TextureEditor, JsError> {
        let count = self.texture_seeds.len();
        let seed = self
            .texture_seeds
            .get(garment as usize)
            .ok_or_else(|| JsError::new(&format!("texture_editor: garment {garment} is not in the job ({count} garments)")))?
            .as_ref()
            .ok_or_else(|| JsError::new(&format!("texture_editor: garment {garment} has no texture coordinates (UVs), so it has no texture to edit")))?;
        let refs: Vec<(usize, &crate::job::WeightDab)> = seed.dabs.iter().enumerate().collect();
        let weights = crate::texture::vertex_weights(&seed.garment.positions, &seed.garment.name, &refs).map_err(to_js)?;
        let solver = crate::texture::TextureSolver::new(&seed.garment, &seed.positions, &weights, &seed.options).map_err(to_js)?;
        Ok(TextureEditor {
            index: garment as usize,
            garment_count: count,
            garment: seed.garment.clone(),
            positions: seed.positions.clone(),
            solver,
            uvs: seed.uvs.clone(),
            dabs: seed.dabs.clone(),
        })
    }
}

#[wasm_bindgen]
impl TextureEditor {
    /// Replaces the brush dabs with `dabs_json`, a JSON array of SPEC section 2 dabs
    /// (`{garment, center: [x, y, z], radius, weight}`, garment space); dabs of other garments are
    /// skipped. Refuses (naming the dab by its index in the array) a non-finite centre, a radius
    /// that is not positive, a weight that is NaN or negative, a dab that reaches no vertex, or a
    /// garment index beyond the job's; the previous dabs then stay.
    pub fn set_dabs(&mut self, dabs_json: &str) -> Result<(), JsError> {
        let shape = "{garment, center: [x, y, z], radius, weight}";
        let values: Vec<serde_json::Value> = serde_json::from_str(dabs_json).map_err(|e| JsError::new(&format!("set_dabs: not a JSON array of dabs {shape}: {e}")))?;
        let dabs = values
            .into_iter()
            .enumerate()
            .map(|(k, v)| {
                serde_json::from_value::<crate::job::WeightDab>(v)
                    .map_err(|e| JsError::new(&format!("texture weight {k}: not a dab {shape} ({e}; NaN and infinities arrive as null)")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        if let Some((k, d)) = dabs.iter().enumerate().find(|(_, d)| d.garment >= self.garment_count) {
            return Err(JsError::new(&format!("texture weight {k}: names garment {}, but the job has {}", d.garment, self.garment_count)));
        }
        let mine: Vec<(usize, &crate::job::WeightDab)> = dabs.iter().enumerate().filter(|(_, d)| d.garment == self.index).collect();
        let weights = crate::texture::vertex_weights(&self.garment.positions, &self.garment.name, &mine).map_err(to_js)?;
        self.solver.set_weights(&weights).map_err(to_js)?;
        self.dabs = mine.into_iter().map(|(_, d)| d.clone()).collect();
        Ok(())
    }

    /// Re-solves the UVs (eq. 4) for the current dabs; returns the JSON of the block comment.
    /// Warm start from the current UVs (the stage's, then the previous solve's) with the solver's
    /// kept proxy matrix (`texture.rs`), so brushing continues the previous solve.
    pub fn solve(&mut self) -> Result<String, JsError> {
        let start = now_ms();
        let solution = self.solver.solve(Some(&self.uvs)).map_err(to_js)?;
        let ms = now_ms() - start;
        self.uvs = solution.uvs;
        let heavy = self.solver.heavy_triangles();
        let weighted = heavy.iter().any(|&h| h).then_some(heavy);
        let g = &self.garment;
        let base = crate::texture_metrics::TextureInput {
            source_positions: &g.positions,
            source_uvs: &g.uvs,
            positions: &self.positions,
            uvs: &g.uvs,
            triangles: &g.triangles,
            triangle_uvs: &g.triangle_uvs,
            weighted,
        };
        let before = crate::texture_metrics::texture_figures(&base).map_err(to_js)?;
        let after = crate::texture_metrics::texture_figures(&crate::texture_metrics::TextureInput { uvs: &self.uvs, ..base }).map_err(to_js)?;
        Ok(serde_json::json!({
            "garment": self.index,
            "iterations": solution.iterations,
            "final_change": solution.final_change,
            "converged": solution.converged,
            "tolerance": self.solver.options().tolerance,
            "stiffened_triangles": solution.stiffened,
            "step_backs": solution.step_backs,
            "accelerated": solution.accelerated,
            "weighted_triangles": heavy.iter().filter(|&&h| h).count(),
            "ms": ms,
            "before": before,
            "after": after,
        })
        .to_string())
    }

    /// #R x 2 UVs (glTF convention, v down), in the render-vertex order of the garment's primitive
    /// in the exported `.glb` (one render vertex per UV wedge).
    pub fn uvs(&self) -> Vec<f32> {
        self.uvs.iter().flat_map(|uv| [uv.x as f32, uv.y as f32]).collect()
    }

    /// #R vertex weights (1 plus the dabs reaching the vertex), per render vertex, for a weight
    /// overlay.
    pub fn weights(&self) -> Vec<f32> {
        let w = self.solver.weights();
        self.garment.uv_vertex.iter().map(|&v| w[v as usize] as f32).collect()
    }

    /// The number of render vertices (#R).
    pub fn render_vertex_count(&self) -> u32 {
        self.uvs.len() as u32
    }

    /// The dabs in use (this garment's), as a JSON array.
    pub fn dabs(&self) -> String {
        serde_json::to_string(&self.dabs).unwrap_or_else(|_| "[]".into())
    }
}
// ==== end texture editor ==========================================================================

// ---- robustness (issue 8): the size limits, stated before loading ----

/// The mesh size limits as JSON `{max_file_bytes, max_triangles, text}`, for `--help` and the page.
#[wasm_bindgen]
pub fn mesh_limits() -> String {
    serde_json::json!({
        "max_file_bytes": crate::import::MAX_FILE_BYTES,
        "max_triangles": crate::import::MAX_TRIANGLES,
        "text": crate::import::limits_text(),
    })
    .to_string()
}

// ---- large meshes (issue 7): the heap's figures, for the memory-per-stage benchmarks ----

/// `{live_bytes, peak_bytes, linear_memory_bytes}` as JSON (`memory_stats.rs`); `reset` starts a
/// new peak at the bytes live now, after reading.
#[wasm_bindgen]
pub fn memory_stats(reset: bool) -> String {
    let stats = crate::memory_stats::memory_stats();
    if reset {
        crate::memory_stats::reset_peak();
    }
    serde_json::to_string(&stats).unwrap_or_default()
}
// ---- end large meshes ----

/// Test hook (issue 8): panics inside the module, so the app's recovery from a crashed solver can be
/// tested end to end. The page sends it only when opened with `?debug-faults`. Only in builds with the
/// `debug-faults` feature (the test packages, never the shipped ones).
#[cfg(feature = "debug-faults")]
#[wasm_bindgen]
pub fn debug_panic(why: &str) {
    panic!("debug panic: {why}");
}
