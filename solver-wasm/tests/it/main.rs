//! The solver's integration tests, one binary (issue 19: one binary per file linked the whole crate
//! 17 times). Each module is one subject; `support` holds what several share. The GPU tests are
//! their own binary (`tests/gpu.rs`, features `gpu` and `bench`).
//!
//!     cargo test --profile test-fast --features bench --test it [-- zoo_transfer::]

mod support;

mod body_texture;
mod garment_untangle;
mod geodesic;
mod job_scale;
mod marker_preview;
mod mesh_io;
mod pattern;
mod properties;
mod robustness;
mod scale_field;
mod skinning;
mod suggest;
mod texture;
mod texture_editor;
mod texture_logo;
mod transfer_cache;
mod transfer_invariance;
mod transfer_stages;
mod zoo_generator;
mod zoo_transfer;
