//! garment-solver: the core of garment-transfer.
//!
//! Map of the crate (one algorithm a file, named after what it returns):
//! - `mesh`, `weld`: the welded triangle mesh with UV wedges, built once from a file.
//! - `obj`, `gltf_import`, `gltf_export`: file formats.
//! - `topology`: edges, one-rings, boundary loops, components, non-manifold edges.
//! - `bvh`: closest-point queries on a triangle mesh.
//! - `inspect`: a mesh's figures, as `garment-transfer inspect` prints them.
//! - `sparse`, `pcg`, `preconditioner`: triplet assembly, preconditioned conjugate gradient.
//! - `laplacian`, `deformation_gradient`: the operators the stages assemble.
//! - `api`: the only file with `#[wasm_bindgen]` (compiled for wasm32 only).

pub mod error;
pub mod mesh;

pub use error::{Error, Result};
pub mod obj;
pub mod weld;
pub mod sparse;
pub mod preconditioner;
pub mod pcg;
pub mod laplacian;
pub mod deformation_gradient;
pub mod bench_systems;
pub mod topology;
pub mod bvh;
pub mod gltf_import;
pub mod gltf_export;
pub mod import;
pub mod inspect;
#[cfg(target_arch = "wasm32")]
pub mod api;
pub mod scale_field;
