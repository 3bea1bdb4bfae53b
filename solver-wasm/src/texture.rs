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
//! (`ScaleWithGarment`). Both sides of a UV seam take their target from the same 3D edge at the same
//! source density, so the seam keeps one texel density (`seam_density_mismatch` measures it).
//!
//! Weights: a half-edge's weight is the product of its two vertex weights (`vertex_weights`: 1 plus the
//! brushed dabs), so a brushed region holds its targets against the pull of the rest. A wedge's
//! damping weight is `damping` times the weight of the terms that touch it, so the step length is the
//! same everywhere. The matrix depends only on the weights: it is factored once
//! (`TextureSolver::new`; Cholesky-preconditioned CG then converges in one step), every iteration
//! changes only the right-hand side and starts from the previous iterate; new weights refactor on
//! the same symbolic analysis (`set_weights`).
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
//! paper's "more damping", made local), the matrix is refactored on its kept symbolic analysis and
//! the iteration redone (`MAX_STIFFENING` times); if a flip remains, the whole step is halved back
//! toward the previous iterate (which had none) until none does. No result ever has a flip.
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

use glam::{DMat2, DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::job::WeightDab;
use crate::mesh::Mesh;
use crate::pcg::{PcgOptions, SpdSolver};
use crate::preconditioner::PreconditionerKind;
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
}

impl Default for TextureOptions {
    fn default() -> Self {
        Self { mode: TextureMode::KeepWorldSize, iterations: 200, tolerance: 1e-5, damping: 0.01 }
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
    /// PCG iterations, summed over the eq. 4 iterations and both columns.
    pub pcg_iterations: usize,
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
/// Iterations redone after stiffening, per solve, at most.
pub const MAX_REDO: usize = 400;

/// An output triangle whose area ratio (output over source) is below this share of the median
/// ratio is crushed: like a triangle folded over in 3D, it has no shape to keep and takes its source
/// UV shape at the garment's growth instead.
pub const COLLAPSED_AREA: f64 = 0.05;

/// The flip guard also acts on a UV triangle whose area falls below this share of its target's.
pub const CRUSHED_AREA: f64 = 0.1;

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
    solver: SpdSolver,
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
            for k in 0..3 {
                let length = src[(k + 1) % 3].distance(src[k]);
                ratios.push(if length > 0.0 { out[(k + 1) % 3].distance(out[k]) / length / sigma } else { 1.0 / sigma });
            }
        }
        let target_areas = (0..faces)
            .map(|f| {
                let source = uv_edges(&garment.uvs, &garment.triangle_uvs[f]).determinant().abs();
                if out_frames[f] == DMat2::ZERO { source * (growth / sigma).powi(2) } else { (uv_from_frame[f] * out_frames[f]).determinant().abs() }
            })
            .collect();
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
            solver: SpdSolver::new(identity(1)?, PreconditionerKind::Jacobi)?,
        };
        solver.check_weights(weights)?;
        solver.weights = weights.to_vec();
        let matrix = solver.assemble()?;
        solver.solver = SpdSolver::new(matrix, PreconditionerKind::Cholesky)?
            .named(format!("{}: texture (eq. 4)", garment.name))
            .with_options(PcgOptions { tolerance: 1e-12, max_iterations: 100 });
        Ok(solver)
    }

    /// Replaces the #V vertex weights (a new brush dab) and refactors on the kept symbolic analysis.
    ///
    /// # Errors
    /// As `new` for the weights; solver errors from the factorisation.
    pub fn set_weights(&mut self, weights: &[f64]) -> Result<()> {
        self.check_weights(weights)?;
        self.weights = weights.to_vec();
        let matrix = self.assemble()?;
        self.solver.refactor(matrix)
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

    fn assemble(&mut self) -> Result<nalgebra_sparse::CsrMatrix<f64>> {
        let weights = &self.weights;
        self.heavy = self.triangles.iter().map(|t| t.iter().all(|&v| weights[v as usize] > HEAVY_WEIGHT)).collect();
        let n = self.source_uvs.len();
        let mut triplets = Triplets::with_capacity(n, n, 12 * self.triangles.len() + n);
        let mut touching = vec![0.0; n];
        self.term_weights.clear();
        for (f, (tri, wedges)) in self.triangles.iter().zip(&self.wedges).enumerate() {
            for k in 0..3 {
                let (i, j) = (tri[k] as usize, tri[(k + 1) % 3] as usize);
                let (a, b) = (wedges[k] as usize, wedges[(k + 1) % 3] as usize);
                let w = weights[i] * weights[j] * self.stiffness[f];
                triplets.push(a, a, w);
                triplets.push(b, b, w);
                triplets.push(a, b, -w);
                triplets.push(b, a, -w);
                touching[a] += w;
                touching[b] += w;
                self.term_weights.push(w);
            }
        }
        self.damping = touching.iter().map(|t| self.options.damping * t.max(1.0)).collect();
        for (w, d) in self.damping.iter().enumerate() {
            triplets.push(w, w, *d);
        }
        triplets.to_csr(&format!("{}: texture (eq. 4)", self.name))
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
        let anchor_source = self.anchor_centroid(&self.source_uvs);
        let start_scale = self.growth / self.sigma;
        let mut current: Vec<DVec2> = match warm_start {
            Some(w) => w.to_vec(),
            None => self.source_uvs.iter().map(|&uv| anchor_source + (uv - anchor_source) * start_scale).collect(),
        };
        let chart = self.chart_diagonal * start_scale;
        let (mut iterations, mut final_change, mut step_backs, mut pcg_iterations, mut stiffening, mut redo) = (0, f64::INFINITY, 0, 0, 0, 0);
        let mut targets = vec![DVec2::ZERO; 3 * self.triangles.len()];
        while iterations < self.options.iterations && redo < MAX_REDO {
            iterations += 1;
            self.targets(&current, &mut targets);
            let mut rhs = [vec![0.0; n], vec![0.0; n]];
            for (h, (t, w)) in targets.iter().zip(&self.term_weights).enumerate() {
                let wedges = &self.wedges[h / 3];
                let (a, b) = (wedges[h % 3] as usize, wedges[(h % 3 + 1) % 3] as usize);
                for c in 0..2 {
                    rhs[c][b] += w * t[c];
                    rhs[c][a] -= w * t[c];
                }
            }
            for (w, (uv, d)) in current.iter().zip(&self.damping).enumerate() {
                rhs[0][w] += d * uv.x;
                rhs[1][w] += d * uv.y;
            }
            let warm = [current.iter().map(|p| p.x).collect::<Vec<_>>(), current.iter().map(|p| p.y).collect::<Vec<_>>()];
            let solved = self.solver.solve_many(&rhs, Some(&warm))?;
            pcg_iterations += solved.iter().map(|s| s.iterations).sum::<usize>();
            let mut next: Vec<DVec2> = (0..n).map(|w| DVec2::new(solved[0].x[w], solved[1].x[w])).collect();
            let flipped = self.flipped_triangles(&next);
            if !flipped.is_empty() {
                if stiffening < MAX_STIFFENING {
                    stiffening += 1;
                    for &f in &flipped {
                        self.stiffness[f] *= 4.0;
                    }
                    let matrix = self.assemble()?;
                    self.solver.refactor(matrix)?;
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
            converged: final_change <= self.options.tolerance,
            stiffened: self.stiffness.iter().filter(|&&s| s > 1.0).count(),
            step_backs,
            pcg_iterations,
            sigma: self.sigma,
        })
    }

    /// The half-edge targets (#F x 3) at the iterate `current`.
    fn targets(&self, current: &[DVec2], targets: &mut [DVec2]) {
        for (f, wedges) in self.wedges.iter().enumerate() {
            if self.orientation[f] != 0.0 {
                // Fit the rotation in the source triangle's 3D frame: the output triangle against the
                // current UV edges seen through the source's UV -> 3D map.
                let x = self.frame_from_uv[f] * uv_edges(current, wedges);
                let y = if self.out_frames[f] == DMat2::ZERO { self.frame_from_uv[f] * uv_edges(&self.source_uvs, wedges) * (self.growth / self.sigma) } else { self.out_frames[f] };
                let m = y * x.transpose();
                let angle = (m.y_axis.x - m.x_axis.y).atan2(m.x_axis.x + m.y_axis.y);
                let target = self.uv_from_frame[f] * DMat2::from_angle(angle) * y;
                let (e01, e02) = (target.x_axis, target.y_axis);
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

fn identity(n: usize) -> Result<nalgebra_sparse::CsrMatrix<f64>> {
    let mut t = Triplets::new(n, n);
    for i in 0..n {
        t.push(i, i, 1.0);
    }
    t.to_csr("identity")
}
