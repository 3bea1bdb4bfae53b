//! `LoopEditor`: the loop tool's live measuring on one body (`Session::loop_editor`).

use glam::DVec3;
use wasm_bindgen::prelude::*;

use super::{to_js, Session};
use crate::bvh::Bvh;
use crate::mesh::Mesh;
use crate::topology::Topology;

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
            crate::geodesic::LoopMeasure::Tape => crate::girth::measure_loop(&self.mesh, &self.topology, name, &points, measure).map_err(to_js)?,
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
        if !points_flat.len().is_multiple_of(3) {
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
