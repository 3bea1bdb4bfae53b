//! `Session`: the meshes a user loaded (in the browser's session Worker or in the Node command line)
//! and the side files they may refer to: import, render buffers, picking, export, sewing patterns.

use std::collections::HashMap;

use glam::DVec3;
use js_sys::{Function, Uint8Array};
use wasm_bindgen::prelude::*;

use super::to_js;
use crate::bvh::Bvh;
use crate::error::Error;
use crate::gltf_export::{write_glb, ExportItem};
use crate::import::read_mesh;
use crate::inspect::mesh_figures;
use crate::mesh::{Mesh, RenderBuffers};
use crate::topology::Topology;

pub(super) struct LoadedMesh {
    pub(super) mesh: Mesh,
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

    /// The built-in print `name` (checker, stripes, logo) for loaded mesh `id` as PNG bytes: the image
    /// the export embeds (`procedural_texture::built_in` at `BUILT_IN_SIZE`), the logo placed by
    /// `dab_json` (a SPEC section 2 dab, or empty for none), so the app's preview draws what the
    /// download will carry.
    pub fn built_in_texture(&self, id: u32, name: &str, dab_json: &str) -> Result<Vec<u8>, JsError> {
        let mesh = &self.loaded(id)?.mesh;
        let dab: Option<crate::job::WeightDab> = if dab_json.trim().is_empty() {
            None
        } else {
            Some(serde_json::from_str(dab_json).map_err(|e| JsError::new(&format!("built_in_texture: the dab is not a SPEC dab: {e}")))?)
        };
        let image = crate::procedural_texture::built_in(name, mesh, dab.as_ref(), crate::procedural_texture::BUILT_IN_SIZE)
            .ok_or_else(|| JsError::new(&format!("built_in_texture: '{name}' is not a built-in print ({})", crate::procedural_texture::BUILT_IN.join(", "))))?;
        image.png().map_err(to_js)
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
    /// badly: JSON `{ "svg": sheet, "figures": per panel and seam }`. `seams`: the user's seams, JSON
    /// `pattern::user_seams::SeamRequest` (the source garments' mesh ids and their seams), or "".
    pub fn pattern(&self, id: u32, metres_per_unit: f64, seam_allowance: f64, cut_depth: u32, seams: &str) -> Result<String, JsError> {
        let pattern = self.pattern_of(id, metres_per_unit, seam_allowance, cut_depth, seams)?;
        serde_json::to_string(&serde_json::json!({ "svg": crate::pattern::svg(&pattern), "figures": crate::pattern::figures(&pattern) })).map_err(|e| JsError::new(&e.to_string()))
    }

    /// The sewing pattern of `pattern` tiled on `paper` ("a4" or "letter") as PDF bytes.
    pub fn pattern_pdf(&self, id: u32, metres_per_unit: f64, seam_allowance: f64, cut_depth: u32, seams: &str, paper: &str) -> Result<Vec<u8>, JsError> {
        let paper = match paper {
            "a4" => crate::pattern::Paper::A4,
            "letter" => crate::pattern::Paper::Letter,
            other => return Err(to_js(Error::input(format!("pattern: the paper '{other}' is not known; give a4 or letter")))),
        };
        Ok(crate::pattern::pdf(&self.pattern_of(id, metres_per_unit, seam_allowance, cut_depth, seams)?, paper))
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

impl Session {
    /// The sewing pattern of loaded mesh `id` (for `pattern` and `pattern_pdf`).
    fn pattern_of(&self, id: u32, metres_per_unit: f64, seam_allowance: f64, cut_depth: u32, seams: &str) -> Result<crate::pattern::Pattern, JsError> {
        use crate::pattern::user_seams::{seams_on_result, SeamRequest};
        let mesh = &self.loaded(id)?.mesh;
        let request = SeamRequest::parse(seams).map_err(to_js)?;
        let sources = request.garments.iter().map(|&g| self.loaded(g).map(|l| &l.mesh)).collect::<Result<Vec<_>, _>>()?;
        let seams = if request.seams.iter().all(Vec::is_empty) { Vec::new() } else { seams_on_result(mesh, &sources, &request.seams).map_err(to_js)? };
        // cut depth 0: darts and cuts until every panel meets the bounds (the default); 1 to 3: the
        // charts halved that many times at most, without darts (what the pattern did before darts)
        let options = crate::pattern::PatternOptions {
            seam_allowance,
            max_cut_depth: cut_depth as usize,
            cut_to_bounds: cut_depth == 0,
            seams,
            ..crate::pattern::PatternOptions::new(metres_per_unit)
        };
        crate::pattern::make_pattern(mesh, &mesh.positions, &options).map_err(to_js)
    }

    pub(super) fn loaded(&self, id: u32) -> Result<&LoadedMesh, JsError> {
        self.meshes.get(id as usize).and_then(Option::as_ref).ok_or_else(|| JsError::new(&format!("no mesh with id {id} is loaded")))
    }

    pub(super) fn loaded_mut(&mut self, id: u32) -> Result<&mut LoadedMesh, JsError> {
        self.meshes.get_mut(id as usize).and_then(Option::as_mut).ok_or_else(|| JsError::new(&format!("no mesh with id {id} is loaded")))
    }
}
