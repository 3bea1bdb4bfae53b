//! One entry point for every mesh file: the format is chosen by the file's extension (and checked
//! against its first bytes), then the file is welded into a `Mesh`.

use crate::error::{Error, Result};
use crate::mesh::Mesh;
use crate::{gltf_import, obj, weld};

/// Largest file accepted, stated before loading (a 1M-triangle OBJ is about 60 MB).
pub const MAX_FILE_BYTES: usize = 512 * 1024 * 1024;
/// Most triangles a mesh may have (after n-gons are split), checked before welding: the viewer, the
/// loop tool and the solver's sparse systems all hold per-triangle data, and the browser's wasm
/// memory is at most 4 GB.
pub const MAX_TRIANGLES: usize = 2_000_000;

/// The limits as one sentence, for `--help` and the page (`garment-transfer help`, the drop zone).
pub fn limits_text() -> String {
    format!("mesh files up to {} MB and {} triangles", MAX_FILE_BYTES / (1024 * 1024), thousands(MAX_TRIANGLES))
}

/// 2000000 as "2,000,000".
fn thousands(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// Refuses a file of `bytes` bytes over `MAX_FILE_BYTES` (also used before a file is read).
///
/// # Errors
/// `Error::Input` naming the file, its size and the limit.
pub fn check_file_size(file_name: &str, bytes: usize) -> Result<()> {
    if bytes > MAX_FILE_BYTES {
        return Err(Error::input(format!(
            "{file_name}: the file is {} MB; the limit is {} MB: decimate the mesh or split it",
            bytes / (1024 * 1024),
            MAX_FILE_BYTES / (1024 * 1024)
        )));
    }
    Ok(())
}

/// Refuses a mesh of more than `MAX_TRIANGLES` triangles.
///
/// # Errors
/// `Error::Input` naming the file, its triangle count and the limit.
pub fn check_triangle_count(file_name: &str, triangles: usize) -> Result<()> {
    if triangles > MAX_TRIANGLES {
        return Err(Error::input(format!(
            "{file_name}: the mesh has {triangles} triangles; the limit is {MAX_TRIANGLES}: decimate it (a garment needs no more than about 100,000)"
        )));
    }
    Ok(())
}

/// Reads and welds a mesh file. `file_name` picks the format (`.obj`, `.glb`, `.gltf`) and names the
/// mesh (its stem); `resolve` supplies side files (`.bin`, `.mtl`, images) by name.
///
/// # Errors
/// `Error::Input` naming the file for an unknown extension, a file over `MAX_FILE_BYTES`, or
/// anything the format readers and welding refuse.
pub fn read_mesh(file_name: &str, bytes: &[u8], resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> Result<Mesh> {
    check_file_size(file_name, bytes.len())?;
    if bytes.is_empty() {
        return Err(Error::input(format!("{file_name}: the file is empty (0 bytes): export the mesh again")));
    }
    let lower = file_name.to_ascii_lowercase();
    let stem = file_stem(file_name);
    let raw = if lower.ends_with(".obj") {
        if bytes.starts_with(b"glTF") {
            return Err(Error::input(format!("{file_name}: this is a binary glTF file named .obj; rename it to .glb")));
        }
        obj::read_obj_with_files(bytes, file_name, resolve)?
    } else if lower.ends_with(".glb") || lower.ends_with(".gltf") {
        gltf_import::read_gltf(bytes, file_name, resolve)?
    } else {
        return Err(Error::input(format!("{file_name}: unknown mesh format; use .obj, .glb or .gltf")));
    };
    check_triangle_count(file_name, raw.corner_positions.len() / 3)?;
    // Welding names the mesh by its stem; what it says to the user names the file.
    let in_file = |message: String| match message.strip_prefix(&format!("{stem}: ")) {
        Some(rest) if stem != file_name => format!("{file_name}: {rest}"),
        _ => message,
    };
    let mut mesh = weld::weld(raw, &stem).map_err(|e| match e {
        Error::Input(message) => Error::Input(in_file(message)),
        other => other,
    })?;
    mesh.warnings = std::mem::take(&mut mesh.warnings).into_iter().map(in_file).collect();
    Ok(mesh)
}

/// The file name without folders and extension.
pub fn file_stem(file_name: &str) -> String {
    let base = file_name.rsplit(['/', '\\']).next().unwrap_or(file_name);
    match base.rfind('.') {
        Some(dot) if dot > 0 => base[..dot].to_owned(),
        _ => base.to_owned(),
    }
}
