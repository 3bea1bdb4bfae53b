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
//! Weighted region (triangles whose three vertices are brushed): the local step fits a similarity
//! instead of a rotation (the print's look, free of shear: what `texture_anisotropy` measures), the
//! per-triangle scales normalised to the region's area-weighted mean (within `REGION_SCALE_LIMIT`),
//! so the region as a whole keeps the mode's scale.
//!
//! Weights: a half-edge's weight is the product of its two vertex weights (`vertex_weights`: 1 plus the
//! brushed dabs), so a brushed region holds its targets against the pull of the rest. A wedge's
//! damping weight is `damping` times the weight of the terms that touch it, so the step length is the
//! same everywhere. The matrix depends only on the weights: its pattern and the slot of every term's
//! entries are built once, it is factored once (`TextureSolver::new`, sparse Cholesky), every
//! iteration changes only the right-hand side (one block solve for u and v) and starts from the
//! previous iterate; new weights rewrite the values and refactor on the same symbolic analysis
//! (`set_weights`).
//!
//! Start: the source UVs scaled by the garment's growth over `sigma` about the anchor (the weighted
//! region's UV centroid, or the whole garment's), so the slow global mode is right from the first
//! step. Stop when an iteration moves no wedge farther than `tolerance` times the UV chart's diagonal
//! (default 1e-5), or after `iterations` (default 200; then `converged` is false). At the end the UVs
//! are translated so the anchor's centroid is where it was on the source: a print painted there (a
//! logo) stays under the brushed region.
//!
//! Flip guard: a triangle whose UV orientation after a solve differs from the source's, or whose UV
//! area fell below `CRUSHED_AREA` of its target's, gets 4x the weight (and so the damping: the
//! paper's "more damping", made local; at most `MAX_STIFFNESS`), the matrix is refactored on its kept
//! symbolic analysis and the iteration redone (`MAX_STIFFENING` times); if a flip remains, the whole
//! step is halved back toward the previous iterate (which had none) until none does. No result ever
//! has a flip. The stiffness belongs to one solve: every solve starts from 1.
//!
//! Convergence is that of this guarded iteration: the accepted move is below the tolerance. A step
//! the guard halved counts too, so a solve that starts where a triangle sits on the guard's barrier
//! (area just above `CRUSHED_AREA`, as the solution of a crumpled garment has) halves every step to
//! nothing and stops at once, unchanged. That is why a warm start from the previous solution does not
//! work for a new dab (13 Dec, the app's editor: every warm re-solve "converged" in one iteration
//! without applying the dab, while the stiffness, then kept across solves, grew 4^6 per solve until
//! the matrix lost positive definiteness after 12 to 14 dabs). The editor solves from the cold start.
//! Measured then (native probe, shirt on the cow): asking for an unhalved last step, the cold solve
//! does not converge either (it ends at the redo limit after 104 iterations); with the guard off the
//! iteration still moves 1.5e-4 of the chart per iteration after 200. A guard that holds back only
//! the refused triangles' wedges, a barrier stiffness, or freezing refused shapes all left it
//! unconverged in 200 to 400 iterations. A real fix needs a faster iteration (acceleration) and a
//! guard that does not stall it. Not done.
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
    /// Most eq. 4 iterations. Default 200.
    pub iterations: usize,
    /// Stop when an iteration moves no wedge farther than this share of the UV chart's diagonal.
    /// Default 1e-5.
    pub tolerance: f64,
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
        Self { mode: TextureMode::KeepWorldSize, iterations: 200, tolerance: 1e-5, damping: 0.01, seams: SeamMode::Keep }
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
    /// True when `final_change` fell below the tolerance.
    pub converged: bool,
    /// Triangles the flip guard stiffened.
    pub stiffened: usize,
    /// Wedges the flip guard stepped back to the previous iterate, summed over iterations.
    pub step_backs: usize,
    /// Numeric factorizations of the matrix during the solve (flip-guard stiffening).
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


/// Stiffening rounds per solve before the flip guard steps back instead.
pub const MAX_STIFFENING: usize = 6;
/// The flip guard's largest stiffness (the matrix stays well conditioned).
pub const MAX_STIFFNESS: f64 = 1e6;
/// Iterations redone after stiffening, per solve, at most.
pub const MAX_REDO: usize = 400;

/// An output triangle whose area ratio (output over source) is below this share of the median
/// ratio is crushed: like a triangle folded over in 3D, it has no shape to keep and takes its source
/// UV shape at the garment's growth instead.
pub const COLLAPSED_AREA: f64 = 0.05;

/// The flip guard also acts on a UV triangle whose area falls below this share of its target's.
pub const CRUSHED_AREA: f64 = 0.1;

/// A half-edge on a UV seam weighs this many times its triangle's other half-edges (the seam terms).
pub const SEAM_WEIGHT: f64 = 10.0;

/// In the weighted region each triangle's scale may differ from its target's by at most this factor
/// (either way) around the region's mean.
pub const REGION_SCALE_LIMIT: f64 = 2.0;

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
    /// #F source 3D frame -> UV maps (`Euv_src P_src^-1`) and their inverses.
    uv_from_frame: Vec<DMat2>,
    frame_from_uv: Vec<DMat2>,
    /// #F output triangles in their own frames, over `sigma` (columns: edges 0->1, 0->2).
    out_frames: Vec<DMat2>,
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
    /// #F flip-guard stiffness (1 until a triangle flips).
    stiffness: Vec<f64>,
    /// #F x 3 half-edge weights.
    term_weights: Vec<f64>,
    /// #W damping weights.
    damping: Vec<f64>,
    /// #F twice the UV area of each triangle's target shape.
    target_areas: Vec<f64>,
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
    /// Numeric factorizations since the last `solve` began (or since `new`).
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
        let mut area_ratios: Vec<f64> = (0..faces).map(|f| crate::mesh::triangle_area(corners(positions, f)) / crate::mesh::triangle_area(corners(&garment.positions, f)).max(f64::MIN_POSITIVE)).collect();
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
                if out_frames[f] == DMat2::ZERO { source * (growth / sigma).powi(2) } else { (uv_from_frame[f] * out_frames[f]).determinant().abs() }
            })
            .collect();
        let seams = seam_half_edges(&garment.triangles, &garment.triangle_uvs);
        let (matrix, slots, diagonal_slots) = matrix_pattern(&garment.triangle_uvs, garment.uvs.len(), &garment.name)?;
        let (lo, hi) = garment.uvs.iter().fold((DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        let mut solver = Self {
            name: garment.name.clone(),
            wedges: garment.triangle_uvs.clone(),
            triangles: garment.triangles.clone(),
            source_uvs: garment.uvs.clone(),
            orientation,
            uv_from_frame,
            frame_from_uv,
            out_frames,
            ratios,
            source_lengths,
            seams,
            target_areas,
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

    /// Writes the matrix values for the current weights and stiffness (the pattern is fixed).
    fn assemble(&mut self) {
        let weights = &self.weights;
        self.heavy = self.triangles.iter().map(|t| t.iter().all(|&v| weights[v as usize] > HEAVY_WEIGHT)).collect();
        let n = self.source_uvs.len();
        let mut touching = vec![0.0; n];
        self.term_weights.clear();
        let values = self.matrix.values_mut();
        values.fill(0.0);
        for (f, tri) in self.triangles.iter().enumerate() {
            for k in 0..3 {
                let (i, j) = (tri[k] as usize, tri[(k + 1) % 3] as usize);
                self.term_weights.push(weights[i] * weights[j] * self.stiffness[f]);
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
            values[aa] += w;
            values[bb] += w;
            values[ab] -= w;
            values[ba] -= w;
            touching[a] += w;
            touching[b] += w;
        }
        self.damping = touching.iter().map(|t| self.options.damping * t.max(1.0)).collect();
        for (slot, d) in self.diagonal_slots.iter().zip(&self.damping) {
            values[*slot] += d;
        }
    }

    fn refactor(&mut self) -> Result<()> {
        self.assemble();
        self.factor.refactor(&self.matrix).map_err(|e| self.named_error(e))?;
        self.factorizations += 1;
        Ok(())
    }

    /// Solves for the UVs, starting from `warm_start` (#W, e.g. the previous solution before a new
    /// dab) or from the source UVs scaled by the garment's growth.
    ///
    /// # Errors
    /// `Error::Input` for a warm start of the wrong size; `Error::NonFinite` for a non-finite result;
    /// solver errors naming the system.
    pub fn solve(&mut self, warm_start: Option<&[DVec2]>) -> Result<TextureSolution> {
        let n = self.source_uvs.len();
        if warm_start.is_some_and(|w| w.len() != n) {
            return Err(Error::input(format!("{}: a warm start of {:?} UVs for {n} wedges", self.name, warm_start.map(<[DVec2]>::len))));
        }
        let factorizations_before = self.factorizations;
        let anchor_source = self.anchor_centroid(&self.source_uvs);
        let start_scale = self.growth / self.sigma;
        let mut current: Vec<DVec2> = match warm_start {
            Some(w) => w.to_vec(),
            None => self.source_uvs.iter().map(|&uv| anchor_source + (uv - anchor_source) * start_scale).collect(),
        };
        let chart = self.chart_diagonal * start_scale;
        // the guard's stiffness belongs to one solve (it grew without bound across the editor's
        // re-solves until the matrix lost positive definiteness)
        if self.stiffness.iter().any(|&s| s != 1.0) {
            self.stiffness.fill(1.0);
            self.refactor()?;
        }
        let (mut iterations, mut final_change, mut step_backs, mut stiffening, mut redo) = (0, f64::INFINITY, 0, 0, 0);
        let mut converged = false;
        let mut targets = vec![DVec2::ZERO; 3 * self.triangles.len()];
        let mut block = vec![0.0; 2 * n];
        while iterations < self.options.iterations && redo < MAX_REDO {
            iterations += 1;
            self.targets(&current, &mut targets);
            // right-hand sides x | y in one column-major block, solved by one sweep of the factor
            block.fill(0.0);
            for (h, (t, w)) in targets.iter().zip(&self.term_weights).enumerate() {
                let wedges = &self.wedges[h / 3];
                let (a, b) = (wedges[h % 3] as usize, wedges[(h % 3 + 1) % 3] as usize);
                block[b] += w * t.x;
                block[a] -= w * t.x;
                block[n + b] += w * t.y;
                block[n + a] -= w * t.y;
            }
            for (w, (uv, d)) in current.iter().zip(&self.damping).enumerate() {
                block[w] += d * uv.x;
                block[n + w] += d * uv.y;
            }
            self.factor.solve_block_in_place(&mut block, 2);
            let mut next: Vec<DVec2> = (0..n).map(|w| DVec2::new(block[w], block[n + w])).collect();
            let flipped = self.flipped_triangles(&next);
            if !flipped.is_empty() {
                if stiffening < MAX_STIFFENING {
                    stiffening += 1;
                    for &f in &flipped {
                        self.stiffness[f] = (self.stiffness[f] * 4.0).min(MAX_STIFFNESS);
                    }
                    self.refactor()?;
                    iterations -= 1;
                    redo += 1;
                    continue;
                }
                step_backs += self.step_back(&current, &mut next);
            }
            stiffening = 0;
            final_change = current.iter().zip(&next).map(|(a, b)| a.distance(*b)).fold(0.0, f64::max) / chart;
            if final_change == 0.0 && step_backs > 0 {
                final_change = f64::INFINITY; // stepped all the way back: stuck, not converged
            }
            current = next;
            if final_change <= self.options.tolerance {
                converged = true;
                break;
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
            converged,
            stiffened: self.stiffness.iter().filter(|&&s| s > 1.0).count(),
            step_backs,
            factorizations: self.factorizations - factorizations_before,
            sigma: self.sigma,
        })
    }

    /// The half-edge targets (#F x 3) at the iterate `current`.
    fn targets(&self, current: &[DVec2], targets: &mut [DVec2]) {
        // weighted region: (triangle, log of its best-fit scale, target area)
        let mut region: Vec<(usize, f64, f64)> = Vec::new();
        let mut shapes = vec![DMat2::ZERO; self.wedges.len()];
        for (f, wedges) in self.wedges.iter().enumerate() {
            if self.orientation[f] != 0.0 {
                // Fit the rotation in the source triangle's 3D frame: the output triangle against the
                // current UV edges seen through the source's UV -> 3D map.
                let x = self.frame_from_uv[f] * uv_edges(current, wedges);
                let y = if self.out_frames[f] == DMat2::ZERO { self.frame_from_uv[f] * uv_edges(&self.source_uvs, wedges) * (self.growth / self.sigma) } else { self.out_frames[f] };
                let m = y * x.transpose();
                let (c, s) = (m.x_axis.x + m.y_axis.y, m.y_axis.x - m.x_axis.y);
                let r = c.hypot(s);
                let rotation = if r > 0.0 { DMat2::from_cols(DVec2::new(c / r, s / r), DVec2::new(-s / r, c / r)) } else { DMat2::IDENTITY };
                shapes[f] = self.uv_from_frame[f] * rotation * y;
                let size = y.x_axis.length_squared() + y.y_axis.length_squared();
                if self.heavy[f] && r > 0.0 && size > 0.0 {
                    region.push((f, (r / size).ln(), self.target_areas[f]));
                }
            }
        }
        // The weighted region fits a similarity per triangle (the print's look, free of shear),
        // its scales normalised to the region's mean so the region keeps the mode's scale.
        let total: f64 = region.iter().map(|r| r.2).sum();
        if total > 0.0 {
            let mean = region.iter().map(|r| r.1 * r.2).sum::<f64>() / total;
            let limit = REGION_SCALE_LIMIT.ln();
            for &(f, log_scale, _) in &region {
                shapes[f] *= (log_scale - mean).clamp(-limit, limit).exp();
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
    }

    /// #F per triangle, its signed UV area in `uvs` over its target's (negative: flipped; 1 for a
    /// triangle with no target shape).
    pub fn area_ratios(&self, uvs: &[DVec2]) -> Vec<f64> {
        (0..self.wedges.len())
            .map(|f| if self.orientation[f] == 0.0 || self.target_areas[f] <= 0.0 { 1.0 } else { uv_edges(uvs, &self.wedges[f]).determinant() * self.orientation[f] / self.target_areas[f] })
            .collect()
    }

    /// Triangles whose UV orientation differs from the source's, or whose UV area fell below
    /// `CRUSHED_AREA` of their target's.
    fn flipped_triangles(&self, uvs: &[DVec2]) -> Vec<usize> {
        (0..self.wedges.len())
            .filter(|&f| self.orientation[f] != 0.0 && !(uv_edges(uvs, &self.wedges[f]).determinant() * self.orientation[f] > CRUSHED_AREA * self.target_areas[f]))
            .collect()
    }

    /// Moves `next` back toward `previous` (which has no flip) by halving the whole step until no
    /// triangle is flipped; returns the halvings.
    fn step_back(&self, previous: &[DVec2], next: &mut [DVec2]) -> usize {
        let proposed = next.to_vec();
        let mut blend = 1.0;
        let mut halvings = 0;
        while !self.flipped_triangles(next).is_empty() {
            halvings += 1;
            blend = if halvings > 30 { 0.0 } else { blend * 0.5 };
            for (w, uv) in next.iter_mut().enumerate() {
                *uv = previous[w] + (proposed[w] - previous[w]) * blend;
            }
            // All the way back: `previous` itself may fail the crushed-area test (a garment crumpled
            // in 3D), and looping on would never end.
            if blend == 0.0 {
                break;
            }
        }
        halvings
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
