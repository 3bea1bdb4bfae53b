//! `suggest_job` (issue 17): a job file with the targets it leaves out suggested; forwards to
//! `pipeline::suggest_job_file`.

use js_sys::{Function, Uint8Array};
use wasm_bindgen::prelude::*;

use super::to_js;

/// Suggests every marker target and loop target `job_text` leaves out. `resolve(uri) -> Uint8Array |
/// undefined` returns a file the job names (as for `Transferer.transfer`). Returns JSON:
/// `{"job": <the completed job text>, "suggested": {"markers_suggested": [...], "loops_suggested":
/// [...], "body_plan": ..., "summary": ...}}`.
#[wasm_bindgen]
pub fn suggest_job(job_text: &str, job_name: &str, resolve: &Function) -> Result<String, JsError> {
    let fetch = |uri: &str| -> Result<Option<Vec<u8>>, String> {
        match resolve.call1(&JsValue::NULL, &JsValue::from_str(uri)) {
            Ok(value) => Ok(value.dyn_ref::<Uint8Array>().map(Uint8Array::to_vec)),
            Err(error) => Err(error.dyn_ref::<js_sys::Error>().map_or_else(|| format!("{error:?}"), |e| String::from(e.message()))),
        }
    };
    let (job, suggested) = crate::pipeline::suggest_job_file(job_text, job_name, &fetch).map_err(to_js)?;
    Ok(serde_json::json!({ "job": job, "suggested": suggested }).to_string())
}
