//! `TextureEditor`: live texture re-solves of one transferred garment after brush strokes.
//!
//! `Transferer::transfer` keeps, per garment with
//! UVs, what the editor needs (`TextureSeed`: the source garment, its fitted positions, the job's
//! dabs and texture options, the stage's UVs). JS:
//!
//!   const editor = output.texture_editor(0);          // garment index in the job
//!   editor.set_dabs(JSON.stringify(job.texture_weights)); // SPEC section 2 dabs, garment space
//!   const figures = JSON.parse(editor.solve());        // eq. 4 re-solve (warm start, see solve)
//!   geometry.attributes.uv.array.set(editor.uvs());   // #R x 2, the glb primitive's vertex order
//!   const overlay = editor.weights();                   // #R vertex weights (1 = unbrushed)
//!
//! `set_dabs` takes the job's whole `texture_weights` list: dabs of other garments are skipped, and a
//! refused dab is named by its index in that list; on error the editor keeps its previous dabs.
//! `solve` returns JSON `{garment, iterations, final_change, converged, tolerance, stiffened_triangles,
//! step_backs, accelerated, weighted_triangles, ms, before, after}` (see `TextureSolution`), `before`/`after` being SPEC section 5
//! `TextureFigures` (`texture_anisotropy`, `texture_anisotropy_weighted` over the brushed region or
//! null, `texture_scale_spread`, `uv_flips`, `seam_density_mismatch`, `degenerate`) of the source UVs
//! and of the new UVs on the fitted garment. The editor owns copies: the `TransferOutput` may be freed.

use glam::DVec3;
use wasm_bindgen::prelude::*;

use super::transfer::TransferOutput;
use super::{now_ms, to_js};
use crate::mesh::Mesh;

/// What `TransferOutput::texture_editor` needs of one garment.
pub(super) struct TextureSeed {
    garment: Mesh,
    positions: Vec<DVec3>,
    uvs: Vec<glam::DVec2>,
    dabs: Vec<crate::job::WeightDab>,
    options: crate::texture::TextureOptions,
}

/// Per garment of `job` (job order), the texture editor's seed (`None` without UVs).
pub(super) fn texture_seeds(job: &crate::job::Job, garments: &[Mesh], result: &crate::transfer::TransferResult) -> Vec<Option<TextureSeed>> {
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
