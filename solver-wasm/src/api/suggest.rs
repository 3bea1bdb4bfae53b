//! `suggest_job` (issue 17): a job file with the targets it leaves out suggested; forwards to
//! `pipeline::suggest_job_file`. `body_frames`: the two bodies' frames (the app's mirror), through
//! `pipeline::load_job_meshes` and `suggest::body_frames_json`.

use js_sys::{Function, Uint8Array};
use wasm_bindgen::prelude::*;

use super::to_js;

/// Suggests every marker target and loop target `job_text` leaves out. `resolve(uri) -> Uint8Array |
/// undefined` returns a file the job names (as for `Transferer.transfer`). Returns JSON:
/// `{"job": <the completed job text>, "suggested": {"markers_suggested": [...], "loops_suggested":
/// [...], "body_plan": ..., "summary": ...}}`.
#[wasm_bindgen]
pub fn suggest_job(job_text: &str, job_name: &str, resolve: &Function) -> Result<String, JsError> {
    let fetch = |uri: &str| fetch_through(resolve, uri);
    let (job, suggested) = crate::pipeline::suggest_job_file(job_text, job_name, &fetch).map_err(to_js)?;
    Ok(serde_json::json!({ "job": job, "suggested": suggested }).to_string())
}

/// The frames of the job's source and target bodies (symmetry plane, up, forward), for the app's
/// mirror: JSON `{"source": frame, "target": frame}` as `suggest::body_frames_json` writes it (a body
/// without a frame gets `{"error": message}`). `resolve` as for `suggest_job`.
#[wasm_bindgen]
pub fn body_frames(job_text: &str, job_name: &str, resolve: &Function) -> Result<String, JsError> {
    let fetch = |uri: &str| fetch_through(resolve, uri);
    let job = crate::job::Job::parse(job_text, job_name).map_err(to_js)?;
    let meshes = crate::pipeline::load_job_meshes(&job, job_name, &fetch).map_err(to_js)?;
    Ok(crate::suggest::body_frames_json(&meshes.source, &meshes.target).to_string())
}

/// `resolve(uri)` as a `pipeline::Fetch`: `Ok(None)` for undefined, `Err` with the thrown message.
fn fetch_through(resolve: &Function, uri: &str) -> Result<Option<Vec<u8>>, String> {
    match resolve.call1(&JsValue::NULL, &JsValue::from_str(uri)) {
        Ok(value) => Ok(value.dyn_ref::<Uint8Array>().map(Uint8Array::to_vec)),
        Err(error) => Err(error.dyn_ref::<js_sys::Error>().map_or_else(|| format!("{error:?}"), |e| String::from(e.message()))),
    }
}
