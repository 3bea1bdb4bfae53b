//! The topological triangle mesh that every stage works on, and its per-element geometry.
//!
//! Files are imported once (`obj.rs`, `gltf_import.rs`) into a `RawMesh` that still has the file's own
//! vertices; `Mesh::from_raw` welds them by position into one vertex per place, keeping UV wedges (a
//! vertex on a UV seam has one wedge per side) and the map back to the file. Triangles stay in file
//! order, n-gons split as fans from their first corner, so triangle k of any output is triangle k of
//! the input (SPEC section 3).
//!
//! UVs follow glTF's convention: origin at the image's top-left corner, v pointing down (OBJ files are
//! flipped on import), so a glTF round trip keeps them bit for bit.
//!
//! Positions are `f64` (`DVec3`): the solvers accumulate over tens of thousands of elements and the
//! quality figures compare at 1e-4 of the bounding box; the render buffers are `f32`.

use glam::{DVec2, DVec3};

use crate::error::{Error, Result};

/// A mesh as read from a file, before welding.
#[derive(Debug, Clone, Default)]
pub struct RawMesh {
    /// #P file vertex positions (node transforms applied).
    pub positions: Vec<DVec3>,
    /// #T texture coordinates of the file (OBJ `vt`, glTF TEXCOORD_0 per file vertex); may be empty.
    pub uvs: Vec<DVec2>,
    /// #C triangle corners, 3 per triangle, each an index into `positions`.
    pub corner_positions: Vec<u32>,
    /// #C per-corner index into `uvs`, or empty when the file has no UVs.
    pub corner_uvs: Vec<u32>,
    /// The base-colour texture, if the file names one that could be read.
    pub texture: Option<Texture>,
    /// Name of the first material, if any.
    pub material_name: Option<String>,
    /// Things the importer noticed and handled (shown to the user beside the mesh's figures).
    pub warnings: Vec<String>,
}

/// A point on a mesh surface: a triangle and barycentric coordinates (weights of its three corners,
/// summing to 1), so that a pick never loses its triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    pub face: u32,
    pub barycentric: [f64; 3],
}

impl SurfacePoint {
    /// The point's position on `mesh`.
    pub fn position(&self, mesh: &Mesh) -> DVec3 {
        let [a, b, c] = mesh.triangle_positions(self.face as usize);
        a * self.barycentric[0] + b * self.barycentric[1] + c * self.barycentric[2]
    }

    /// The corner vertex with the largest barycentric weight.
    pub fn nearest_vertex(&self, mesh: &Mesh) -> u32 {
        let tri = mesh.triangles[self.face as usize];
        let mut best = 0;
        for k in 1..3 {
            if self.barycentric[k] > self.barycentric[best] {
                best = k;
            }
        }
        tri[best]
    }
}

/// Encoded image bytes of a texture, kept as they came (PNG or JPEG).
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    pub bytes: Vec<u8>,
    /// "image/png" or "image/jpeg".
    pub mime_type: String,
}

impl Texture {
    /// Wraps encoded image bytes, recognising PNG and JPEG by their signature; `None` for anything else.
    pub fn sniff(bytes: Vec<u8>) -> Option<Texture> {
        let mime_type = if bytes.starts_with(&[0x89, b'P', b'N', b'G']) {
            "image/png"
        } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
            "image/jpeg"
        } else {
            return None;
        };
        Some(Texture { bytes, mime_type: mime_type.to_owned() })
    }
}

/// A welded triangle mesh with UV wedges.
#[derive(Debug, Clone)]
pub struct Mesh {
    /// Display name (the file's stem).
    pub name: String,
    /// #V welded vertex positions.
    pub positions: Vec<DVec3>,
    /// #F triangles, counter-clockwise seen from outside, indices into `positions`, in file order.
    pub triangles: Vec<[u32; 3]>,
    /// #W UV wedges; empty when the mesh has no UVs.
    pub uvs: Vec<DVec2>,
    /// #W the vertex each wedge belongs to.
    pub uv_vertex: Vec<u32>,
    /// #F x 3 per-corner wedge index into `uvs`; empty when the mesh has no UVs.
    pub triangle_uvs: Vec<[u32; 3]>,
    /// #P for each file vertex, the welded vertex it became.
    pub file_vertex_to_vertex: Vec<u32>,
    pub texture: Option<Texture>,
    pub material_name: Option<String>,
    /// Importer and welding notes for the user.
    pub warnings: Vec<String>,
}

/// Default welding tolerance, relative to the bounding-box diagonal. Small enough that distinct
/// vertices of a 1M-triangle character never merge (their spacing is ~1e-3 of the diagonal), large
/// enough to merge the float noise of exporters that split vertices at seams.
pub const WELD_TOLERANCE_RELATIVE: f64 = 1e-6;

impl Mesh {
    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// True when the mesh has texture coordinates.
    pub fn has_uvs(&self) -> bool {
        !self.triangle_uvs.is_empty()
    }

    /// The three corner positions of triangle `f`.
    pub fn triangle_positions(&self, f: usize) -> [DVec3; 3] {
        let [a, b, c] = self.triangles[f];
        [self.positions[a as usize], self.positions[b as usize], self.positions[c as usize]]
    }

    /// Axis-aligned bounding box `(min, max)`; both zero for an empty mesh.
    pub fn bounding_box(&self) -> (DVec3, DVec3) {
        bounding_box(&self.positions)
    }

    /// Length of the bounding-box diagonal (the `D` of SPEC section 5).
    pub fn diagonal(&self) -> f64 {
        let (lo, hi) = self.bounding_box();
        (hi - lo).length()
    }

    /// #F triangle areas.
    pub fn face_areas(&self) -> Vec<f64> {
        (0..self.triangles.len()).map(|f| triangle_area(self.triangle_positions(f))).collect()
    }

    /// #F unit face normals (zero for a degenerate triangle).
    pub fn face_normals(&self) -> Vec<DVec3> {
        (0..self.triangles.len())
            .map(|f| {
                let [a, b, c] = self.triangle_positions(f);
                (b - a).cross(c - a).normalize_or_zero()
            })
            .collect()
    }

    /// #V area-weighted vertex normals (see `vertex_normals`).
    pub fn vertex_normals(&self) -> Vec<DVec3> {
        vertex_normals(&self.positions, &self.triangles)
    }

    /// Total surface area.
    pub fn total_area(&self) -> f64 {
        self.face_areas().iter().sum()
    }

    /// Checks that every position is finite and every index in range.
    ///
    /// # Errors
    /// `Error::Input` naming the first vertex with a NaN or infinite coordinate, or the first triangle
    /// with an index out of range.
    pub fn validate(&self) -> Result<()> {
        if let Some(v) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(Error::input(format!("{}: vertex {v} has a non-finite position {:?}", self.name, self.positions[v])));
        }
        let n = self.positions.len() as u32;
        if let Some(f) = self.triangles.iter().position(|t| t.iter().any(|&i| i >= n)) {
            return Err(Error::input(format!("{}: triangle {f} refers to vertex {:?}, but the mesh has {n} vertices", self.name, self.triangles[f])));
        }
        Ok(())
    }
}

/// #V area-weighted vertex normals of `positions` (#V) under `triangles`: the sum of the incident
/// faces' area vectors, normalised (zero for an isolated vertex or one whose faces cancel).
pub fn vertex_normals(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<DVec3> {
    let mut normals = vec![DVec3::ZERO; positions.len()];
    for tri in triangles {
        let [a, b, c] = tri.map(|v| positions[v as usize]);
        let area_vector = (b - a).cross(c - a); // twice the area, along the normal
        for &v in tri {
            normals[v as usize] += area_vector;
        }
    }
    normals.iter().map(|n| n.normalize_or_zero()).collect()
}

/// Area of a triangle given by its corners.
pub fn triangle_area([a, b, c]: [DVec3; 3]) -> f64 {
    0.5 * (b - a).cross(c - a).length()
}

/// A triangle's corners in a frame of its own plane: the first at the origin, the second on +x, the
/// third above (lengths and angles kept).
pub fn triangle_in_plane([a, b, c]: [DVec3; 3]) -> [glam::DVec2; 3] {
    let e1 = b - a;
    let e2 = c - a;
    let x = e1.normalize_or_zero();
    let y = (e2 - x * e2.dot(x)).normalize_or_zero();
    [glam::DVec2::ZERO, glam::DVec2::new(e1.length(), 0.0), glam::DVec2::new(e2.dot(x), e2.dot(y))]
}

/// Axis-aligned bounding box `(min, max)` of points; both zero when there are none.
pub fn bounding_box(points: &[DVec3]) -> (DVec3, DVec3) {
    if points.is_empty() {
        return (DVec3::ZERO, DVec3::ZERO);
    }
    points.iter().fold((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)), |(lo, hi), p| (lo.min(*p), hi.max(*p)))
}

/// Flat buffers for drawing or export: one render vertex per UV wedge (or per vertex without UVs).
#[derive(Debug, Clone, Default)]
pub struct RenderBuffers {
    /// #R x 3
    pub positions: Vec<f32>,
    /// #R x 3 unit normals (area-weighted vertex normals; +Y where a vertex has none).
    pub normals: Vec<f32>,
    /// #R x 2, empty without UVs.
    pub uvs: Vec<f32>,
    /// #F x 3; render triangle k is mesh triangle k.
    pub indices: Vec<u32>,
    /// #R the mesh vertex of each render vertex.
    pub render_to_vertex: Vec<u32>,
}

impl Mesh {
    /// Render buffers of the mesh as it is.
    pub fn render_buffers(&self) -> RenderBuffers {
        self.render_buffers_with(&self.positions, &self.uvs)
    }

    /// Render buffers with other vertex positions (#V) and wedge UVs (#W), e.g. a solver's result.
    pub fn render_buffers_with(&self, positions: &[DVec3], uvs: &[DVec2]) -> RenderBuffers {
        let normals = vertex_normals(positions, &self.triangles);
        let render_to_vertex: Vec<u32> = if self.has_uvs() { self.uv_vertex.clone() } else { (0..positions.len() as u32).collect() };
        let indices: Vec<u32> = if self.has_uvs() { self.triangle_uvs.iter().flatten().copied().collect() } else { self.triangles.iter().flatten().copied().collect() };
        let mut out = RenderBuffers { indices, ..Default::default() };
        for &v in &render_to_vertex {
            let p = positions[v as usize];
            out.positions.extend([p.x as f32, p.y as f32, p.z as f32]);
            let n = normals[v as usize];
            let n = if n == DVec3::ZERO { DVec3::Y } else { n };
            out.normals.extend([n.x as f32, n.y as f32, n.z as f32]);
        }
        if self.has_uvs() {
            out.uvs = uvs.iter().flat_map(|uv| [uv.x as f32, uv.y as f32]).collect();
        }
        out.render_to_vertex = render_to_vertex;
        out
    }
}
