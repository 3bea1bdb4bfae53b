//! Wavefront OBJ import.
//!
//! Written here rather than with `tobj`: `tobj` regroups faces per object/group and re-indexes them,
//! which loses the file's own triangle order that SPEC section 3 promises to keep, and its errors do
//! not name the line at fault. This reader keeps every face in file order (n-gons split as fans from
//! their first corner), accepts `v`, `vt`, `vn` (ignored: normals are recomputed on the welded mesh),
//! `f` with `v`, `v/vt`, `v//vn`, `v/vt/vn` corners and negative (relative) indices, and notes groups,
//! objects and materials. The base-colour texture comes from the first `mtllib`'s `map_Kd`, when that
//! file is available through `resolve`.

use glam::{DVec2, DVec3};

use crate::error::{Error, Result};
use crate::mesh::{RawMesh, Texture};

/// Reads an OBJ file's bytes. `name` is used in messages; `resolve` returns the bytes of a side file
/// (the `.mtl` and its texture) by the name the file uses, or `None`.
///
/// # Errors
/// `Error::Input` naming the file and line for a malformed number, an index out of range or zero, a
/// face with fewer than 3 corners, or a file with no faces.
pub fn read_obj_with_files(bytes: &[u8], name: &str, resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> Result<RawMesh> {
    let text = std::str::from_utf8(bytes).map_err(|e| Error::input(format!("{name}: not a text file (invalid UTF-8 at byte {})", e.valid_up_to())))?;
    let mut raw = RawMesh::default();
    let mut uvs_missing_faces = 0usize;
    let mut material_libraries = Vec::new();
    let mut corners: Vec<(u32, Option<u32>)> = Vec::with_capacity(8);

    for (line_index, line) in text.lines().enumerate() {
        let line_number = line_index + 1;
        let line = line.split('#').next().unwrap_or("").trim();
        let mut tokens = line.split_ascii_whitespace();
        let Some(keyword) = tokens.next() else { continue };
        let at = || format!("{name}, line {line_number}");
        match keyword {
            "v" => {
                let [x, y, z] = parse_floats::<3>(&mut tokens, &at)?;
                raw.positions.push(DVec3::new(x, y, z));
            }
            "vt" => {
                let [u, v] = parse_floats::<2>(&mut tokens, &at)?;
                // OBJ's v runs up from the bottom; the mesh uses glTF's convention (down from the top).
                raw.uvs.push(DVec2::new(u, 1.0 - v));
            }
            "f" => {
                corners.clear();
                for token in tokens {
                    corners.push(parse_corner(token, raw.positions.len(), raw.uvs.len(), &at)?);
                }
                if corners.len() < 3 {
                    return Err(Error::input(format!("{}: a face needs at least 3 corners, this one has {}", at(), corners.len())));
                }
                let has_uvs = corners.iter().all(|c| c.1.is_some());
                if !has_uvs {
                    uvs_missing_faces += 1;
                }
                for k in 1..corners.len() - 1 {
                    for corner in [corners[0], corners[k], corners[k + 1]] {
                        raw.corner_positions.push(corner.0);
                        raw.corner_uvs.push(if has_uvs { corner.1.unwrap_or(0) } else { u32::MAX });
                    }
                }
            }
            "mtllib" => material_libraries.extend(tokens.map(str::to_owned)),
            "usemtl" => {
                if raw.material_name.is_none() {
                    raw.material_name = tokens.next().map(str::to_owned);
                }
            }
            // Normals are recomputed on the welded mesh; groups, objects and smoothing groups do not
            // change the geometry.
            "vn" | "g" | "o" | "s" | "vp" | "l" | "p" | "cstype" | "deg" | "curv" | "surf" | "parm" | "end" => {}
            other => raw.warnings.push(format!("{}: unknown statement '{other}' ignored", at())),
        }
    }

    if raw.corner_positions.is_empty() {
        return Err(Error::input(format!("{name}: no faces found: this OBJ file holds no mesh")));
    }
    finish_uvs(&mut raw, uvs_missing_faces, name);
    raw.texture = material_libraries.iter().find_map(|library| texture_from_mtl(library, raw.material_name.as_deref(), resolve, &mut raw.warnings));
    if raw.warnings.len() > 20 {
        let extra = raw.warnings.len() - 20;
        raw.warnings.truncate(20);
        raw.warnings.push(format!("{name}: {extra} more warnings"));
    }
    Ok(raw)
}

/// Reads an OBJ file's bytes with no side files.
///
/// # Errors
/// As `read_obj_with_files`.
pub fn read_obj(bytes: &[u8], name: &str) -> Result<RawMesh> {
    read_obj_with_files(bytes, name, &|_| None)
}

/// Faces without UVs among faces with UVs get a wedge at (0, 0); a file without any keeps none.
fn finish_uvs(raw: &mut RawMesh, uvs_missing_faces: usize, name: &str) {
    let triangles_with_uvs = raw.corner_uvs.iter().any(|&u| u != u32::MAX);
    if !triangles_with_uvs {
        raw.corner_uvs.clear();
        return;
    }
    if uvs_missing_faces > 0 {
        let origin = raw.uvs.len() as u32;
        raw.uvs.push(DVec2::ZERO);
        for uv in raw.corner_uvs.iter_mut().filter(|u| **u == u32::MAX) {
            *uv = origin;
        }
        raw.warnings.push(format!("{name}: {uvs_missing_faces} faces have no texture coordinates; they get UV (0, 0)"));
    }
}

fn parse_floats<const N: usize>(tokens: &mut std::str::SplitAsciiWhitespace<'_>, at: &dyn Fn() -> String) -> Result<[f64; N]> {
    let mut values = [0.0; N];
    for value in values.iter_mut() {
        let token = tokens.next().ok_or_else(|| Error::input(format!("{}: expected {N} numbers", at())))?;
        *value = token.parse::<f64>().map_err(|_| Error::input(format!("{}: '{token}' is not a number", at())))?;
        if !value.is_finite() {
            return Err(Error::input(format!("{}: coordinate '{token}' is not finite", at())));
        }
    }
    Ok(values)
}

/// Parses `v`, `v/vt`, `v//vn` or `v/vt/vn` into zero-based (position, uv) indices.
fn parse_corner(token: &str, position_count: usize, uv_count: usize, at: &dyn Fn() -> String) -> Result<(u32, Option<u32>)> {
    let mut parts = token.split('/');
    let position = resolve_index(parts.next().unwrap_or(""), position_count, "vertex", token, at)?;
    let uv = match parts.next() {
        Some("") | None => None,
        Some(text) => Some(resolve_index(text, uv_count, "texture coordinate", token, at)?),
    };
    Ok((position, uv))
}

fn resolve_index(text: &str, count: usize, what: &str, token: &str, at: &dyn Fn() -> String) -> Result<u32> {
    let index: i64 = text.parse().map_err(|_| Error::input(format!("{}: face corner '{token}' has a {what} index that is not a number", at())))?;
    let resolved = if index > 0 { index - 1 } else { count as i64 + index };
    if index == 0 || resolved < 0 || resolved >= count as i64 {
        return Err(Error::input(format!("{}: face corner '{token}' refers to {what} {index}, but only {count} are defined before it", at())));
    }
    Ok(resolved as u32)
}

/// The `map_Kd` of the used material (or of the first material) in an `.mtl` file.
fn texture_from_mtl(library: &str, material: Option<&str>, resolve: &dyn Fn(&str) -> Option<Vec<u8>>, warnings: &mut Vec<String>) -> Option<Texture> {
    let Some(bytes) = resolve(library) else {
        warnings.push(format!("material library '{library}' was not provided; the mesh is shown untextured (drop the .mtl and its images with the mesh)"));
        return None;
    };
    let text = String::from_utf8_lossy(&bytes);
    let mut current: Option<&str> = None;
    let mut first_map = None;
    let mut chosen = None;
    for line in text.lines() {
        let line = line.trim();
        if let Some(rest) = line.strip_prefix("newmtl") {
            current = Some(rest.trim());
        } else if let Some(rest) = line.strip_prefix("map_Kd") {
            // Options such as `-s 1 1 1` may precede the file name, which is the last token.
            let file = rest.split_ascii_whitespace().last().map(str::to_owned);
            if first_map.is_none() {
                first_map = file.clone();
            }
            if material.is_some() && current == material && chosen.is_none() {
                chosen = file;
            }
        }
    }
    let file = chosen.or(first_map)?;
    match resolve(&file) {
        Some(image) => Texture::sniff(image),
        None => {
            warnings.push(format!("{library}: texture '{file}' was not provided; the mesh is shown untextured"));
            None
        }
    }
}
