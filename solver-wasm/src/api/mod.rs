//! The WebAssembly boundary: the only module with `#[wasm_bindgen]`, one file per class, each only
//! forwarding to the core.
//! - `session`: the meshes a user loaded (`Session`): import, render buffers, picking, export, patterns.
//! - `transfer`: job files run one after another (`Transferer` -> `TransferOutput`), through
//!   `pipeline::run_job_file`.
//! - `suggest`: a job's left-out targets suggested (`suggest_job`, through `pipeline::suggest_job_file`),
//!   and its bodies' frames for the app's mirror (`body_frames`).
//! - `loop_editor`: live loop measuring for the loop tool.
//! - `texture_editor`: live texture re-solves after brush strokes.
//! - here: errors across the boundary, the clock, the size limits, the heap's figures, and (features
//!   `bench`, `debug-faults`) the benchmarks and the fault hook.
//!
//! Everything crosses as flat typed arrays, strings and JSON; the core never sees a JS type. Core
//! errors become JS `Error`s carrying the core's message and kind, so the app can show them as they are.

use js_sys::Function;
#[cfg(feature = "bench")]
use js_sys::Uint8Array;
use wasm_bindgen::prelude::*;

use crate::error::Error;

mod loop_editor;
mod session;
mod suggest;
mod texture_editor;
mod transfer;

pub use loop_editor::LoopEditor;
pub use session::Session;
pub use suggest::{body_frames, suggest_job};
pub use texture_editor::TextureEditor;
pub use transfer::{TransferOutput, Transferer};

/// The core's error as a JS `Error` carrying its message and, as `kind`, `Error::kind_name`, so that
/// the app and the command line tell bad input (the user's to fix) from a solver failure (ours).
pub(crate) fn to_js(error: Error) -> JsError {
    let thrown = JsError::new(&error.to_string());
    let value: JsValue = thrown.clone().into();
    let _ = js_sys::Reflect::set(&value, &JsValue::from_str("kind"), &JsValue::from_str(error.kind_name()));
    thrown
}

/// A monotonic clock in milliseconds: `performance.now()` where the host has it (browsers, Node).
pub(crate) fn now_ms() -> f64 {
    let performance = js_sys::Reflect::get(&js_sys::global(), &JsValue::from_str("performance")).ok();
    let now = performance.as_ref().and_then(|p| js_sys::Reflect::get(p, &JsValue::from_str("now")).ok());
    match (performance, now.and_then(|f| f.dyn_into::<Function>().ok())) {
        (Some(performance), Some(now)) => now.call0(&performance).ok().and_then(|v| v.as_f64()).unwrap_or_else(js_sys::Date::now),
        _ => js_sys::Date::now(),
    }
}

/// `console.warn(message)` where the host has a console.
pub(crate) fn console_warn(message: &str) {
    let console = js_sys::Reflect::get(&js_sys::global(), &JsValue::from_str("console")).ok();
    let warn = console.as_ref().and_then(|c| js_sys::Reflect::get(c, &JsValue::from_str("warn")).ok()).and_then(|f| f.dyn_into::<Function>().ok());
    if let (Some(console), Some(warn)) = (console, warn) {
        let _ = warn.call1(&console, &JsValue::from_str(message));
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
    let fetch = |uri: &str| -> Result<Option<Vec<u8>>, String> {
        Ok(resolve.call1(&JsValue::NULL, &JsValue::from_str(uri)).map_err(|e| format!("{e:?}"))?.dyn_ref::<Uint8Array>().map(Uint8Array::to_vec))
    };
    let job = crate::job::Job::parse(job_text, job_name).map_err(to_js)?;
    let crate::pipeline::JobMeshes { source, target, garments } = crate::pipeline::load_job_meshes(&job, job_name, &fetch).map_err(to_js)?;
    let report = crate::texture_bench::texture_benchmark(&job, &source, &target, &garments, runs as usize, &now_ms).map_err(to_js)?;
    Ok(report.to_string())
}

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
