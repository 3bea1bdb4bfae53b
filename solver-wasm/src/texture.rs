//! Texture preservation (paper section 3.3, eq. 4): the garment's UV wedges re-solved so that the
//! print keeps its look on the transferred garment.
//!
//! Unknowns: the #W UV wedges (seams split, as imported). Each iteration minimises
//!
//! `sum_t sum_(a->b in t) w_ab |(u'_b - u'_a) - T_t (v_b - v_a)|^2 + sum_w d_w |u'_w - u_w|^2`
//!
//! with `u` the previous iterate and `T_t (v_b - v_a)` the half-edge's target: the edge of the output
//! 3D triangle, seen through the source triangle's 3D -> UV map (so its length is the one the 3D edge
//! now asks for at the source's texel density) and over the mode's scale `sigma`, turned by the one
//! rotation that best fits the triangle's current UV edges (the "direction of its current value",
//! taken per triangle; an ARAP local step). Its print then is the source's print up to a rotation
//! and `sigma`. `sigma` is 1 to keep the print's size in world units (`KeepWorldSize`), or the
//! garment's overall growth `sqrt(area_out / area_src)` to scale the print with it
//! (`ScaleWithGarment`).
//!
//! Seam terms: the two half-edges of a UV seam (one 3D edge, two wedge pairs) weigh `SEAM_WEIGHT`
//! times the heavier of them, and their target lengths are coupled: `SeamMode::Keep` (default) gives
//! both the same length change from the source (the geometric mean of what their triangles ask), so
//! the seam's density ratio stays the source's and an undeformed garment keeps its UVs;
//! `SeamMode::Match` gives both one length, so both sides take one texel density even where the
//! source's unwrap differed. `seam_density_change` / `seam_density_mismatch` measure them.
//!
//! Local step (13 Dec, session 4): per triangle the rotation that minimises its springs in UV (a
//! fit in the source's 3D frame, then safeguarded Newton steps on the angle, from that fit and from
//! the triangle's previous rotation): the source's UV -> 3D map is not a rotation, so the frame fit
//! alone is not the springs' minimiser, and with it the iteration's energy rose and fell without
//! converging (the female preset: 200 iterations, still moving 6e-4 of the chart; with the exact
//! step, 31 iterations).
//!
//! Weighted region (triangles whose three vertices are brushed): the local step fits a similarity
//! instead of a rotation (the print's look, free of shear: what `texture_anisotropy` measures): per
//! triangle a log scale `mu` within `+-ln REGION_SCALE_LIMIT`, minimising its springs plus a prior
//! `REGION_SCALE_PRIOR S mean(mu)^2` on the region's area-weighted mean, so the region as a whole
//! keeps the mode's scale (one triangle at a time from the previous values, so it never raises the
//! energy; the earlier normalisation of the scales to their mean did, and stalled the editor).
//!
//! Weights: a half-edge between vertices of weights `a` and `b` (`vertex_weights`: 1 plus the
//! brushed dabs) weighs `min(a, b) sqrt(a b)` (`edge_weight`): inside a uniformly brushed region the
//! product `w^2`, so the region holds its targets against the pull of the rest; an edge leaving a
//! region of weight `w` weighs `sqrt(w)`, so the garment around the region gives way more than the
//! region (13 Dec, session 5, the chest dab of weight 10: the product of the two weights, `w` on
//! those edges, carried the pull into the region: 1.051 inside it; `min(a, b)^2`, 1 on them, 1.042,
//! but then the first ring outside took all of the mismatch: under the editor's shoulder stroke a
//! triangle there was crushed to 1e-4 of its UV area, garment anisotropy 14; this law 1.046 with
//! the stroke's figures as before). A wedge's
//! damping weight is `damping` times the weight of the terms that touch it, so the step length is the
//! same everywhere. The matrix's pattern and the slot of every term's entries are built once, it is
//! factored once (`TextureSolver::new`, sparse Cholesky), every iteration changes only the
//! right-hand side (one block solve for u and v); new weights rewrite the values and refactor on the
//! same symbolic analysis (`set_weights`).
//!
//! Flips (13 Dec, session 4; replaces the flip guard that stiffened flipped triangles' weights,
//! which changed the energy and its minimum, refactored about 100 times per solve and stalled the
//! iteration on its barrier): the energy carries an area barrier per triangle,
//! `BARRIER_WEIGHT w T (r0 / r - 1 - ln(r0 / r))` for a UV area ratio `r` (over its target's) below
//! `r0 = BARRIER_AREA` (1: it also pushes back every UV triangle smaller than its target; inside the
//! weighted region `REGION_BARRIER_AREA`), infinite at `r = 0`. The step is the global step in delta
//! form, `u + H^-1 (-grad / 2)`, with `H` the springs' matrix: a proxy, whose spring stiffness per
//! triangle is 1 plus the barrier's curvature there (`wanted_stiffness`), refactored (values only)
//! when a triangle wants `RESTIFFEN` times its stiffness, at most `MAX_REFACTORS` times a solve.
//! A triangle's proxy only stiffens, through a solve and the warm re-solves after it; a cold start
//! begins at 1 (session 5: with every triangle set to its wants, both ways, at each
//! refactorization, the editor's stroke test after 16 dabs cycled, a refactorization per iteration
//! for 200 iterations; softening again at each warm start cost the bench's re-solve 48 iterations
//! instead of 30 in wasm, and fewer refactorizations make each iteration cheaper). The proxy
//! changes the steps, never the energy or its minimum, so a warm start keeps its fixed point. Every
//! step is flip-free: a line search bounded by `STEP_FRACTION` of the first inversion (per triangle
//! the smallest positive root of `det(E + t D) = 0`, Smith and Schaefer 2015), then halved until the
//! energy falls. Anderson acceleration (window `ANDERSON_WINDOW`, Peng et al. 2018) of the
//! local-global map: its step is taken when it keeps every triangle and lowers the energy, else the
//! plain one.
//!
//! Start: the source UVs scaled by the garment's growth over `sigma` about the anchor (the weighted
//! region's UV centroid, or the whole garment's), or a warm start (the editor: the previous UVs,
//! with the proxy of that solve). Stop when the plain step would move no wedge farther than
//! `tolerance` times the UV chart's diagonal (default 1e-5), or when the energy fell by less than
//! `energy_tolerance` (default 1e-3) over the last `ENERGY_WINDOW` (5) iterations while no wedge
//! would move farther than `STALL_MOVE` (1e-3) of the chart, or after `iterations` (default 400;
//! then `converged` is false; it was 200 until a warm re-solve of the editor's 24-dab stroke test,
//! the 14th, needed 214 once the correspondence's wasm build changed the shirt a little: most solves
//! stop in 20-120, so the cap costs nothing where they converge). `final_change` is the plain step's largest move (not a shortened
//! step's), `energy_change` the energy's decrease. At the end the UVs are translated so the anchor's
//! centroid is where it was on the source: a print painted there (a logo) stays under the brushed
//! region.
//!
//! Not converged to `tolerance`: on the shirt moved onto the cow the iteration, accelerated, still
//! creeps along a flat valley of the energy after 200 iterations (largest move about 2e-4 of the
//! chart, mean 2e-5, energy falling 0.1% per 20 iterations; the figures no longer change in the
//! third decimal), so the solves there stop on the energy. A cold solve and a warm one end at
//! different points of that valley (UVs up to 1e-2 of the chart apart; after 18 shoulder dabs of
//! weight 8 the cold solve stops at anisotropy 1.70, the warm re-solves at 1.41).
//!
//! Triangles folded over in 3D by the fitting, or crushed below `COLLAPSED_AREA` of the median area
//! change, have no shape to keep: their target is their source UV shape at the garment's growth.
//!
//! Measured on the shirt moved onto the cow (1,528 triangles; its 3D deformation alone gives
//! anisotropy 3.06, scale spread 0.344; 27 triangles folded over by the fitting):
//! - eq. 4 with one direction per edge (each edge keeps its own current direction, length = source
//!   UV length x 3D length change), no guard: anisotropy 2.47, spread 0.236, 67 flipped triangles:
//!   the springs fold where the 3D deformation is far from developable;
//! - per-triangle rotation, no guard: anisotropy 1.52, spread 0.157, 10 flipped triangles;
//! - the same with the guard above (damping 0.01): anisotropy 1.34, spread 0.133, no flip, 35
//!   iterations. Halving only the flipped triangles' wedges instead (matrix never refactored) left
//!   UV slivers: anisotropy 2e4. A guard that ignored crushed (not inverted) triangles: 6.75.
//! - Weighted region (dab of weight 10, radius 0.6 on the chest, 14 triangles): 1.92 before; 1.14
//!   with the mean of the vertex weights as edge weight, 1.11 with their product (kept). The rest is
//!   the region's own curvature on the cow: the flattening of a curved patch cannot be isometric.
//! - 13 Dec, fitted positions of that morning, chest dab of weight 10 (`examples`-style probe,
//!   native): seam terms at `SEAM_WEIGHT` 10 took the seam mismatch from 1.53 to 1.17 (max) and the
//!   mean density change across seams to 0.11 (0.19 at weight 1); on a smooth bend of the shirt the
//!   change stays under 0.06 (test). The worst seams lie in triangles the fitting crushed to 0.5% of
//!   their area, where the flip guard, not the seam terms, decides. The similarity fit left the chest
//!   dab at 1.18 even at weight 1e4 on those positions (per triangle 1.03 to 1.47: the fitted chest is
//!   crumpled, 3D area ratios 0.021 to 0.036 side by side, and no flattening keeps every triangle's
//!   shape); on the fitting of 10:00 the same dab reached 1.05. Direct block solves on a fixed pattern
//!   (no triplet re-assembly, no CG) cut the native solve from 88 to about 60 ms; most of what is
//!   left is the flip guard's refactorizations (about 100 per solve).
//! - 13 Dec 2026, session 4 (native probe on this shared 2-core box, the five presets' fitted
//!   positions cached once; before -> after, the flip guard then this solve, keep-world-size mode):
//!   shirt on the cow anisotropy 3.295 -> 1.735 then 1.406, scale spread 0.346 -> 0.189 (0.546x)
//!   then 0.121 (0.350x); pants on the cow (also the layered preset's) 3.920 -> 1.389 then 1.265,
//!   spread 0.341x then 0.213x; the layered preset's shirt 0.525x then 0.347x; shirt on the fox
//!   0.463x (not converged in 200) then 0.281x; on the female pants 0.621x then 0.351x, shirt 0.711x
//!   then 0.307x (both not converged before); uv_flips 0 throughout. Chest dab of weight 10: 1.065
//!   then 1.055 inside the dab (the issue asks 1.05). Steps that mattered, in order: a fixed matrix
//!   with the line search alone stalled on the inversion barrier (anisotropy 1e11 from triangles
//!   crushed to nothing); an explicit barrier with the fixed matrix overshot it (steps cut to 1-30%);
//!   the proxy stiffness from the barrier's curvature made the steps whole; the exact UV-space
//!   rotation made the energy fall monotonically (before, the female presets never converged); the
//!   barrier at `BARRIER_AREA` 1 instead of 0.5 took the cow's spread from 0.41x to 0.35x; the
//!   variational region scale took the editor's re-solves from stalling (200 iterations) to converging.
//!   In Node (wasm), `run_texture_benchmark`, same box and session: the whole stage 46-52 ms (67
//!   iterations; the flip guard's 33-34 ms, 41 iterations) and the warm re-solve after one more dab
//!   21-23 ms (37 iterations; the flip guard's cold re-solve 42-44 ms). The issue asks < 15 ms.
//! - 13 Dec 2026, session 5 (same box, loaded; `docs/texture/README.md` has the details): half of
//!   the re-solve's time was the local step's Newton iterations halving 8 times at a minimum to
//!   rounding; with that stopped, the fit's per-triangle sums prepared once per set of weights, the
//!   line search's roots skipped where no area can reach zero and the proxy only stiffening, Node
//!   (wasm) `run_texture_benchmark` against this module of the session's start in the same runs:
//!   the warm re-solve after one more dab 18.7-22.9 -> 8.8-13.0 ms on that day's fitting, 14.3 ->
//!   9.0 ms on the correspondence of that evening (30 -> 29 iterations); the whole stage 41 -> 44-46
//!   ms (68 -> 111 iterations: the stiffer proxy costs the cold solve iterations; a variant that
//!   softened it in cold solves took 91 there and made the re-solves slower). Natively, a dab of
//!   that size at ten places on the shirt: 473 iterations, 267 ms in all before, 445 and 126 ms
//!   after (25 to 126 iterations each: the count is a lottery on the stop's two thresholds). The
//!   chest dab of weight 10 went from 1.0505 to 1.047 with `edge_weight` (see Weights); run on for
//!   300-1000 iterations it drifts to 1.054-1.07 with every weight law tried (the energy's valley is
//!   flat), and at weight 1000 it stays at 1.037: the springs measure in UV space and the shirt's
//!   own UVs on the chest are anisotropic (2 to 2.9 against the 3D surface).

use std::collections::HashMap;

use glam::{DMat2, DVec2, DVec3};
use nalgebra_sparse::CsrMatrix;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::job::WeightDab;
use crate::mesh::Mesh;
use crate::preconditioner::SparseCholesky;
use crate::sparse::Triplets;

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
    /// Numeric factorizations of the matrix since the previous solve (`new`, `set_weights`); the
    /// solve itself never refactors.
    pub factorizations: usize,
    /// The mode's scale `sigma` (1 when keeping the world size).
    pub sigma: f64,
}

/// A brushed vertex counts as heavy (inside a weighted region) above this weight.
pub const HEAVY_WEIGHT: f64 = 1.0 + 1e-9;

/// #V per-vertex weights of a garment: 1 plus the weight of every dab (of `garment`) whose ball
/// reaches the vertex, measured in garment space (`positions`, the source garment). `dabs` are the
/// job's dabs with their index in the job, for messages.
///
/// # Errors
/// `Error::Input` naming the dab: a non-finite centre, a radius that is not positive and finite, a
/// weight that is NaN, infinite or negative, or a dab that reaches no vertex of the garment (its
/// distance to the garment is named).
pub fn vertex_weights(positions: &[DVec3], garment_name: &str, dabs: &[(usize, &WeightDab)]) -> Result<Vec<f64>> {
    let mut weights = vec![1.0; positions.len()];
    for &(k, dab) in dabs {
        let center = DVec3::from_array(dab.center);
        if !center.is_finite() {
            return Err(Error::input(format!("texture weight {k}: the centre {:?} is not finite", dab.center)));
        }
        if !(dab.radius.is_finite() && dab.radius > 0.0) {
            return Err(Error::input(format!("texture weight {k}: the radius must be positive and finite (got {})", dab.radius)));
        }
        if !(dab.weight.is_finite() && dab.weight >= 0.0) {
            return Err(Error::input(format!("texture weight {k}: the weight must be a finite number >= 0 (got {})", dab.weight)));
        }
        let mut reached = 0;
        let mut nearest = f64::INFINITY;
        for (w, p) in weights.iter_mut().zip(positions) {
            let d = p.distance(center);
            nearest = nearest.min(d);
            if d <= dab.radius {
                *w += dab.weight;
                reached += 1;
            }
        }
        if reached == 0 {
            return Err(Error::input(format!(
                "texture weight {k}: its centre is {nearest:.3} from the nearest vertex of garment '{garment_name}', beyond its radius {}: it reaches nothing (dabs are in the source garment's coordinates)",
                dab.radius
            )));
        }
    }
    Ok(weights)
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

/// The eq. 4 solver of one garment on its transferred positions, prepared once per set of weights.
#[derive(Debug, Clone)]
pub struct TextureSolver {
    name: String,
    /// #F wedge triangles.
    wedges: Vec<[u32; 3]>,
    /// #F vertex triangles.
    triangles: Vec<[u32; 3]>,
    /// #W source UVs.
    source_uvs: Vec<DVec2>,
    /// #F source UV orientation: +1, -1, or 0 for a triangle degenerate in UV or 3D (no target
    /// shape: its edges keep their current direction and take the source length times the 3D
    /// length change).
    orientation: Vec<f64>,
    /// #F source UV -> 3D frame maps (`P_src Euv_src^-1`, the inverses of the frame -> UV maps `M`).
    frame_from_uv: Vec<DMat2>,
    /// #F x 3 per-half-edge length change over `sigma` (for degenerate triangles).
    ratios: Vec<f64>,
    /// #F x 3 source UV length of each half-edge.
    source_lengths: Vec<f64>,
    /// The UV seams: pairs of half-edges on the same 3D edge with different wedges.
    seams: Vec<[usize; 2]>,
    /// #V vertex weights.
    weights: Vec<f64>,
    /// #F triangles inside the weighted region (all three vertices heavier than 1).
    heavy: Vec<bool>,
    /// #F x 3 half-edge weights.
    term_weights: Vec<f64>,
    /// #F the proxy matrix's stiffness of each triangle's springs (1, or more where the area
    /// barrier is active: its curvature, so a step does not overshoot it).
    stiffness: Vec<f64>,
    /// #W damping weights.
    damping: Vec<f64>,
    /// #F twice the UV area of each triangle's target shape.
    target_areas: Vec<f64>,
    /// #F the shape each triangle's local step turns (`y`: the output triangle in its own frame
    /// over `sigma`, columns edges 0->1, 0->2, or for a folded or crushed one the source's at the
    /// garment's growth), and that
    /// shape through the source's frame -> UV map, unturned and turned by 90 degrees (`M y`,
    /// `M y_perp`): the local step's target for the rotation `(c, s)` is `c M y + s M y_perp`.
    fit_shapes: Vec<DMat2>,
    shape_maps: Vec<[DMat2; 2]>,
    /// #F the rotation fit's constant sums `[p, q, x]` (`fit_terms`) for the current weights.
    fit_constants: Vec<[f64; 3]>,
    growth: f64,
    sigma: f64,
    chart_diagonal: f64,
    options: TextureOptions,
    /// The matrix: its pattern is fixed at `new`; `slots` (#F x 3: entries aa, bb, ab, ba) and
    /// `diagonal_slots` (#W) index its values, so a new set of weights only rewrites them.
    matrix: CsrMatrix<f64>,
    slots: Vec<[usize; 4]>,
    diagonal_slots: Vec<usize>,
    factor: SparseCholesky,
    /// Numeric factorizations since the last `solve` (or since `new`).
    factorizations: usize,
}

impl TextureSolver {
    /// Prepares the solve for `garment` (its source positions and UV wedges) moved to `positions`
    /// (#V), with #V vertex `weights`.
    ///
    /// # Errors
    /// `Error::Input` when the garment has no UVs, a UV is not finite, the sizes disagree, the
    /// weights are not finite and >= 1, or the options are out of range; `Error::NonFinite` naming a
    /// non-finite position; solver errors from the factorisation.
    pub fn new(garment: &Mesh, positions: &[DVec3], weights: &[f64], options: &TextureOptions) -> Result<Self> {
        if !garment.has_uvs() || garment.uvs.is_empty() {
            return Err(Error::input(format!(
                "{}: the garment has no texture coordinates (UVs), so its texture cannot be re-solved: give it UVs (unwrap it) in a modelling tool, or drop its texture and texture weights from the job",
                garment.name
            )));
        }
        if !(options.tolerance.is_finite() && options.tolerance > 0.0) || !(options.damping.is_finite() && options.damping > 0.0) || options.iterations == 0 {
            return Err(Error::input(format!(
                "texture options: tolerance and damping must be positive and iterations at least 1 (got tolerance {}, damping {}, iterations {})",
                options.tolerance, options.damping, options.iterations
            )));
        }
        if !(options.energy_tolerance.is_finite() && options.energy_tolerance >= 0.0) {
            return Err(Error::input(format!("texture options: energy_tolerance must be a finite number >= 0 (got {})", options.energy_tolerance)));
        }
        if let Some(w) = garment.uvs.iter().position(|uv| !uv.is_finite()) {
            return Err(Error::input(format!("{}: UV wedge {w} is not finite ({:?})", garment.name, garment.uvs[w])));
        }
        if positions.len() != garment.positions.len() {
            return Err(Error::input(format!("{}: texture stage with {} positions for {} vertices", garment.name, positions.len(), garment.positions.len())));
        }
        if let Some(v) = positions.iter().position(|p| !p.is_finite()) {
            return Err(Error::NonFinite { what: format!("{}: transferred vertex {v} is {:?} (texture stage)", garment.name, positions[v]) });
        }
        let faces = garment.triangles.len();
        let corners = |p: &[DVec3], f: usize| garment.triangles[f].map(|v| p[v as usize]);
        let area = |p: &[DVec3]| (0..faces).map(|f| crate::mesh::triangle_area(corners(p, f))).sum::<f64>();
        let (area_src, area_out) = (area(&garment.positions), area(positions));
        let growth = if area_src > 0.0 && area_out > 0.0 { (area_out / area_src).sqrt() } else { 1.0 };
        let sigma = match options.mode {
            TextureMode::KeepWorldSize => 1.0,
            TextureMode::ScaleWithGarment => growth,
        };
        let out_normals = crate::mesh::vertex_normals(positions, &garment.triangles);
        let mut area_ratios: Vec<f64> =
            (0..faces).map(|f| crate::mesh::triangle_area(corners(positions, f)) / crate::mesh::triangle_area(corners(&garment.positions, f)).max(f64::MIN_POSITIVE)).collect();
        let mut sorted = area_ratios.clone();
        sorted.sort_by(f64::total_cmp);
        let median_ratio = sorted.get(faces / 2).copied().unwrap_or(1.0);
        for (f, r) in area_ratios.iter_mut().enumerate() {
            let [a, b, c] = corners(positions, f);
            let normal = (b - a).cross(c - a);
            let around: DVec3 = garment.triangles[f].iter().map(|&v| out_normals[v as usize]).sum();
            // folded over in 3D, or crushed: no shape to keep
            if normal.dot(around) <= 0.0 || *r < COLLAPSED_AREA * median_ratio {
                *r = -1.0;
            }
        }
        let mut orientation = Vec::with_capacity(faces);
        let mut uv_from_frame = Vec::with_capacity(faces);
        let mut frame_from_uv = Vec::with_capacity(faces);
        let mut out_frames = Vec::with_capacity(faces);
        let mut ratios = Vec::with_capacity(3 * faces);
        let mut source_lengths = Vec::with_capacity(3 * faces);
        for f in 0..faces {
            let uv = uv_edges(&garment.uvs, &garment.triangle_uvs[f]);
            let frame = frame_edges(corners(&garment.positions, f));
            let det = uv.determinant();
            let uv_scale = uv.x_axis.length_squared().max(uv.y_axis.length_squared());
            let ok = det.abs() > 1e-12 * uv_scale && uv_scale > 0.0 && frame.determinant() > 0.0;
            orientation.push(if ok { det.signum() } else { 0.0 });
            uv_from_frame.push(if ok { uv * frame.inverse() } else { DMat2::ZERO });
            frame_from_uv.push(if ok { frame * uv.inverse() } else { DMat2::ZERO });
            out_frames.push(if area_ratios[f] < 0.0 { DMat2::ZERO } else { frame_edges(corners(positions, f)) * (1.0 / sigma) });
            let (src, out) = (corners(&garment.positions, f), corners(positions, f));
            let w = garment.triangle_uvs[f];
            for k in 0..3 {
                let length = src[(k + 1) % 3].distance(src[k]);
                ratios.push(if length > 0.0 { out[(k + 1) % 3].distance(out[k]) / length / sigma } else { 1.0 / sigma });
                source_lengths.push(garment.uvs[w[(k + 1) % 3] as usize].distance(garment.uvs[w[k] as usize]));
            }
        }
        let target_areas = (0..faces)
            .map(|f| {
                let source = uv_edges(&garment.uvs, &garment.triangle_uvs[f]).determinant().abs();
                if out_frames[f] == DMat2::ZERO {
                    source * (growth / sigma).powi(2)
                } else {
                    (uv_from_frame[f] * out_frames[f]).determinant().abs()
                }
            })
            .collect();
        let fit_shapes: Vec<DMat2> = (0..faces)
            .map(|f| if out_frames[f] == DMat2::ZERO { frame_from_uv[f] * uv_edges(&garment.uvs, &garment.triangle_uvs[f]) * (growth / sigma) } else { out_frames[f] })
            .collect();
        let shape_maps =
            (0..faces).map(|f| [uv_from_frame[f] * fit_shapes[f], uv_from_frame[f] * DMat2::from_cols(fit_shapes[f].x_axis.perp(), fit_shapes[f].y_axis.perp())]).collect();
        let seams = seam_half_edges(&garment.triangles, &garment.triangle_uvs);
        let (matrix, slots, diagonal_slots) = matrix_pattern(&garment.triangle_uvs, garment.uvs.len(), &garment.name)?;
        let (lo, hi) = garment.uvs.iter().fold((DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        let mut solver = Self {
            name: garment.name.clone(),
            wedges: garment.triangle_uvs.clone(),
            triangles: garment.triangles.clone(),
            source_uvs: garment.uvs.clone(),
            orientation,
            frame_from_uv,
            ratios,
            source_lengths,
            seams,
            target_areas,
            fit_shapes,
            shape_maps,
            fit_constants: Vec::new(),
            weights: Vec::new(),
            heavy: Vec::new(),
            stiffness: vec![1.0; faces],
            term_weights: Vec::new(),
            damping: Vec::new(),
            growth,
            sigma,
            chart_diagonal: (hi - lo).length().max(f64::MIN_POSITIVE),
            options: options.clone(),
            factor: SparseCholesky::new(&identity(1)?)?,
            matrix,
            slots,
            diagonal_slots,
            factorizations: 0,
        };
        solver.check_weights(weights)?;
        solver.weights = weights.to_vec();
        solver.assemble();
        solver.factor = SparseCholesky::new(&solver.matrix).map_err(|e| solver.named_error(e))?;
        solver.factorizations = 1;
        Ok(solver)
    }

    /// Replaces the #V vertex weights (a new brush dab) and refactors on the kept symbolic analysis.
    ///
    /// # Errors
    /// As `new` for the weights; solver errors from the factorisation.
    pub fn set_weights(&mut self, weights: &[f64]) -> Result<()> {
        self.check_weights(weights)?;
        self.weights = weights.to_vec();
        self.refactor()
    }

    /// #V vertex weights in use.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// #F triangles inside the weighted region (all three vertices heavier than 1).
    pub fn heavy_triangles(&self) -> &[bool] {
        &self.heavy
    }

    /// The options in use.
    pub fn options(&self) -> &TextureOptions {
        &self.options
    }

    /// The garment's overall growth `sqrt(area_out / area_src)`.
    pub fn growth(&self) -> f64 {
        self.growth
    }

    /// The UV seams: pairs of half-edges (`3 * triangle + corner`, the edge from that corner to the
    /// next) on one 3D edge with different wedges.
    pub fn seams(&self) -> &[[usize; 2]] {
        &self.seams
    }

    fn check_weights(&self, weights: &[f64]) -> Result<()> {
        let vertices = self.triangles.iter().flatten().map(|&v| v as usize + 1).max().unwrap_or(0);
        if weights.len() < vertices {
            return Err(Error::input(format!("{}: {} texture weights for {vertices} vertices", self.name, weights.len())));
        }
        if let Some(v) = weights.iter().position(|w| !(w.is_finite() && *w >= 1.0)) {
            return Err(Error::input(format!("{}: vertex {v} has texture weight {} (weights are 1 plus the brushed dabs: finite, >= 1)", self.name, weights[v])));
        }
        Ok(())
    }

    fn named_error(&self, error: Error) -> Error {
        match error {
            Error::Input(message) => Error::input(format!("{}: texture (eq. 4): {message}", self.name)),
            other => other,
        }
    }

    /// Writes the matrix values for the current weights and proxy stiffness (the pattern is fixed).
    fn assemble(&mut self) {
        let weights = &self.weights;
        self.heavy = self.triangles.iter().map(|t| t.iter().all(|&v| weights[v as usize] > HEAVY_WEIGHT)).collect();
        let n = self.source_uvs.len();
        let mut touching = vec![0.0; n];
        self.term_weights.clear();
        let values = self.matrix.values_mut();
        values.fill(0.0);
        for tri in &self.triangles {
            for k in 0..3 {
                let (i, j) = (tri[k] as usize, tri[(k + 1) % 3] as usize);
                self.term_weights.push(edge_weight(weights[i], weights[j]));
            }
        }
        // both sides of a seam weigh alike: SEAM_WEIGHT times the heavier side
        for &[h1, h2] in &self.seams {
            let w = SEAM_WEIGHT * self.term_weights[h1].max(self.term_weights[h2]);
            self.term_weights[h1] = w;
            self.term_weights[h2] = w;
        }
        for (h, &w) in self.term_weights.iter().enumerate() {
            let wedges = &self.wedges[h / 3];
            let (a, b) = (wedges[h % 3] as usize, wedges[(h % 3 + 1) % 3] as usize);
            let [aa, bb, ab, ba] = self.slots[h];
            let proxy = w * self.stiffness[h / 3];
            values[aa] += proxy;
            values[bb] += proxy;
            values[ab] -= proxy;
            values[ba] -= proxy;
            touching[a] += w;
            touching[b] += w;
        }
        self.damping = touching.iter().map(|t| self.options.damping * t.max(1.0)).collect();
        for (slot, d) in self.diagonal_slots.iter().zip(&self.damping) {
            values[*slot] += d;
        }
        self.fit_constants = (0..self.wedges.len())
            .map(|f| {
                let mut t = [0.0; 3];
                for k in 0..3 {
                    let (a, b, w) = (self.shape_edge(f, 0, k), self.shape_edge(f, 1, k), self.term_weights[3 * f + k]);
                    t[0] += w * a.length_squared();
                    t[1] += w * b.length_squared();
                    t[2] += w * a.dot(b);
                }
                t
            })
            .collect();
    }

    fn refactor(&mut self) -> Result<()> {
        self.assemble();
        self.factor.refactor(&self.matrix).map_err(|e| self.named_error(e))?;
        self.factorizations += 1;
        Ok(())
    }

    /// Solves for the UVs, starting from `warm_start` (#W, e.g. the previous solution before a new
    /// dab, whose triangles all keep the source's orientation) or from the source UVs scaled by the
    /// garment's growth.
    ///
    /// # Errors
    /// `Error::Input` for a warm start of the wrong size; `Error::NonFinite` for a non-finite result;
    /// solver errors naming the system.
    pub fn solve(&mut self, warm_start: Option<&[DVec2]>) -> Result<TextureSolution> {
        let n = self.source_uvs.len();
        if warm_start.is_some_and(|w| w.len() != n) {
            return Err(Error::input(format!("{}: a warm start of {:?} UVs for {n} wedges", self.name, warm_start.map(<[DVec2]>::len))));
        }
        let factorizations_before = std::mem::take(&mut self.factorizations);
        let anchor_source = self.anchor_centroid(&self.source_uvs);
        let start_scale = self.growth / self.sigma;
        let mut current: Vec<DVec2> = match warm_start {
            Some(w) => w.to_vec(),
            None => self.source_uvs.iter().map(|&uv| anchor_source + (uv - anchor_source) * start_scale).collect(),
        };
        let chart = self.chart_diagonal * start_scale;
        let faces = self.wedges.len();
        // a cold start begins with the plain matrix; a warm one keeps the proxy of the solve it
        // continues (already factored with the new weights by `set_weights`)
        if warm_start.is_none() && self.stiffness.iter().any(|&s| s != 1.0) {
            self.stiffness.fill(1.0);
            self.refactor()?;
        }
        let mut refactors = 0;
        let mut targets = vec![DVec2::ZERO; 3 * faces];
        let mut trial_targets = targets.clone();
        // per triangle the rotation (cos, sin) of the last local step (zero: none yet)
        let mut angles = vec![DVec2::ZERO; faces];
        let mut prior = self.targets(&current, &mut targets, &mut angles);
        let mut trial_angles = angles.clone();
        let mut gradient = vec![DVec2::ZERO; n];
        let mut trial_gradient = vec![DVec2::ZERO; n];
        let mut energy = self.energy(&current, &targets) + prior + self.barrier(&current, Some(&mut gradient));
        // the energy before each iteration, for the stop on a stalled energy
        let mut energies: Vec<f64> = Vec::new();
        let mut energy_change = f64::INFINITY;
        let mut anderson = Anderson::new(ANDERSON_WINDOW, 2 * n);
        let mut block = vec![0.0; 2 * n];
        let (mut iterations, mut final_change, mut shortened, mut accelerated) = (0, f64::INFINITY, 0, 0);
        let mut held = vec![false; faces];
        let mut converged = false;
        while iterations < self.options.iterations {
            iterations += 1;
            let plain = self.global_step(&current, &targets, &gradient, &mut block);
            // the fixed-point residual of the iteration (not the length of a shortened step)
            final_change = current.iter().zip(&plain).map(|(a, b)| a.distance(*b)).fold(0.0, f64::max) / chart;
            energies.push(energy);
            energy_change = energies.len().checked_sub(ENERGY_WINDOW + 1).map_or(f64::INFINITY, |k| (energies[k] - energy) / energies[k].max(f64::MIN_POSITIVE));
            if final_change <= self.options.tolerance || (energy_change <= self.options.energy_tolerance && final_change <= STALL_MOVE) {
                if self.largest_step(&current, &plain, &mut held) >= 1.0 {
                    current = plain;
                }
                converged = true;
                break;
            }
            // Anderson acceleration of the local-global map, kept only when it keeps every triangle
            // and lowers the energy (else the plain step, which is a descent direction)
            let mut next = None;
            if let Some(candidate) = anderson.extrapolate(&current, &plain) {
                if self.largest_step(&current, &candidate, &mut held) >= 1.0 {
                    trial_angles.copy_from_slice(&angles);
                    let trial_prior = self.targets(&candidate, &mut trial_targets, &mut trial_angles);
                    let e = self.energy(&candidate, &trial_targets) + trial_prior + self.barrier(&candidate, Some(&mut trial_gradient));
                    if e < energy {
                        next = Some((candidate, trial_prior, e));
                        accelerated += 1;
                    }
                }
            }
            let accepted = next.as_ref().map(|&(_, p, e)| (p, e));
            let found = match next {
                Some((candidate, _, _)) => Some(candidate),
                None => {
                    // the plain step, shortened to keep every triangle, then halved until the
                    // energy falls
                    let mut t = self.largest_step(&current, &plain, &mut held);
                    if t < 1.0 {
                        shortened += 1;
                    }
                    let mut found = None;
                    for _ in 0..MAX_HALVINGS {
                        let step: Vec<DVec2> = current.iter().zip(&plain).map(|(a, b)| *a + (*b - *a) * t).collect();
                        if self.energy(&step, &targets) + prior + self.barrier(&step, None) <= energy {
                            found = Some(step);
                            break;
                        }
                        t *= 0.5;
                    }
                    found
                }
            };
            let Some(step) = found else {
                break; // no step lowers the energy: stalled, not converged
            };
            current = step;
            if refactors < MAX_REFACTORS && self.restiffen(&current) {
                self.refactor()?;
                refactors += 1;
            }
            // the local step at the new iterate (done already for an accelerated step)
            if let Some((p, e)) = accepted {
                std::mem::swap(&mut angles, &mut trial_angles);
                std::mem::swap(&mut targets, &mut trial_targets);
                std::mem::swap(&mut gradient, &mut trial_gradient);
                (prior, energy) = (p, e);
            } else {
                prior = self.targets(&current, &mut targets, &mut angles);
                energy = self.energy(&current, &targets) + prior + self.barrier(&current, Some(&mut gradient));
            }
        }
        let shift = anchor_source - self.anchor_centroid(&current);
        for uv in &mut current {
            *uv += shift;
        }
        if let Some(w) = current.iter().position(|uv| !uv.is_finite()) {
            return Err(Error::NonFinite { what: format!("{}: texture stage, UV wedge {w}", self.name) });
        }
        Ok(TextureSolution {
            uvs: current,
            iterations,
            final_change,
            energy_change,
            converged,
            stiffened: held.iter().filter(|&&h| h).count(),
            step_backs: shortened,
            accelerated,
            factorizations: factorizations_before + std::mem::take(&mut self.factorizations),
            sigma: self.sigma,
        })
    }

    /// One global step of eq. 4 from `current` toward the half-edge `targets`, with the area
    /// barrier's `barrier_gradient`: `current + H^-1 (-grad / 2)`, `H` the fixed (proxy) matrix, one
    /// block solve for u and v. Where the proxy stiffness is 1 this is the plain global step.
    fn global_step(&self, current: &[DVec2], targets: &[DVec2], barrier_gradient: &[DVec2], block: &mut [f64]) -> Vec<DVec2> {
        let n = current.len();
        block.fill(0.0);
        for (h, (t, w)) in targets.iter().zip(&self.term_weights).enumerate() {
            let wedges = &self.wedges[h / 3];
            let (a, b) = (wedges[h % 3] as usize, wedges[(h % 3 + 1) % 3] as usize);
            let r = (*t - (current[b] - current[a])) * *w;
            block[b] += r.x;
            block[a] -= r.x;
            block[n + b] += r.y;
            block[n + a] -= r.y;
        }
        for (w, g) in barrier_gradient.iter().enumerate() {
            block[w] -= 0.5 * g.x;
            block[n + w] -= 0.5 * g.y;
        }
        self.factor.solve_block_in_place(block, 2);
        (0..n).map(|w| current[w] + DVec2::new(block[w], block[n + w])).collect()
    }

    /// Sets the proxy stiffness of each triangle whose area barrier's curvature at `uvs` wants
    /// `RESTIFFEN` times more than it has to what it wants; true when one changed (the matrix then
    /// needs refactoring).
    fn restiffen(&mut self, uvs: &[DVec2]) -> bool {
        let mut changed = false;
        for f in 0..self.wedges.len() {
            let (wanted, has) = (self.wanted_stiffness(uvs, f), self.stiffness[f]);
            if wanted > RESTIFFEN * has {
                self.stiffness[f] = wanted;
                changed = true;
            }
        }
        changed
    }

    /// The proxy stiffness triangle `f` wants at `uvs`: 1 plus the area barrier's curvature over
    /// that of its springs, about `r0 / r^2` for an area ratio `r` below `BARRIER_AREA` (`r0`).
    fn wanted_stiffness(&self, uvs: &[DVec2], f: usize) -> f64 {
        let (o, target) = (self.orientation[f], self.target_areas[f]);
        if o == 0.0 || target.is_nan() || target <= 0.0 {
            return 1.0;
        }
        let r0 = self.barrier_area(f);
        let r = uv_edges(uvs, &self.wedges[f]).determinant() * o / target;
        if r >= r0 || r.is_nan() || r <= 0.0 {
            return 1.0;
        }
        // in the triangle's linear size l (r = l^2): the barrier's second derivative
        // k T (6 r0 / r^2 - 2 / r) against its springs' (about 6.9 w T for a well-shaped triangle)
        (1.0 + BARRIER_WEIGHT * (6.0 * r0 / (r * r) - 2.0 / r) / 6.9).clamp(1.0, MAX_STIFFNESS)
    }

    /// The area barrier: per triangle whose UV area over its target's, `r`, is below
    /// `barrier_area` (`r0`), `BARRIER_WEIGHT` times its half-edges' mean weight times its target
    /// area times `r0 / r - 1 - ln(r0 / r)` (zero with zero slope at `r0`, infinite at `r = 0`);
    /// its gradient per wedge into `gradient` when given.
    fn barrier(&self, uvs: &[DVec2], mut gradient: Option<&mut [DVec2]>) -> f64 {
        if let Some(g) = gradient.as_deref_mut() {
            g.fill(DVec2::ZERO);
        }
        let mut total = 0.0;
        for (f, wedges) in self.wedges.iter().enumerate() {
            let (o, target) = (self.orientation[f], self.target_areas[f]);
            if o == 0.0 || target.is_nan() || target <= 0.0 {
                continue;
            }
            let e = uv_edges(uvs, wedges);
            let r0 = self.barrier_area(f);
            let r = e.determinant() * o / target;
            if r >= r0 {
                continue;
            }
            let k = BARRIER_WEIGHT * (self.term_weights[3 * f] + self.term_weights[3 * f + 1] + self.term_weights[3 * f + 2]) / 3.0;
            if r.is_nan() || r <= 0.0 {
                return f64::INFINITY;
            }
            total += k * target * (r0 / r - 1.0 - (r0 / r).ln());
            if let Some(g) = gradient.as_deref_mut() {
                // d/d(det) of the term, times d(det)/d(corner)
                let slope = k * o * (r - r0) / (r * r);
                let (d1, d2) = (DVec2::new(e.y_axis.y, -e.y_axis.x), DVec2::new(-e.x_axis.y, e.x_axis.x));
                let [a, b, c] = wedges.map(|w| w as usize);
                g[b] += d1 * slope;
                g[c] += d2 * slope;
                g[a] -= (d1 + d2) * slope;
            }
        }
        total
    }

    /// The area ratio below which triangle `f`'s barrier acts: `BARRIER_AREA`, or
    /// `REGION_BARRIER_AREA` inside the weighted region (whose shape, not area, is kept).
    fn barrier_area(&self, f: usize) -> f64 {
        if self.heavy[f] {
            REGION_BARRIER_AREA
        } else {
            BARRIER_AREA
        }
    }

    /// Eq. 4's energy without its damping term: `sum w |(u_b - u_a) - target|^2` over half-edges.
    fn energy(&self, uvs: &[DVec2], targets: &[DVec2]) -> f64 {
        targets
            .iter()
            .zip(&self.term_weights)
            .enumerate()
            .map(|(h, (t, w))| {
                let wedges = &self.wedges[h / 3];
                let (a, b) = (wedges[h % 3] as usize, wedges[(h % 3 + 1) % 3] as usize);
                w * (uvs[b] - uvs[a] - *t).length_squared()
            })
            .sum()
    }

    /// Where on the step `from -> to` (0 to 1 and beyond) triangle `f` first reaches zero UV area:
    /// the smallest positive root of the quadratic `det(E + s D) = 0` (E its UV edges at `from`, D
    /// their change); infinity when its area stays positive over the whole step (a root beyond it
    /// is not looked for), or when it has no target shape or is flipped at `from`.
    fn first_inversion(&self, from: &[DVec2], to: &[DVec2], f: usize) -> f64 {
        let o = self.orientation[f];
        if o == 0.0 {
            return f64::INFINITY;
        }
        let wedges = &self.wedges[f];
        let e = uv_edges(from, wedges);
        let d = uv_edges(to, wedges) - e;
        let area = e.determinant() * o;
        if area.is_nan() || area <= 0.0 {
            return f64::INFINITY;
        }
        let a = d.determinant() * o;
        let b = (e.x_axis.perp_dot(d.y_axis) + d.x_axis.perp_dot(e.y_axis)) * o;
        // positive all along the step (the quadratic's least value on [0, 1] above zero): no
        // inversion within it, the usual case, without the roots
        let least = if a > 0.0 && b < 0.0 && -b < 2.0 * a { area - b * b / (4.0 * a) } else { area.min(a + b + area) };
        if least > 0.0 {
            return f64::INFINITY;
        }
        first_positive_root(a, b, area)
    }

    /// The share `t` in (0, 1] of the step `from -> to` to take so that no triangle flips (Smith and
    /// Schaefer 2015): `STEP_FRACTION` of the first inversion over all triangles, or 1 when none
    /// inverts within the step. Marks the triangle that limits a step in `held`.
    fn largest_step(&self, from: &[DVec2], to: &[DVec2], held: &mut [bool]) -> f64 {
        let mut limit = f64::INFINITY;
        let mut limiting = None;
        for f in 0..self.wedges.len() {
            let root = self.first_inversion(from, to, f);
            if root < limit {
                limit = root;
                limiting = Some(f);
            }
        }
        if limit > 1.0 {
            return 1.0;
        }
        if let Some(f) = limiting {
            held[f] = true;
        }
        STEP_FRACTION * limit
    }

    /// The half-edge targets (#F x 3) at the iterate `current`.
    /// `angles` (#F) holds each triangle's rotation `(cos, sin)` from the previous local step (zero
    /// for none) and receives the new ones: the local step never ends at a higher energy than that
    /// angle gives, so the iteration's energy does not rise through the local step.
    fn targets(&self, current: &[DVec2], targets: &mut [DVec2], angles: &mut [DVec2]) -> f64 {
        let mut prior = 0.0;
        let limit = REGION_SCALE_LIMIT.ln();
        // weighted region: (triangle, its fit terms, rotation, log scale, target area)
        let mut region: Vec<(usize, [f64; 5], DVec2, f64, f64)> = Vec::new();
        let mut shapes = vec![DMat2::ZERO; self.wedges.len()];
        for (f, wedges) in self.wedges.iter().enumerate() {
            if self.orientation[f] != 0.0 {
                // Fit the rotation in the source triangle's 3D frame: the output triangle against the
                // current UV edges seen through the source's UV -> 3D map.
                let x = self.frame_from_uv[f] * uv_edges(current, wedges);
                let m = self.fit_shapes[f] * x.transpose();
                let (c, s) = (m.x_axis.x + m.y_axis.y, m.y_axis.x - m.x_axis.y);
                let r = (c * c + s * s).sqrt();
                // then refine it for the UV springs' own measure (the source's UV -> 3D map is not
                // a rotation, so the fit above is not their minimiser; Newton on the angle)
                let fit = if r > 0.0 { DVec2::new(c / r, s / r) } else { DVec2::X };
                let terms = self.fit_terms(f, current);
                let previous_scale = if angles[f] == DVec2::ZERO { 1.0 } else { angles[f].length() };
                let previous = angles[f] / previous_scale;
                let z = refine_rotation(&terms, previous_scale, fit, previous);
                if self.heavy[f] {
                    region.push((f, terms, z, previous_scale.ln().clamp(-limit, limit), self.target_areas[f]));
                }
                angles[f] = z * previous_scale;
                let [a, b] = self.shape_maps[f];
                shapes[f] = a * z.x + b * z.y;
            }
        }
        // The weighted region fits a similarity per triangle (the print's look, free of shear):
        // the log scales `mu` minimise the springs plus a prior on their area-weighted mean,
        // `REGION_SCALE_PRIOR S mean^2` (S the region's spring sums), which holds the region as a
        // whole at the mode's scale, one triangle at a time from their previous values (so the
        // local step never raises the energy).
        if !region.is_empty() {
            let area: f64 = region.iter().map(|r| r.4).sum::<f64>().max(f64::MIN_POSITIVE);
            let stiffness: f64 = REGION_SCALE_PRIOR * region.iter().map(|r| scale_terms(&r.1, r.2).1).sum::<f64>();
            let mut mean: f64 = region.iter().map(|r| r.3 * r.4).sum::<f64>() / area;
            for r in region.iter_mut() {
                let share = r.4 / area;
                let others = mean - share * r.3;
                let mu = region_scale(scale_terms(&r.1, r.2), stiffness, share, others, r.3);
                mean = others + share * mu;
                r.3 = mu;
            }
            prior = stiffness * mean * mean;
            for &(f, _, z, mu, _) in &region {
                angles[f] = z * mu.exp();
                shapes[f] *= mu.exp();
            }
        }
        for (f, wedges) in self.wedges.iter().enumerate() {
            if self.orientation[f] != 0.0 {
                let (e01, e02) = (shapes[f].x_axis, shapes[f].y_axis);
                targets[3 * f] = e01;
                targets[3 * f + 1] = e02 - e01;
                targets[3 * f + 2] = -e02;
            } else {
                for k in 0..3 {
                    let (a, b) = (wedges[k] as usize, wedges[(k + 1) % 3] as usize);
                    let source = self.source_uvs[b] - self.source_uvs[a];
                    let direction = (current[b] - current[a]).try_normalize().or_else(|| source.try_normalize()).unwrap_or(DVec2::X);
                    targets[3 * f + k] = direction * (source.length() * self.ratios[3 * f + k]);
                }
            }
        }
        // Seam terms: both sides of a seam take one length change (`keep`: their lengths keep the
        // source's ratio) or one length (`match`), the geometric mean of what their triangles ask.
        for &[h1, h2] in &self.seams {
            let (l1, l2) = (targets[h1].length(), targets[h2].length());
            let (s1, s2) = (self.source_lengths[h1], self.source_lengths[h2]);
            if !(l1 > 0.0 && l2 > 0.0 && s1 > 0.0 && s2 > 0.0) {
                continue;
            }
            let (want1, want2) = match self.options.seams {
                SeamMode::Keep => {
                    let change = ((l1 / s1) * (l2 / s2)).sqrt();
                    (change * s1, change * s2)
                }
                SeamMode::Match => {
                    let length = (l1 * l2).sqrt();
                    (length, length)
                }
            };
            targets[h1] *= want1 / l1;
            targets[h2] *= want2 / l2;
        }
        prior
    }

    /// The sums of triangle `f`'s spring energy as a function of the similarity `lambda R` applied
    /// to its shape `y` (edges 0->1, 0->2 in the source's 3D frame):
    /// `sum w |e - lambda M R y_k|^2 = E - 2 lambda (alpha c + beta s) + lambda^2 (p c^2 + q s^2 +
    /// 2 x c s)`, with `e` the half-edges at `current`, `M` the frame -> UV map, `c, s` the cosine
    /// and sine of `R` (`R y = c y + s y_perp`); returns `[alpha, beta, p, q, x]`.
    fn fit_terms(&self, f: usize, current: &[DVec2]) -> [f64; 5] {
        let wedges = &self.wedges[f];
        let (mut alpha, mut beta) = (0.0, 0.0);
        for k in 0..3 {
            let e = (current[wedges[(k + 1) % 3] as usize] - current[wedges[k] as usize]) * self.term_weights[3 * f + k];
            alpha += e.dot(self.shape_edge(f, 0, k));
            beta += e.dot(self.shape_edge(f, 1, k));
        }
        let [p, q, x] = self.fit_constants[f];
        [alpha, beta, p, q, x]
    }

    /// Half-edge `k` (0->1, 1->2, 2->0) of triangle `f`'s shape through the frame -> UV map,
    /// unturned (`which` 0) or turned by 90 degrees (1).
    fn shape_edge(&self, f: usize, which: usize, k: usize) -> DVec2 {
        let m = self.shape_maps[f][which];
        match k {
            0 => m.x_axis,
            1 => m.y_axis - m.x_axis,
            _ => -m.y_axis,
        }
    }

    /// #F per triangle, its signed UV area in `uvs` over its target's (negative: flipped; 1 for a
    /// triangle with no target shape).
    pub fn area_ratios(&self, uvs: &[DVec2]) -> Vec<f64> {
        (0..self.wedges.len())
            .map(|f| {
                if self.orientation[f] == 0.0 || self.target_areas[f] <= 0.0 {
                    1.0
                } else {
                    uv_edges(uvs, &self.wedges[f]).determinant() * self.orientation[f] / self.target_areas[f]
                }
            })
            .collect()
    }

    /// Area-weighted UV centroid of the weighted region's triangles (of all triangles when nothing is
    /// brushed), with the areas of the source UVs.
    fn anchor_centroid(&self, uvs: &[DVec2]) -> DVec2 {
        let any_heavy = self.heavy.iter().any(|&h| h);
        let mut sum = DVec2::ZERO;
        let mut total = 0.0;
        for (f, wedges) in self.wedges.iter().enumerate() {
            if any_heavy && !self.heavy[f] {
                continue;
            }
            let area = 0.5 * uv_edges(&self.source_uvs, wedges).determinant().abs();
            let [p, q, r] = wedges.map(|w| uvs[w as usize]);
            sum += (p + q + r) / 3.0 * area;
            total += area;
        }
        if total > 0.0 {
            sum / total
        } else {
            uvs.iter().copied().sum::<DVec2>() / uvs.len().max(1) as f64
        }
    }
}

/// The eq. 4 weight of a half-edge between vertices of weights `a` and `b`: `min(a, b) sqrt(a b)`
/// (`w^2` inside a region brushed to `w`, `sqrt(w)` on an edge leaving it, 1 elsewhere).
pub fn edge_weight(a: f64, b: f64) -> f64 {
    a.min(b) * (a * b).sqrt()
}

/// The UV seams of a mesh: pairs of half-edges (`3 * triangle + corner`) on the same 3D edge whose
/// wedges differ (edges with more than two sides, non-manifold, are left out).
pub fn seam_half_edges(triangles: &[[u32; 3]], triangle_uvs: &[[u32; 3]]) -> Vec<[usize; 2]> {
    let mut sides: HashMap<[u32; 2], Vec<(usize, [u32; 2])>> = HashMap::new();
    for (f, (tri, wedges)) in triangles.iter().zip(triangle_uvs).enumerate() {
        for k in 0..3 {
            let (i, j) = (tri[k], tri[(k + 1) % 3]);
            let (a, b) = (wedges[k], wedges[(k + 1) % 3]);
            sides.entry([i.min(j), i.max(j)]).or_default().push((3 * f + k, if i < j { [a, b] } else { [b, a] }));
        }
    }
    let mut seams: Vec<[usize; 2]> = sides.values().filter(|s| s.len() == 2 && s[0].1 != s[1].1).map(|s| [s[0].0.min(s[1].0), s[0].0.max(s[1].0)]).collect();
    seams.sort_unstable();
    seams
}

/// The eq. 4 matrix's pattern for `wedges` (#F wedge triangles) over `n` wedges, with the value
/// slots of each half-edge's four entries (aa, bb, ab, ba) and of each wedge's diagonal.
fn matrix_pattern(wedges: &[[u32; 3]], n: usize, name: &str) -> Result<(CsrMatrix<f64>, Vec<[usize; 4]>, Vec<usize>)> {
    let mut triplets = Triplets::with_capacity(n, n, 12 * wedges.len() + n);
    for w in wedges {
        for k in 0..3 {
            let (a, b) = (w[k] as usize, w[(k + 1) % 3] as usize);
            triplets.push(a, b, 1.0);
            triplets.push(b, a, 1.0);
        }
    }
    for w in 0..n {
        triplets.push(w, w, 1.0);
    }
    let matrix = triplets.to_csr(&format!("{name}: texture (eq. 4)"))?;
    let slot = |row: usize, col: usize| -> Result<usize> {
        let (start, end) = (matrix.row_offsets()[row], matrix.row_offsets()[row + 1]);
        matrix.col_indices()[start..end].binary_search(&col).map(|k| start + k).map_err(|_| Error::internal(format!("{name}: texture matrix lacks entry ({row}, {col})")))
    };
    let mut slots = Vec::with_capacity(3 * wedges.len());
    for w in wedges {
        for k in 0..3 {
            let (a, b) = (w[k] as usize, w[(k + 1) % 3] as usize);
            slots.push([slot(a, a)?, slot(b, b)?, slot(a, b)?, slot(b, a)?]);
        }
    }
    let diagonal = (0..n).map(|w| slot(w, w)).collect::<Result<_>>()?;
    Ok((matrix, slots, diagonal))
}

/// Columns `uv_1 - uv_0`, `uv_2 - uv_0` of a triangle's wedges.
pub fn uv_edges(uvs: &[DVec2], wedges: &[u32; 3]) -> DMat2 {
    let [a, b, c] = wedges.map(|w| uvs[w as usize]);
    DMat2::from_cols(b - a, c - a)
}

/// Columns `x_1 - x_0`, `x_2 - x_0` of a 3D triangle in its own orthonormal 2D frame (x along the
/// first edge, y toward the third corner, so the determinant is twice the area, never negative).
pub fn frame_edges([a, b, c]: [DVec3; 3]) -> DMat2 {
    let (e1, e2) = (b - a, c - a);
    let x = e1.normalize_or_zero();
    let y = (e2 - x * e2.dot(x)).normalize_or_zero();
    DMat2::from_cols(DVec2::new(e1.length(), 0.0), DVec2::new(e2.dot(x), e2.dot(y)))
}

fn identity(n: usize) -> Result<CsrMatrix<f64>> {
    let mut t = Triplets::new(n, n);
    for i in 0..n {
        t.push(i, i, 1.0);
    }
    t.to_csr("identity")
}

/// The smallest positive root of `a t^2 + b t + c` (`c > 0`), infinity when there is none.
fn first_positive_root(a: f64, b: f64, c: f64) -> f64 {
    let positive = |t: f64| if t > 0.0 && t.is_finite() { t } else { f64::INFINITY };
    if a.abs() <= 1e-14 * (b.abs() + c.abs()) {
        return if b < 0.0 { positive(-c / b) } else { f64::INFINITY };
    }
    let discriminant = b * b - 4.0 * a * c;
    if discriminant < 0.0 {
        return f64::INFINITY;
    }
    // the two roots without cancellation: q / a and c / q
    let q = -0.5 * (b + b.signum() * discriminant.sqrt());
    if q == 0.0 {
        return f64::INFINITY;
    }
    positive(q / a).min(positive(c / q))
}

/// Anderson acceleration (type II, Walker and Ni 2011) of a fixed-point map `u -> G(u)` on vectors
/// of `len` reals, over the last `window` iterates: from the residuals `f = G(u) - u` it combines
/// the last map values so that the combined residual is least in the least-squares sense.
#[derive(Debug, Clone)]
struct Anderson {
    window: usize,
    /// The previous iterate's `G(u)` and residual, flattened (x then y).
    last: Option<(Vec<f64>, Vec<f64>)>,
    /// Differences of consecutive map values and residuals, oldest first.
    d_g: Vec<Vec<f64>>,
    d_f: Vec<Vec<f64>>,
    len: usize,
}

impl Anderson {
    fn new(window: usize, len: usize) -> Self {
        Self { window, last: None, d_g: Vec::new(), d_f: Vec::new(), len }
    }

    /// Records `u` and `G(u)`; returns the accelerated next iterate once there is a difference to
    /// combine (`None` on the first call, or when the least squares are degenerate).
    fn extrapolate(&mut self, u: &[DVec2], g: &[DVec2]) -> Option<Vec<DVec2>> {
        let n = self.len / 2;
        let flat = |v: &[DVec2]| -> Vec<f64> { v.iter().map(|p| p.x).chain(v.iter().map(|p| p.y)).collect() };
        let g = flat(g);
        let f: Vec<f64> = g.iter().zip(flat(u)).map(|(a, b)| a - b).collect();
        if let Some((g0, f0)) = self.last.take() {
            if self.d_g.len() == self.window {
                self.d_g.remove(0);
                self.d_f.remove(0);
            }
            self.d_g.push(g.iter().zip(&g0).map(|(a, b)| a - b).collect());
            self.d_f.push(f.iter().zip(&f0).map(|(a, b)| a - b).collect());
        }
        let m = self.d_f.len();
        let result = if m == 0 {
            None
        } else {
            // normal equations of min |f - dF theta|, lightly regularised
            let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
            let mut gram = vec![0.0; m * m];
            let mut rhs = vec![0.0; m];
            for i in 0..m {
                for j in 0..=i {
                    let v = dot(&self.d_f[i], &self.d_f[j]);
                    gram[i * m + j] = v;
                    gram[j * m + i] = v;
                }
                rhs[i] = dot(&self.d_f[i], &f);
            }
            let trace: f64 = (0..m).map(|i| gram[i * m + i]).sum();
            for i in 0..m {
                gram[i * m + i] += 1e-10 * trace.max(f64::MIN_POSITIVE);
            }
            solve_dense(&mut gram, &mut rhs, m).map(|theta| {
                let mut next = g.clone();
                for (t, dg) in theta.iter().zip(&self.d_g) {
                    for (x, d) in next.iter_mut().zip(dg) {
                        *x -= t * d;
                    }
                }
                (0..n).map(|w| DVec2::new(next[w], next[n + w])).collect::<Vec<_>>()
            })
        };
        self.last = Some((g, f));
        result.filter(|v: &Vec<DVec2>| v.iter().all(|p| p.is_finite()))
    }
}

/// Solves the dense `m x m` system (row-major, symmetric positive definite) by Gaussian elimination
/// with partial pivoting; `None` when it is singular.
fn solve_dense(a: &mut [f64], b: &mut [f64], m: usize) -> Option<Vec<f64>> {
    for k in 0..m {
        let pivot = (k..m).max_by(|&i, &j| a[i * m + k].abs().total_cmp(&a[j * m + k].abs()))?;
        if a[pivot * m + k] == 0.0 || a[pivot * m + k].is_nan() {
            return None;
        }
        if pivot != k {
            for j in 0..m {
                a.swap(k * m + j, pivot * m + j);
            }
            b.swap(k, pivot);
        }
        for i in k + 1..m {
            let factor = a[i * m + k] / a[k * m + k];
            for j in k..m {
                a[i * m + j] -= factor * a[k * m + j];
            }
            b[i] -= factor * b[k];
        }
    }
    let mut x = vec![0.0; m];
    for k in (0..m).rev() {
        let sum: f64 = (k + 1..m).map(|j| a[k * m + j] * x[j]).sum();
        x[k] = (b[k] - sum) / a[k * m + k];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The rotation `(cos, sin)` that minimises a triangle's spring energy (`TextureSolver::fit_terms`)
/// at the similarity scale `scale`: safeguarded Newton steps on the angle from `previous` (the last
/// local step's; zero for none) and from `fit` (the fit in the 3D frame) when that starts lower; the
/// lower end. The source's UV -> 3D map is not a rotation, so the fit in the frame alone is not the
/// springs' minimiser.
fn refine_rotation(&[alpha, beta, p, q, x]: &[f64; 5], scale: f64, fit: DVec2, previous: DVec2) -> DVec2 {
    let (alpha, beta) = (alpha / scale, beta / scale);
    let energy = |z: DVec2| -2.0 * (alpha * z.x + beta * z.y) + p * z.x * z.x + q * z.y * z.y + 2.0 * x * z.x * z.y;
    let descend = |z: DVec2| {
        safeguarded_newton(
            z,
            energy,
            |z| {
                let (c, s) = (z.x, z.y);
                let d1 = 2.0 * (alpha * s - beta * c) + 2.0 * (q - p) * s * c + 2.0 * x * (c * c - s * s);
                let d2 = 2.0 * (alpha * c + beta * s) + 2.0 * (q - p) * (c * c - s * s) - 8.0 * x * s * c;
                (d1, d2)
            },
            // z turned by -atan(step)
            |z, step| DVec2::new(z.x + z.y * step, z.y - z.x * step) / (1.0 + step * step).sqrt(),
        )
    };
    if previous == DVec2::ZERO {
        return descend(fit).0;
    }
    let from_previous = descend(previous);
    if energy(fit) < from_previous.1 {
        let from_fit = descend(fit);
        if from_fit.1 < from_previous.1 {
            return from_fit.0;
        }
    }
    from_previous.0
}

/// `(A, B)` of a triangle's springs as a function of its similarity's scale `lambda` at rotation
/// `z`: `E - 2 A lambda + B lambda^2` (`TextureSolver::fit_terms`).
fn scale_terms(&[alpha, beta, p, q, x]: &[f64; 5], z: DVec2) -> (f64, f64) {
    let (c, s) = (z.x, z.y);
    (alpha * c + beta * s, p * c * c + q * s * s + 2.0 * x * c * s)
}

/// The log scale `mu` of one weighted-region triangle: minimises
/// `-2 A e^mu + B e^(2 mu) + k (others + share mu)^2` (its springs, `(A, B)` from `scale_terms`,
/// and the region's prior on its mean log scale, `others` the other triangles' part of it) within
/// `+-ln REGION_SCALE_LIMIT`, by safeguarded Newton steps from `start`.
fn region_scale((a, b): (f64, f64), k: f64, share: f64, others: f64, start: f64) -> f64 {
    if b.is_nan() || b <= 0.0 {
        return start;
    }
    let limit = REGION_SCALE_LIMIT.ln();
    let value = |mu: f64| -2.0 * a * mu.exp() + b * (2.0 * mu).exp() + k * (others + share * mu).powi(2);
    let derivatives = |mu: f64| {
        let (e, e2) = (mu.exp(), (2.0 * mu).exp());
        (-2.0 * a * e + 2.0 * b * e2 + 2.0 * k * share * (others + share * mu), -2.0 * a * e + 4.0 * b * e2 + 2.0 * k * share * share)
    };
    safeguarded_newton(start.clamp(-limit, limit), value, derivatives, |mu, step| (mu - step).clamp(-limit, limit)).0
}

/// Minimises a function of one degree of freedom from `start` by Newton steps (`derivatives`: its
/// first and second derivative; a small fixed step where it is not convex), each halved until the
/// `value` falls (`step_by(state, step)` moves the state by `-step`): never ends above the start.
fn safeguarded_newton<T: Copy>(start: T, value: impl Fn(T) -> f64, derivatives: impl Fn(T) -> (f64, f64), step_by: impl Fn(T, f64) -> T) -> (T, f64) {
    let (mut state, mut current) = (start, value(start));
    for _ in 0..12 {
        let (d1, d2) = derivatives(state);
        // at a minimum to rounding: the model's decrease below what the value can resolve (the
        // halvings below would only spend evaluations)
        if d2 > 0.0 && 0.5 * d1 * d1 / d2 <= 1e-14 * (current.abs() + d2) {
            break;
        }
        let mut step = if d2 > 0.0 { d1 / d2 } else { 0.1 * d1.signum() };
        let (mut moved, mut whole) = (false, d2 > 0.0);
        for _ in 0..8 {
            let trial = step_by(state, step);
            let v = value(trial);
            if v < current {
                state = trial;
                current = v;
                moved = true;
                break;
            }
            step *= 0.5;
            whole = false;
        }
        // a whole Newton step this small leaves an error of about its square
        if !moved || step.abs() < 1e-10 || (whole && step.abs() < 1e-7) {
            break;
        }
    }
    (state, current)
}
