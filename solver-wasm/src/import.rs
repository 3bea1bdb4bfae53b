//! One entry point for every mesh file: the format is chosen by the file's extension (and checked
//! against its first bytes), then the file is welded into a `Mesh`.

use crate::error::{Error, Result};
use crate::mesh::Mesh;
use crate::{gltf_import, obj, weld};

/// Largest file accepted, stated before loading (a 1M-triangle OBJ is about 60 MB).
pub const MAX_FILE_BYTES: usize = 512 * 1024 * 1024;

/// Reads and welds a mesh file. `file_name` picks the format (`.obj`, `.glb`, `.gltf`) and names the
/// mesh (its stem); `resolve` supplies side files (`.bin`, `.mtl`, images) by name.
///
/// # Errors
/// `Error::Input` naming the file for an unknown extension, a file over `MAX_FILE_BYTES`, or
/// anything the format readers and welding refuse.
pub fn read_mesh(file_name: &str, bytes: &[u8], resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> Result<Mesh> {
    if bytes.len() > MAX_FILE_BYTES {
        return Err(Error::input(format!(
            "{file_name}: the file is {} MB; the limit is {} MB",
            bytes.len() / (1024 * 1024),
            MAX_FILE_BYTES / (1024 * 1024)
        )));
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
    weld::weld(raw, &stem)
}

/// The file name without folders and extension.
pub fn file_stem(file_name: &str) -> String {
    let base = file_name.rsplit(['/', '\\']).next().unwrap_or(file_name);
    match base.rfind('.') {
        Some(dot) if dot > 0 => base[..dot].to_owned(),
        _ => base.to_owned(),
    }
}
