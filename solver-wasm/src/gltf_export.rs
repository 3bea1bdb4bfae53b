//! glTF 2.0 binary (`.glb`) export: one node and one mesh per item, in order, each with positions,
//! normals, UVs, 32-bit indices, and a material whose base-colour texture is the item's image embedded
//! in the binary chunk.
//!
//! The JSON is written with `serde_json` rather than `gltf-json`'s builder structs: the document is
//! small and fixed in shape, and the literal reads as the glTF specification does. Every output is
//! checked by the Khronos validator in the Node tests (tests/node/export.test.mjs).

use serde_json::{json, Value};

use crate::error::{Error, Result};
use crate::mesh::{RenderBuffers, Texture};

/// One mesh to write.
#[derive(Debug, Clone)]
pub struct ExportItem {
    /// Node and mesh name.
    pub name: String,
    pub buffers: RenderBuffers,
    pub texture: Option<Texture>,
    pub material_name: Option<String>,
}

/// Writes `items` as one `.glb`.
///
/// # Errors
/// `Error::NonFinite` naming the item and vertex when a position, normal or UV is NaN or infinite;
/// `Error::Input` for an item with no triangles or an index out of range.
pub fn write_glb(items: &[ExportItem]) -> Result<Vec<u8>> {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut meshes = Vec::new();
    let mut nodes = Vec::new();
    let mut materials = Vec::new();
    let mut textures = Vec::new();
    let mut images = Vec::new();

    let mut push_view = |bin: &mut Vec<u8>, bytes: &[u8], target: Option<u32>| -> usize {
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        let mut view = json!({ "buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len() });
        if let Some(target) = target {
            view["target"] = json!(target);
        }
        bin.extend_from_slice(bytes);
        views.push(view);
        views.len() - 1
    };

    for item in items {
        check(item)?;
        let b = &item.buffers;
        let vertex_count = b.positions.len() / 3;
        let (min, max) = min_max(&b.positions);
        const ARRAY_BUFFER: u32 = 34962;
        const ELEMENT_ARRAY_BUFFER: u32 = 34963;
        let position_view = push_view(&mut bin, &f32_bytes(&b.positions), Some(ARRAY_BUFFER));
        accessors.push(json!({ "bufferView": position_view, "componentType": 5126, "count": vertex_count, "type": "VEC3", "min": min, "max": max }));
        let mut attributes = json!({ "POSITION": accessors.len() - 1 });
        let normal_view = push_view(&mut bin, &f32_bytes(&b.normals), Some(ARRAY_BUFFER));
        accessors.push(json!({ "bufferView": normal_view, "componentType": 5126, "count": vertex_count, "type": "VEC3" }));
        attributes["NORMAL"] = json!(accessors.len() - 1);
        if !b.uvs.is_empty() {
            // The mesh's UV convention is glTF's (see mesh.rs), so UVs are written as they are.
            let uv_view = push_view(&mut bin, &f32_bytes(&b.uvs), Some(ARRAY_BUFFER));
            accessors.push(json!({ "bufferView": uv_view, "componentType": 5126, "count": vertex_count, "type": "VEC2" }));
            attributes["TEXCOORD_0"] = json!(accessors.len() - 1);
        }
        let index_bytes: Vec<u8> = b.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let index_view = push_view(&mut bin, &index_bytes, Some(ELEMENT_ARRAY_BUFFER));
        accessors.push(json!({ "bufferView": index_view, "componentType": 5125, "count": b.indices.len(), "type": "SCALAR" }));
        let indices = accessors.len() - 1;

        let mut material = json!({
            "name": item.material_name.clone().unwrap_or_else(|| item.name.clone()),
            "pbrMetallicRoughness": { "baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.9 },
            "doubleSided": true
        });
        if let (Some(texture), true) = (&item.texture, !b.uvs.is_empty()) {
            let image_view = push_view(&mut bin, &texture.bytes, None);
            images.push(json!({ "bufferView": image_view, "mimeType": texture.mime_type }));
            textures.push(json!({ "source": images.len() - 1, "sampler": 0 }));
            material["pbrMetallicRoughness"]["baseColorTexture"] = json!({ "index": textures.len() - 1 });
        }
        materials.push(material);
        meshes.push(json!({ "name": item.name, "primitives": [{ "attributes": attributes, "indices": indices, "material": materials.len() - 1, "mode": 4 }] }));
        nodes.push(json!({ "name": item.name, "mesh": meshes.len() - 1 }));
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }

    let mut document = json!({
        "asset": { "version": "2.0", "generator": "garment-transfer" },
        "scene": 0,
        "scenes": [{ "nodes": (0..nodes.len()).collect::<Vec<_>>() }],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{ "byteLength": bin.len() }]
    });
    if !images.is_empty() {
        document["images"] = Value::from(images);
        document["textures"] = Value::from(textures);
        // LINEAR_MIPMAP_LINEAR minification, LINEAR magnification, REPEAT wrapping.
        document["samplers"] = json!([{ "magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497 }]);
    }
    let mut json_bytes = serde_json::to_vec(&document).map_err(|e| Error::internal(format!("glTF JSON: {e}")))?;
    while json_bytes.len() % 4 != 0 {
        json_bytes.push(b' ');
    }

    let total = 12 + 8 + json_bytes.len() + 8 + bin.len();
    let mut glb = Vec::with_capacity(total);
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&(total as u32).to_le_bytes());
    glb.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&json_bytes);
    glb.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&bin);
    Ok(glb)
}

fn check(item: &ExportItem) -> Result<()> {
    let b = &item.buffers;
    let vertex_count = b.positions.len() / 3;
    if b.indices.is_empty() {
        return Err(Error::input(format!("{}: nothing to export (no triangles)", item.name)));
    }
    for (what, values, width) in [("position", &b.positions, 3), ("normal", &b.normals, 3), ("UV", &b.uvs, 2)] {
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: format!("{}: export, {what} of render vertex {}", item.name, i / width) });
        }
    }
    if let Some(&bad) = b.indices.iter().find(|&&i| i as usize >= vertex_count) {
        return Err(Error::internal(format!("{}: index {bad} out of range ({vertex_count} vertices)", item.name)));
    }
    Ok(())
}

fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn min_max(positions: &[f32]) -> (Vec<f32>, Vec<f32>) {
    let mut min = vec![f32::INFINITY; 3];
    let mut max = vec![f32::NEG_INFINITY; 3];
    for p in positions.chunks_exact(3) {
        for k in 0..3 {
            min[k] = min[k].min(p[k]);
            max[k] = max[k].max(p[k]);
        }
    }
    (min, max)
}
