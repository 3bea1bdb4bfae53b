//! glTF 2.0 binary (`.glb`) export: one node and one mesh per item, in order, each with positions,
//! normals, UVs, 32-bit indices, and a material whose base-colour texture is the item's image embedded
//! in the binary chunk. `write_rigged_glb` also binds items to a skinned target's skeleton: JOINTS_0 /
//! WEIGHTS_0 per vertex, the skeleton's nodes after the items', one skin with the target's own inverse
//! bind matrices, and the target's clips as animations.
//!
//! The JSON is written with `serde_json` rather than `gltf-json`'s builder structs: the document is
//! small and fixed in shape, and the literal reads as the glTF specification does. Every output is
//! checked by the Khronos validator in the Node tests (tests/node/export.test.mjs).

use serde_json::{json, Value};

use crate::error::{Error, Result};
use crate::mesh::{RenderBuffers, Texture};
use crate::skin::{Rig, VertexSkin};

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
    write_document(items, None)
}

fn write_document(items: &[ExportItem], rig: Option<&ExportRig>) -> Result<Vec<u8>> {
    if let Some(rig) = rig {
        rig.check(items)?;
    }
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut meshes = Vec::new();
    let mut nodes = Vec::new();
    let mut materials = Vec::new();
    let mut textures = Vec::new();
    let mut images = Vec::new();

    let mut push_view = |bin: &mut Vec<u8>, bytes: &[u8], target: Option<u32>| -> usize {
        while !bin.len().is_multiple_of(4) {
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
        // rigging: JOINTS_0 / WEIGHTS_0 per render vertex (see the skin section below)
        let item_skin = rig.and_then(|r| r.skins.get(meshes.len()).copied().flatten());
        if let Some(skin) = item_skin {
            let joints: Vec<u8> = b.render_to_vertex.iter().flat_map(|&v| skin.joints[v as usize]).flat_map(u16::to_le_bytes).collect();
            let weights: Vec<f32> = b.render_to_vertex.iter().flat_map(|&v| skin.weights[v as usize]).collect();
            let joints_view = push_view(&mut bin, &joints, Some(ARRAY_BUFFER));
            accessors.push(json!({ "bufferView": joints_view, "componentType": 5123, "count": vertex_count, "type": "VEC4" }));
            attributes["JOINTS_0"] = json!(accessors.len() - 1);
            let weights_view = push_view(&mut bin, &f32_bytes(&weights), Some(ARRAY_BUFFER));
            accessors.push(json!({ "bufferView": weights_view, "componentType": 5126, "count": vertex_count, "type": "VEC4" }));
            attributes["WEIGHTS_0"] = json!(accessors.len() - 1);
        }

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
        if item_skin.is_some() {
            nodes[meshes.len() - 1]["skin"] = json!(0);
        }
    }
    let mesh_nodes = nodes.len();
    let mut skins = Vec::new();
    let mut animations = Vec::new();
    if let Some(rig) = rig {
        write_skeleton(rig.rig, &mut nodes, &mut skins, &mut animations, &mut accessors, &mut |bytes, target| push_view(&mut bin, bytes, target));
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }

    let mut document = json!({
        "asset": { "version": "2.0", "generator": "garment-transfer" },
        "scene": 0,
        "scenes": [{ "nodes": scene_roots(&nodes, mesh_nodes) }],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{ "byteLength": bin.len() }]
    });
    if !skins.is_empty() {
        document["skins"] = Value::from(skins);
    }
    if !animations.is_empty() {
        document["animations"] = Value::from(animations);
    }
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

// ---- skin and animations (rigging, issue 9) ----

/// A rigged export: the target's skeleton and clips, and per item (same order) the weights of its mesh
/// vertices, or `None` for an item left static.
#[derive(Debug, Clone, Copy)]
pub struct ExportRig<'a> {
    pub rig: &'a Rig,
    pub skins: &'a [Option<&'a VertexSkin>],
}

impl ExportRig<'_> {
    fn check(&self, items: &[ExportItem]) -> Result<()> {
        if self.skins.len() != items.len() {
            return Err(Error::internal(format!("rigged export: {} skins for {} items", self.skins.len(), items.len())));
        }
        for (item, skin) in items.iter().zip(self.skins) {
            let Some(skin) = skin else { continue };
            let vertex_count = item.buffers.render_to_vertex.iter().map(|&v| v as usize + 1).max().unwrap_or(0);
            if skin.len() < vertex_count || skin.weights.len() != skin.joints.len() {
                return Err(Error::internal(format!("{}: {} skin entries for {vertex_count} vertices", item.name, skin.len())));
            }
            if let Some(v) = skin.joints.iter().position(|j| j.iter().any(|&j| j as usize >= self.rig.joints.len())) {
                return Err(Error::internal(format!("{}: vertex {v} names a joint past the skin's {}", item.name, self.rig.joints.len())));
            }
            if let Some(v) = skin.weights.iter().position(|w| w.iter().any(|x| !x.is_finite())) {
                return Err(Error::NonFinite { what: format!("{}: export, skin weight of vertex {v}", item.name) });
            }
        }
        if !self.rig.bind_from_import.abs_diff_eq(glam::DMat4::IDENTITY, 1e-9) {
            // Positions would have to move into the skin's space; the shipped bodies never need it.
            return Err(Error::input("rigged export: the skinned body's mesh node has its own transform, which rigged export does not support yet"));
        }
        Ok(())
    }
}

/// Writes `items` as one `.glb` whose skinned items are bound to `rig`'s skeleton (nodes after the
/// items' nodes, one skin, the rig's clips as animations).
///
/// # Errors
/// As `write_glb`; `Error::Internal` when `rig.skins` does not match the items.
pub fn write_rigged_glb(items: &[ExportItem], rig: &ExportRig) -> Result<Vec<u8>> {
    write_document(items, Some(rig))
}

/// Appends the skeleton nodes, the skin (inverse bind matrices) and the clips.
fn write_skeleton(
    rig: &Rig,
    nodes: &mut Vec<Value>,
    skins: &mut Vec<Value>,
    animations: &mut Vec<Value>,
    accessors: &mut Vec<Value>,
    push_view: &mut dyn FnMut(&[u8], Option<u32>) -> usize,
) {
    let offset = nodes.len();
    for node in &rig.nodes {
        let t = &node.rest;
        nodes.push(json!({
            "name": node.name,
            "translation": t.translation.as_vec3().to_array(),
            "rotation": t.rotation.as_quat().to_array(),
            "scale": t.scale.as_vec3().to_array(),
        }));
    }
    for (k, node) in rig.nodes.iter().enumerate() {
        if let Some(p) = node.parent {
            let children = nodes[offset + p].as_object_mut().map(|o| o.entry("children").or_insert_with(|| json!([])));
            if let Some(Value::Array(list)) = children {
                list.push(json!(offset + k));
            }
        }
    }
    let matrices: Vec<f32> = rig.inverse_bind.iter().flat_map(|m| m.as_mat4().to_cols_array()).collect();
    let view = push_view(&f32_bytes(&matrices), None);
    accessors.push(json!({ "bufferView": view, "componentType": 5126, "count": rig.inverse_bind.len(), "type": "MAT4" }));
    let mut skin = json!({ "inverseBindMatrices": accessors.len() - 1, "joints": rig.joints.iter().map(|j| offset + j).collect::<Vec<_>>() });
    if let Some(name) = &rig.skin_name {
        skin["name"] = json!(name);
    }
    skins.push(skin);
    for clip in &rig.clips {
        let (mut channels, mut samplers) = (Vec::new(), Vec::new());
        for channel in &clip.channels {
            let (lo, hi) = channel.times.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &t| (lo.min(t), hi.max(t)));
            let view = push_view(&f32_bytes(&channel.times), None);
            accessors.push(json!({ "bufferView": view, "componentType": 5126, "count": channel.times.len(), "type": "SCALAR", "min": [lo], "max": [hi] }));
            let input = accessors.len() - 1;
            let width = channel.property.width();
            let values: Vec<f32> = channel.values.iter().flat_map(|v| v[..width].to_vec()).collect();
            let view = push_view(&f32_bytes(&values), None);
            accessors.push(json!({ "bufferView": view, "componentType": 5126, "count": channel.values.len(), "type": if width == 4 { "VEC4" } else { "VEC3" } }));
            samplers.push(json!({ "input": input, "output": accessors.len() - 1, "interpolation": channel.interpolation.gltf_name() }));
            channels.push(json!({ "sampler": samplers.len() - 1, "target": { "node": offset + channel.node, "path": channel.property.gltf_name() } }));
        }
        if !channels.is_empty() {
            animations.push(json!({ "name": clip.name, "channels": channels, "samplers": samplers }));
        }
    }
}

/// The scene's root nodes: every item node, and the skeleton's roots (nodes no other node lists).
fn scene_roots(nodes: &[Value], mesh_nodes: usize) -> Vec<usize> {
    let children: std::collections::HashSet<u64> = nodes.iter().filter_map(|n| n["children"].as_array()).flatten().filter_map(Value::as_u64).collect();
    (0..nodes.len()).filter(|&k| k < mesh_nodes || !children.contains(&(k as u64))).collect()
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
