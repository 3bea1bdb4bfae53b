//! glTF 2.0 import (`.glb`, `.gltf` with embedded or external buffers) with the `gltf` crate.
//!
//! Every triangle primitive (TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN) of every mesh node of the default
//! scene (or of every scene when there is none) is read with its node's world transform applied, into
//! one `RawMesh`: POSITION, TEXCOORD_0 and 8/16/32-bit or absent indices. Normals are not read: they
//! are recomputed on the welded mesh. The base-colour texture of the first textured primitive is kept
//! as its encoded bytes. Skins, morph targets and animations are ignored by this importer (the rigging
//! stage reads them separately); points and lines are skipped with a warning.

use base64::Engine;
use glam::{DMat4, DVec2, DVec3};
use gltf::mesh::Mode;

use crate::error::{Error, Result};
use crate::mesh::{RawMesh, Texture};

/// Reads a `.glb` or `.gltf`. `resolve` returns the bytes of an external buffer or image by its URI.
///
/// # Errors
/// `Error::Input` naming the file for corrupt or truncated data, bad JSON, a missing buffer or
/// texture (named), compressed geometry (Draco, meshopt), out-of-range indices, or no triangles.
pub fn read_gltf(bytes: &[u8], name: &str, resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> Result<RawMesh> {
    if bytes.is_empty() {
        return Err(Error::input(format!("{name}: the file is empty")));
    }
    // Required extensions are checked before validation, which would only say "Unsupported extension".
    if let Ok(unvalidated) = gltf::Gltf::from_slice_without_validation(bytes) {
        if let Some(extension) = unvalidated.document.extensions_required().next() {
            let hint = match extension {
                "KHR_draco_mesh_compression" => " (Draco-compressed geometry: export it again without Draco compression)",
                "EXT_meshopt_compression" | "KHR_meshopt_compression" => " (meshopt-compressed geometry: export it again without meshopt compression)",
                _ => "",
            };
            return Err(Error::input(format!("{name}: needs the glTF extension {extension}, which is not supported{hint}")));
        }
        check_attribute_accessors(unvalidated.document.as_json(), name)?;
    }
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| describe_gltf_error(name, bytes, e))?;
    let buffers = load_buffers(&gltf, name, resolve)?;

    let mut raw = RawMesh::default();
    let scenes: Vec<gltf::Scene> = match gltf.document.default_scene() {
        Some(scene) => vec![scene],
        None => gltf.document.scenes().collect(),
    };
    let mut stack: Vec<(gltf::Node, DMat4)> = Vec::new();
    if scenes.is_empty() {
        // No scene: start from every root node (one that is no other node's child).
        let children: std::collections::HashSet<usize> = gltf.document.nodes().flat_map(|n| n.children().map(|c| c.index())).collect();
        stack.extend(gltf.document.nodes().filter(|n| !children.contains(&n.index())).map(|n| (n, DMat4::IDENTITY)));
    } else {
        for scene in &scenes {
            stack.extend(scene.nodes().map(|n| (n, DMat4::IDENTITY)));
        }
    }
    let mut visited = 0usize;
    while let Some((node, parent)) = stack.pop() {
        visited += 1;
        if visited > 1_000_000 {
            return Err(Error::input(format!("{name}: the node hierarchy has a cycle")));
        }
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        if let Some(mesh) = node.mesh() {
            for primitive in mesh.primitives() {
                read_primitive(&primitive, world, &buffers, name, &mut raw)?;
                if raw.texture.is_none() {
                    raw.texture = base_colour_texture(&primitive, &buffers, name, resolve, &mut raw.warnings);
                }
                if raw.material_name.is_none() {
                    raw.material_name = primitive.material().name().map(str::to_owned);
                }
            }
        }
        stack.extend(node.children().map(|child| (child, world)));
    }
    if raw.corner_positions.is_empty() {
        let mut modes: Vec<String> = gltf.document.meshes().flat_map(|m| m.primitives().map(|p| format!("{:?}", p.mode()))).collect();
        modes.dedup();
        if !modes.is_empty() {
            return Err(Error::input(format!(
                "{name}: the file has no triangles, only primitives of mode {}: export the mesh as triangles (faces, not points or lines)",
                modes.join(", ")
            )));
        }
        return Err(Error::input(format!("{name}: the file has no triangle meshes")));
    }
    if raw.corner_uvs.len() != raw.corner_positions.len() {
        if !raw.corner_uvs.is_empty() {
            raw.warnings.push(format!("{name}: some primitives have no TEXCOORD_0; the mesh is imported without UVs"));
        }
        raw.corner_uvs.clear();
        raw.uvs.clear();
    }
    Ok(raw)
}

/// Every primitive's attributes and indices name an accessor the file has. The `gltf` crate's own
/// validation indexes the POSITION accessor before checking it (gltf-json 1.4.1, mesh.rs:151) and
/// panics on a dangling one, so this runs first (found by the fuzzer: fuzz/regressions/gltf).
fn check_attribute_accessors(root: &gltf::json::Root, name: &str) -> Result<()> {
    let count = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let attributes = primitive.attributes.iter().map(|(semantic, index)| (format!("attribute {}", semantic.to_string()), index.value()));
            for (what, index) in attributes.chain(primitive.indices.iter().map(|i| ("indices".to_owned(), i.value()))) {
                if index >= count {
                    return Err(Error::input(format!(
                        "{name}: the glTF is invalid: mesh {m}, primitive {p}: {what} refers to accessor {index}, but the file has {count} accessors"
                    )));
                }
            }
        }
    }
    Ok(())
}

/// The accessor types the reader can read: the `gltf` crate's reader hits `unreachable!()` on others
/// (float indices, signed UVs: found by the fuzzer, fuzz/regressions/gltf/crash-3135...).
fn check_accessor_types(primitive: &gltf::Primitive, name: &str) -> Result<()> {
    use gltf::accessor::{DataType, Dimensions};
    let refuse = |what: &str, accessor: &gltf::Accessor, allowed: &str| {
        Error::input(format!(
            "{name}: the glTF is invalid: {what} (accessor {}) is {:?} {:?}; glTF allows {allowed}",
            accessor.index(),
            accessor.dimensions(),
            accessor.data_type()
        ))
    };
    if let Some(accessor) = primitive.get(&gltf::Semantic::Positions) {
        if (accessor.data_type(), accessor.dimensions()) != (DataType::F32, Dimensions::Vec3) {
            return Err(refuse("POSITION", &accessor, "float VEC3"));
        }
    }
    if let Some(accessor) = primitive.get(&gltf::Semantic::TexCoords(0)) {
        if !matches!(accessor.data_type(), DataType::F32 | DataType::U8 | DataType::U16) || accessor.dimensions() != Dimensions::Vec2 {
            return Err(refuse("TEXCOORD_0", &accessor, "VEC2 of float, unsigned byte or unsigned short"));
        }
    }
    if let Some(accessor) = primitive.indices() {
        if !matches!(accessor.data_type(), DataType::U8 | DataType::U16 | DataType::U32) || accessor.dimensions() != Dimensions::Scalar {
            return Err(refuse("the indices", &accessor, "SCALAR unsigned byte, short or int"));
        }
    }
    Ok(())
}

fn describe_gltf_error(name: &str, bytes: &[u8], error: gltf::Error) -> Error {
    let looks_binary = bytes.starts_with(b"glTF");
    let looks_json = bytes.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'{');
    let what = match &error {
        gltf::Error::Deserialize(e) if looks_json => format!("the glTF JSON is invalid ({e})"),
        gltf::Error::Deserialize(e) => format!("not a glTF file ({e})"),
        gltf::Error::Binary(e) => binary_problem(e),
        gltf::Error::Validation(errors) => {
            let list: Vec<String> = errors.iter().take(3).map(|(path, e)| format!("{}: {e}", path.as_str())).collect();
            format!("the glTF is invalid: {}", list.join("; "))
        }
        other if looks_binary || looks_json => format!("cannot be read as glTF ({other})"),
        other => format!("not a glTF file ({other})"),
    };
    Error::input(format!("{name}: {what}"))
}

/// A broken .glb container in words: what its header or a chunk says against what the file holds.
fn binary_problem(error: &gltf::binary::Error) -> String {
    use gltf::binary::Error as Binary;
    match error {
        Binary::Length { length, length_read } => {
            // the parser counts both after the 12-byte header: these are the file's sizes
            let (said, has) = (u64::from(*length) + 12, *length_read as u64 + 12);
            format!("the file is truncated: its .glb header says {said} bytes, but it has {has} (download or copy it again)")
        }
        Binary::ChunkLength { ty, length, length_read } => {
            let chunk = if matches!(ty, gltf::binary::ChunkType::Json) { "JSON" } else { "binary" };
            format!("the file is truncated: its {chunk} chunk says {length} bytes, but only {length_read} follow (download or copy it again)")
        }
        Binary::Version(version) => format!("it is a .glb of version {version}; only glTF 2 is read"),
        Binary::Magic(_) => "it does not start as a .glb file does (\"glTF\")".to_string(),
        other => format!("the .glb container is corrupt ({other})"),
    }
}

fn load_buffers(gltf: &gltf::Gltf, name: &str, resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> Result<Vec<Vec<u8>>> {
    let mut buffers = Vec::new();
    for buffer in gltf.document.buffers() {
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => {
                gltf.blob.clone().ok_or_else(|| Error::input(format!("{name}: buffer {} refers to the .glb's binary chunk, which is missing", buffer.index())))?
            }
            gltf::buffer::Source::Uri(uri) => read_uri(uri, name, resolve).map_err(|why| Error::input(format!("{name}: buffer {} ('{uri}') {why}", buffer.index())))?,
        };
        if data.len() < buffer.length() {
            return Err(Error::input(format!("{name}: buffer {} is truncated: {} bytes of the {} declared", buffer.index(), data.len(), buffer.length())));
        }
        buffers.push(data);
    }
    Ok(buffers)
}

/// Bytes of a data URI or of a side file; the error says what is missing.
fn read_uri(uri: &str, _name: &str, resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> std::result::Result<Vec<u8>, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (header, payload) = rest.split_once(',').ok_or("is a malformed data URI")?;
        if !header.ends_with(";base64") {
            return Err("is a data URI without base64 encoding".into());
        }
        return base64::engine::general_purpose::STANDARD.decode(payload).map_err(|e| format!("has invalid base64 data ({e})"));
    }
    let decoded = percent_decode(uri);
    resolve(&decoded)
        .or_else(|| resolve(uri))
        .or_else(|| decoded.rsplit('/').next().and_then(resolve))
        .ok_or_else(|| format!("is missing: add the file '{decoded}' next to the .gltf"))
}

fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let Some(v) = uri.get(i + 1..i + 3).and_then(|hex| u8::from_str_radix(hex, 16).ok()) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn read_primitive(primitive: &gltf::Primitive, world: DMat4, buffers: &[Vec<u8>], name: &str, raw: &mut RawMesh) -> Result<()> {
    let mode = primitive.mode();
    if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
        raw.warnings.push(format!("{name}: a primitive of mode {mode:?} (not triangles) was skipped"));
        return Ok(());
    }
    check_accessor_types(primitive, name)?;
    let reader = primitive.reader(|buffer| buffers.get(buffer.index()).map(Vec::as_slice));
    let positions: Vec<[f32; 3]> =
        reader.read_positions().ok_or_else(|| Error::input(format!("{name}: a primitive has no POSITION data, or its accessor runs past its buffer")))?.collect();
    let uvs: Option<Vec<[f32; 2]>> = reader.read_tex_coords(0).map(|t| t.into_f32().collect());
    let indices: Vec<u32> = match reader.read_indices() {
        Some(indices) => indices.into_u32().collect(),
        None if primitive.indices().is_some() => {
            return Err(Error::input(format!("{name}: a primitive's index accessor runs past its buffer")));
        }
        None => (0..positions.len() as u32).collect(),
    };
    if let Some(&bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
        return Err(Error::input(format!("{name}: a primitive has index {bad}, but only {} vertices", positions.len())));
    }
    let corners = triangle_corners(mode, &indices);
    let flip = world.determinant() < 0.0; // a mirroring transform reverses the winding
    let base = raw.positions.len() as u32;
    raw.positions.extend(positions.iter().map(|p| world.transform_point3(DVec3::new(p[0].into(), p[1].into(), p[2].into()))));
    let uv_base = raw.uvs.len() as u32;
    let with_uvs = match &uvs {
        Some(uvs) if uvs.len() == positions.len() && raw.corner_uvs.len() == raw.corner_positions.len() => {
            raw.uvs.extend(uvs.iter().map(|t| DVec2::new(t[0].into(), t[1].into())));
            true
        }
        _ => false,
    };
    for tri in corners.chunks_exact(3) {
        let order = if flip { [tri[0], tri[2], tri[1]] } else { [tri[0], tri[1], tri[2]] };
        for i in order {
            raw.corner_positions.push(base + i);
            if with_uvs {
                raw.corner_uvs.push(uv_base + i);
            }
        }
    }
    Ok(())
}

/// Triangle corner indices of a primitive, strips and fans unrolled with consistent winding.
fn triangle_corners(mode: Mode, indices: &[u32]) -> Vec<u32> {
    match mode {
        Mode::TriangleStrip => {
            (2..indices.len()).flat_map(|k| if k % 2 == 0 { [indices[k - 2], indices[k - 1], indices[k]] } else { [indices[k - 1], indices[k - 2], indices[k]] }).collect()
        }
        Mode::TriangleFan => (2..indices.len()).flat_map(|k| [indices[0], indices[k - 1], indices[k]]).collect(),
        _ => indices[..indices.len() / 3 * 3].to_vec(),
    }
}

fn base_colour_texture(primitive: &gltf::Primitive, buffers: &[Vec<u8>], name: &str, resolve: &dyn Fn(&str) -> Option<Vec<u8>>, warnings: &mut Vec<String>) -> Option<Texture> {
    let info = primitive.material().pbr_metallic_roughness().base_color_texture()?;
    let image = info.texture().source();
    let bytes = match image.source() {
        gltf::image::Source::View { view, .. } => {
            let buffer = buffers.get(view.buffer().index())?;
            buffer.get(view.offset()..view.offset() + view.length())?.to_vec()
        }
        gltf::image::Source::Uri { uri, .. } => match read_uri(uri, name, resolve) {
            Ok(bytes) => bytes,
            Err(why) => {
                warnings.push(format!("{name}: texture '{uri}' {why}; the mesh is shown untextured"));
                return None;
            }
        },
    };
    let texture = Texture::sniff(bytes);
    if texture.is_none() {
        warnings.push(format!("{name}: the base-colour texture is neither PNG nor JPEG and was not loaded"));
    }
    texture
}

// ---- rigging hook (skin.rs reads the skin, joints and clips from the same document) ----

/// The parsed document and its buffers, loaded exactly as `read_gltf` loads them (same errors).
///
/// # Errors
/// As `read_gltf` for bad JSON, a corrupt container or a missing buffer.
pub(crate) fn document_and_buffers(bytes: &[u8], name: &str, resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> Result<(gltf::Gltf, Vec<Vec<u8>>)> {
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| describe_gltf_error(name, bytes, e))?;
    let buffers = load_buffers(&gltf, name, resolve)?;
    Ok((gltf, buffers))
}
