//! Texture preservation (paper section 3.3, eq. 4): the garment's UV wedges re-solved so that the
//! print keeps its look on the transferred garment.
//!
//! Unknowns: the #W UV wedges (seams split, as imported). Each iteration minimises
//!
//! `sum_t sum_(a->b in t) w_ab |(u'_b - u'_a) - T_t (v_b - v_a)|^2 + sum_w d_w |u'_w - u_w|^2 + barrier`
//!
//! with `u` the previous iterate and `T_t (v_b - v_a)` the half-edge's target: the edge of the output
//! 3D triangle seen through the source triangle's 3D -> UV map, over the mode's scale `sigma` (1 to
//! keep the print's size in world units, `KeepWorldSize`; the garment's growth
//! `sqrt(area_out / area_src)` to scale it with the garment, `ScaleWithGarment`), turned by the
//! rotation that best fits the triangle's current UV edges (an ARAP local step).
//!
//! The files, one responsibility each:
//! - here: the options (`TextureOptions`, `TextureMode`, `SeamMode`), the result (`TextureSolution`)
//!   and the constants, each with why it has its value;
//! - `solver`: `TextureSolver` (the matrix on a fixed pattern, factored once; the iteration: global
//!   step, flip-free line search, Anderson acceleration, the stop);
//! - `weights`: brushed dabs -> vertex weights -> half-edge weights (`min(a, b) sqrt(a b)`);
//! - `seams`: the half-edge pairs of UV seams, whose two sides weigh `SEAM_WEIGHT` times more and
//!   keep (`Keep`) or match (`Match`) their density;
//! - `barrier`: the per-triangle area barrier `BARRIER_WEIGHT w T (r0 / r - 1 - ln(r0 / r))`, the
//!   proxy stiffness its curvature asks for, and the largest step before a triangle inverts (per
//!   triangle the smallest positive root of `det(E + t D) = 0`, Smith and Schaefer 2015);
//! - `local_step`: per triangle the rotation (in the brushed region, the similarity with a bounded log
//!   scale and a prior on the region's mean) that minimises its springs, by safeguarded Newton steps;
//! - `anderson`: Anderson acceleration of the local-global map (Peng et al. 2018).
//!
//! Start: the source UVs scaled by the growth over `sigma` about the anchor (the brushed region's UV
//! centroid, or the garment's), or a warm start (the editor). Stop when the plain step would move no
//! wedge farther than `tolerance` of the UV chart's diagonal, or when the energy stalls (less than
//! `energy_tolerance` over `ENERGY_WINDOW` iterations while no wedge moves farther than `STALL_MOVE`),
//! or after `iterations`. Triangles folded over in 3D by the fitting, or crushed below
//! `COLLAPSED_AREA` of the median area change, keep their source UV shape at the growth.
//!
//! # Design, measured (shirt on the cow unless said; details and the other presets in
//! `docs/texture/README.md`)
//!
//! | approach | figure | kept |
//! |---|---|---|
//! | 3D deformation alone | anisotropy 3.06, scale spread 0.344 | start point |
//! | one direction per edge (eq. 4 read literally) | 2.47, 67 flipped triangles | no |
//! | per-triangle rotation, no guard | 1.52, 10 flipped | yes, with a flip guard |
//! | guard stiffening flipped triangles | 1.34, no flip, ~100 refactorizations a solve, stalls | replaced |
//! | area barrier + proxy stiffness + flip-free line search | 1.735 -> 1.406, spread 0.35x of the start | yes |
//! | exact UV-space rotation (not the 3D frame fit) | female preset 200 -> 31 iterations | yes |
//! | `BARRIER_AREA` 1 instead of 0.5 | cow spread 0.41x -> 0.35x | yes |
//! | variational region scale (not normalised to its mean) | editor re-solves converge, no stall | yes |
//! | edge weight `min(a, b) sqrt(a b)` (product: 1.051; `min^2`: crushed ring) | chest dab 1.047 | yes |
//! | warm re-solve, stiffening-only proxy, Newton stop at rounding | 18.7-22.9 -> 8.8-13.0 ms (Node) | yes |
//! | seam terms at `SEAM_WEIGHT` | seam mismatch 1.53 -> 1.17 | yes |
//!
//! Not converged to `tolerance` on the cow: the accelerated iteration creeps along a flat valley of
//! the energy (largest move about 2e-4 of the chart after 200 iterations), so solves there stop on
//! the energy; a cold and a warm solve end at different points of the valley.

use glam::{DMat2, DVec2};
use serde::{Deserialize, Serialize};

/// A texture-weight brush dab in garment space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightDab {
    pub garment: usize,
    pub center: [f64; 3],
    pub radius: f64,
    pub weight: f64,
}

/// How the print's size follows the garment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum TextureMode {
    /// The print keeps its size in world units (a bigger garment shows more repeats; a logo keeps its
    /// size in centimetres). The default.
    #[default]
    KeepWorldSize,
    /// The print grows with the garment's overall area growth, keeping its proportions.
    ScaleWithGarment,
}

/// Options of the texture stage (`options.texture` of a job).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TextureOptions {
    /// Default `keep_world_size`.
    pub mode: TextureMode,
    /// Most eq. 4 iterations. Default 400.
    pub iterations: usize,
    /// Stop when an iteration moves no wedge farther than this share of the UV chart's diagonal.
    /// Default 1e-5.
    pub tolerance: f64,
    /// Or when the energy fell by less than this share over the last `ENERGY_WINDOW` iterations.
    /// Default 1e-3.
    pub energy_tolerance: f64,
    /// Damping toward the previous iterate, relative to the spring weights at each wedge (eq. 4's
    /// lambda). Default 0.01.
    pub damping: f64,
    /// What the seam terms keep across a UV seam. Default `keep`.
    pub seams: SeamMode,
}

/// What both sides of a UV seam keep (the seam terms of `TextureSolver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SeamMode {
    /// Both sides change their texel density alike: the ratio of their UV lengths stays the
    /// source's (a garment that did not move keeps its UVs). The default.
    #[default]
    Keep,
    /// Both sides take the same UV length, the same texel density, even where the source's unwrap
    /// had them differ (moves the UVs of an undeformed garment at such seams).
    Match,
}

impl Default for TextureOptions {
    fn default() -> Self {
        Self { mode: TextureMode::KeepWorldSize, iterations: 400, tolerance: 1e-5, energy_tolerance: 1e-3, damping: 0.01, seams: SeamMode::Keep }
    }
}

/// The result of a texture solve.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureSolution {
    /// #W new UV wedges (glTF convention, v down).
    pub uvs: Vec<DVec2>,
    /// Eq. 4 iterations taken.
    pub iterations: usize,
    /// The last iteration's largest wedge move over the UV chart's diagonal.
    pub final_change: f64,
    /// The energy's relative decrease over the last `ENERGY_WINDOW` iterations (infinity before
    /// that many).
    pub energy_change: f64,
    /// True when `final_change` fell below `tolerance`, or `energy_change` below
    /// `energy_tolerance` with `final_change` below `STALL_MOVE`.
    pub converged: bool,
    /// Triangles that limited a step of the flip-free line search at least once.
    pub stiffened: usize,
    /// Iterations whose step the flip-free line search shortened.
    pub step_backs: usize,
    /// Iterations that took the Anderson-accelerated step.
    pub accelerated: usize,
    /// Numeric factorizations of the matrix since the previous solve: those of `new` and
    /// `set_weights`, and the proxy's refactorizations within this solve (at most `MAX_REFACTORS`).
    pub factorizations: usize,
    /// The mode's scale `sigma` (1 when keeping the world size).
    pub sigma: f64,
}

/// Iterations over which the energy's decrease is measured for the stop (`energy_tolerance`).
pub const ENERGY_WINDOW: usize = 5;
/// The energy stop needs the largest move below this share of the chart too (a brushed region
/// still settling moves more while the garment's energy as a whole hardly changes).
pub const STALL_MOVE: f64 = 1e-3;
/// Anderson acceleration's window: the last iterates whose differences it combines.
pub const ANDERSON_WINDOW: usize = 5;
/// The flip-free line search takes this share of the largest step that keeps every triangle above
/// its area floor.
pub const STEP_FRACTION: f64 = 0.8;
/// The proxy matrix's largest spring stiffness (it stays well conditioned).
pub const MAX_STIFFNESS: f64 = 1e6;
/// Refactorizations of the proxy matrix per solve, at most.
pub const MAX_REFACTORS: usize = 200;
/// The proxy is refactored when a triangle wants this factor more stiffness than it has.
pub const RESTIFFEN: f64 = 4.0;
/// Halvings of a plain step that raises the energy before the solve stops as stalled.
pub const MAX_HALVINGS: usize = 30;
/// The area barrier acts on a UV triangle whose area falls below this share of its target's.
pub const BARRIER_AREA: f64 = 1.0;
/// The area barrier's ratio inside the weighted region.
pub const REGION_BARRIER_AREA: f64 = 0.2;
/// The area barrier's weight, relative to the triangle's spring weights.
pub const BARRIER_WEIGHT: f64 = 1.0;

/// An output triangle whose area ratio (output over source) is below this share of the median
/// ratio is crushed: like a triangle folded over in 3D, it has no shape to keep and takes its source
/// UV shape at the garment's growth instead.
pub const COLLAPSED_AREA: f64 = 0.05;

/// A half-edge on a UV seam weighs this many times its triangle's other half-edges (the seam terms).
pub const SEAM_WEIGHT: f64 = 20.0;

/// In the weighted region each triangle's scale may differ from its target's by at most this factor
/// (either way).
pub const REGION_SCALE_LIMIT: f64 = 2.0;
/// The weighted region's prior on its mean log scale, relative to the region's springs' curvature
/// in the scale (0: the region's scale is free; large: held at the mode's scale).
pub const REGION_SCALE_PRIOR: f64 = 1.0;

mod anderson;
mod barrier;
mod local_step;
mod seams;
mod solver;
mod weights;

pub use seams::seam_half_edges;
pub use solver::{frame_edges, uv_edges, TextureSolver};
pub use weights::{edge_weight, vertex_weights, HEAVY_WEIGHT};
