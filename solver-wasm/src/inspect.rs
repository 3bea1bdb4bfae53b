//! A mesh's figures, as `garment-transfer inspect` prints them and the app shows them on load.

use serde::Serialize;

use crate::mesh::Mesh;
use crate::topology::Topology;

/// Counts and extents of a welded mesh.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct MeshFigures {
    pub name: String,
    /// Welded vertices.
    pub vertices: usize,
    pub triangles: usize,
    pub components: usize,
    pub boundary_loops: usize,
    pub boundary_edges: usize,
    pub non_manifold_edges: usize,
    /// Every edge has exactly two faces.
    pub closed: bool,
    pub degenerate_triangles: usize,
    pub has_uvs: bool,
    /// UV wedges (render vertices); 0 without UVs.
    pub uv_wedges: usize,
    pub has_texture: bool,
    pub bbox_min: [f64; 3],
    pub bbox_max: [f64; 3],
    /// Bounding-box diagonal.
    pub diagonal: f64,
    pub warnings: Vec<String>,
}

/// The figures of `mesh`, using its `topology`.
pub fn mesh_figures(mesh: &Mesh, topology: &Topology) -> MeshFigures {
    let (lo, hi) = mesh.bounding_box();
    MeshFigures {
        name: mesh.name.clone(),
        vertices: mesh.vertex_count(),
        triangles: mesh.triangle_count(),
        components: topology.component_count,
        boundary_loops: topology.boundary_loops.len(),
        boundary_edges: topology.boundary_edge_count(),
        non_manifold_edges: topology.non_manifold_edges.len(),
        closed: topology.is_closed(),
        degenerate_triangles: mesh.triangles.iter().filter(|t| t[0] == t[1] || t[1] == t[2] || t[0] == t[2]).count(),
        has_uvs: mesh.has_uvs(),
        uv_wedges: mesh.uvs.len(),
        has_texture: mesh.texture.is_some(),
        bbox_min: lo.to_array(),
        bbox_max: hi.to_array(),
        diagonal: (hi - lo).length(),
        warnings: mesh.warnings.clone(),
    }
}
