//! garment-solver: the core of garment-transfer.
//!
//! Map of the crate (one algorithm a file, named after what it returns):
//! - `mesh`, `weld`: the welded triangle mesh with UV wedges, built once from a file.
//! - `obj`, `gltf_import`, `gltf_export`: file formats.
//! - `topology`: edges, one-rings, boundary loops, components, non-manifold edges.
//! - `bvh`: closest-point queries on a triangle mesh.
//! - `geodesic_strip`, `geodesic_path`, `geodesic`, `girth`: shortest paths on the surface, measured
//!   loops (geodesic and tape measure) for the scale stage.
//! - `inspect`: a mesh's figures, as `garment-transfer inspect` prints them.
//! - `sparse`, `pcg`, `preconditioner`: triplet assembly, preconditioned conjugate gradient.
//! - `laplacian`, `deformation_gradient`: the operators the stages assemble.
//! - `texture`, `texture_metrics`, `procedural_texture`: the texture stage (eq. 4), its SPEC figures,
//!   the built-in textures.
//! - `skin`, `skin_weights`: a skinned target's rig and clips, linear-blend skinning, the garment's
//!   skin weights (closest point, then inpainting where it is unreliable); `skin_fit`, the weights
//!   refined against the body's own clips; `rigging`, the stage and
//!   its figures at sampled frames.
//! - `api`: the only file with `#[wasm_bindgen]` (compiled for wasm32 only).
//! - `bench_systems`, `bench_stages`, `texture_bench`: `npm run bench`'s measurements, only with the
//!   `bench` feature (off in the shipped wasm packages); the `debug-faults` feature adds the test-only
//!   fault hook `api::debug_panic`.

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
#[cfg(feature = "bench")]
pub mod bench_systems;
pub mod topology;
pub mod bvh;
pub mod gltf_import;
pub mod gltf_export;
pub mod import;
pub mod inspect;
pub mod geodesic_strip;
pub mod geodesic_path;
pub mod geodesic;
pub mod girth;
#[cfg(target_arch = "wasm32")]
pub mod api;
pub mod scale_field;
pub mod similarity;
pub mod correspondence;
pub mod shape_transfer;
pub mod fitting;
pub mod garment_metrics;
pub mod pattern;
pub mod job;
pub mod scale_stage;
pub mod transfer;
#[cfg(feature = "bench")]
pub mod bench_stages;
pub mod texture;
pub mod texture_metrics;
pub mod procedural_texture;
#[cfg(feature = "bench")]
pub mod texture_bench;
// rigging (issue 9): the target's skin, the garment's weights
pub mod skin;
pub mod skin_weights;
pub mod skin_fit;
pub mod rigging;
#[cfg(feature = "gpu")]
pub mod gpu;
// large meshes (issue 7): heap counters on wasm32
pub mod memory_stats;
