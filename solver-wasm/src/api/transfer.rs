//! `Transferer`: job files run one after another (SPEC section 2) through `pipeline::run_job_file`,
//! keeping the last body pair's correspondence for the next job; `TransferOutput`: what one gives.

use js_sys::{Function, Uint8Array};
use wasm_bindgen::prelude::*;

use super::texture_editor::{texture_seeds, TextureSeed};
use super::{console_warn, now_ms, to_js};

/// What `Transferer::transfer` returns: the result `.glb`, the report, and the deformed source body.
#[wasm_bindgen]
pub struct TransferOutput {
    glb: Vec<u8>,
    report: String,
    deformed_body_glb: Vec<u8>,
    /// Per garment, what its texture editor needs (texture editor block below).
    pub(super) texture_seeds: Vec<Option<TextureSeed>>,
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

/// Runs job files one after another (SPEC section 2), keeping the correspondence of the last body
/// pair for the next job (`transfer::TransferSession`): the app's transfer worker and each batch
/// worker of the command line own one.
#[wasm_bindgen]
pub struct Transferer {
    session: crate::transfer::TransferSession,
}

impl Default for Transferer {
    fn default() -> Self {
        Self::new()
    }
}

#[wasm_bindgen]
impl Transferer {
    #[wasm_bindgen(constructor)]
    pub fn new() -> Transferer {
        console_error_panic_hook::set_once();
        Transferer { session: crate::transfer::TransferSession::new() }
    }

    /// Forgets the remembered correspondence, so that the next transfer solves it again (for the
    /// benchmark, which times the solve itself).
    pub fn forget_correspondence(&mut self) {
        self.session.forget_correspondence();
    }

    /// From the next transfer on, keeps what previews of a marker's move need (`preview`; issue 18):
    /// the app's transfer worker asks for it, batch workers do not (a few factors' memory per job).
    pub fn keep_for_marker_edits(&mut self) {
        self.session.keep_for_marker_edits();
    }

    /// The garments of `job_text`, which differs from the last transfer's job in its markers'
    /// targets only, previewed from that transfer (`marker_preview`): in the result `.glb`'s vertex
    /// order, without figures.
    pub fn preview(&self, job_text: &str, job_name: &str) -> Result<MarkerPreviewOutput, JsError> {
        let (garments, report) = crate::pipeline::preview_job_file(&self.session, job_text, job_name, &now_ms).map_err(to_js)?;
        Ok(MarkerPreviewOutput { garments, report: report.to_string() })
    }

    /// Runs a job file. `resolve(uri) -> Uint8Array | undefined` returns the bytes of a file the job
    /// names, relative to the job (a resolver that throws is a file that could not be read, said as
    /// such); `progress(line)` receives one line per stage; `with_body` appends the target body to
    /// the result `.glb`.
    pub fn transfer(&mut self, job_text: &str, job_name: &str, resolve: &Function, progress: Option<Function>, with_body: bool) -> Result<TransferOutput, JsError> {
        let fetch = |uri: &str| -> Result<Option<Vec<u8>>, String> {
            match resolve.call1(&JsValue::NULL, &JsValue::from_str(uri)) {
                Ok(value) => Ok(value.dyn_ref::<Uint8Array>().map(Uint8Array::to_vec)),
                Err(error) => Err(error.dyn_ref::<js_sys::Error>().map_or_else(|| format!("{error:?}"), |e| String::from(e.message()))),
            }
        };
        let mut report_progress = |line: &str| {
            if let Some(callback) = &progress {
                // a progress callback that throws must not stop the transfer; it is the host's to fix
                if let Err(error) = callback.call1(&JsValue::NULL, &JsValue::from_str(line)) {
                    console_warn(&format!("progress callback failed: {error:?}"));
                }
            }
        };
        let output = crate::pipeline::run_job_file(&mut self.session, job_text, job_name, &fetch, with_body, &now_ms, &mut report_progress).map_err(to_js)?;
        let report = serde_json::to_string_pretty(&output.report).map_err(|e| JsError::new(&e.to_string()))?;
        let texture_seeds = texture_seeds(&output.job, &output.meshes.garments, &output.result);
        Ok(TransferOutput { glb: output.glb, report, deformed_body_glb: output.deformed_body_glb, texture_seeds })
    }
}

/// What `Transferer::preview` returns: per garment its render-vertex positions and normals.
#[wasm_bindgen]
pub struct MarkerPreviewOutput {
    garments: Vec<(Vec<f32>, Vec<f32>)>,
    report: String,
}

#[wasm_bindgen]
impl MarkerPreviewOutput {
    /// How many garments (job order).
    pub fn count(&self) -> usize {
        self.garments.len()
    }

    /// Garment `k`'s positions (x, y, z per vertex of its `.glb` primitive); empty past the last.
    pub fn positions(&self, k: usize) -> Vec<f32> {
        self.garments.get(k).map(|g| g.0.clone()).unwrap_or_default()
    }

    /// Garment `k`'s vertex normals, as `positions`.
    pub fn normals(&self, k: usize) -> Vec<f32> {
        self.garments.get(k).map(|g| g.1.clone()).unwrap_or_default()
    }

    /// What the preview did (markers moved, vertices displaced, timings), as JSON.
    pub fn report(&self) -> String {
        self.report.clone()
    }
}
