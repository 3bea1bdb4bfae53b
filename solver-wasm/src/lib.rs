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
//! - `solve_context`: where a transfer's big solves run (the backend choice, the GPU route, the log of
//!   each routed solve), passed down to the stages; no solver state lives in a thread-local.
//! - `laplacian`, `deformation_gradient`: the operators the stages assemble.
//! - `texture`, `texture_metrics`, `procedural_texture`: the texture stage (eq. 4), its SPEC figures,
//!   the built-in textures.
//! - `skin`, `skin_weights`: a skinned target's rig and clips, linear-blend skinning, the garment's
//!   skin weights (closest point, then inpainting where it is unreliable); `skin_fit`, the weights
//!   refined against the body's own clips; `rigging`, the stage and
//!   its figures at sampled frames.
//! - `suggest`: suggested markers and loops on a new target (symmetry plane, stance, head; a rule
//!   per body plan), each with a confidence.
//! - `api/`: the only module with `#[wasm_bindgen]` (compiled for wasm32 only), a file per class.
//! - `bench_systems`, `bench_stages`, `texture_bench`: `npm run bench`'s measurements, only with the
//!   `bench` feature (off in the shipped wasm packages); the `debug-faults` feature adds the test-only
//!   fault hook `api::debug_panic`.

// Clippy runs in the test suite with `-D warnings` (issue 19). Allowed crate-wide, each for a reason:
// - `neg_cmp_op_on_partial_ord`: `!(x > 0.0)` is how this crate refuses NaN along with the out of
//   range values (`x <= 0.0` lets NaN through); every check of an input or a tolerance is written so.
//   `nonminimal_bool` for the same reason: `!(a > 0.0) || !(b > 0.0)` is that idiom twice.
// - `needless_range_loop`: loops over several parallel arrays by index read as the formulas they code.
// - `too_many_arguments`, `type_complexity`: the stages take what the paper's equations take.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::nonminimal_bool, clippy::needless_range_loop, clippy::too_many_arguments, clippy::type_complexity)]

pub mod error;
pub mod mesh;
pub(crate) mod nearest_first;

pub use error::{Error, Result};
#[cfg(target_arch = "wasm32")]
pub mod api;
#[cfg(feature = "bench")]
pub mod bench_stages;
#[cfg(feature = "bench")]
pub mod bench_systems;
pub mod bvh;
pub mod correspondence;
pub mod deformation_gradient;
pub mod fitting;
pub mod garment_metrics;
pub mod garment_untangle;
pub mod geodesic;
pub mod geodesic_path;
pub mod geodesic_strip;
pub mod girth;
pub mod gltf_export;
pub mod gltf_import;
pub mod import;
pub mod inspect;
pub mod job;
pub mod laplacian;
pub mod marker_preview;
pub mod obj;
pub mod pattern;
pub mod pcg;
pub mod pipeline;
pub mod preconditioner;
pub mod procedural_texture;
pub mod scale_field;
pub mod scale_stage;
pub mod shape_transfer;
pub mod similarity;
pub mod solve_context;
pub mod sparse;
pub mod suggest;
pub mod texture;
#[cfg(feature = "bench")]
pub mod texture_bench;
pub mod texture_metrics;
pub mod topology;
pub mod transfer;
pub mod weld;
// rigging (issue 9): the target's skin, the garment's weights
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod rigging;
pub mod skin;
pub mod skin_fit;
pub mod skin_weights;
// large meshes (issue 7): heap counters on wasm32
pub mod memory_stats;
