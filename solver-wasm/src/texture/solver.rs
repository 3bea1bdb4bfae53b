//! `TextureSolver`: eq. 4's matrix on a fixed pattern, factored once (values rewritten and refactored
//! on the same symbolic analysis when the weights or the proxy stiffness change), and the iteration:
//! targets from the local step, the global step, the flip-free line search, Anderson acceleration,
//! the stop.

use glam::{DMat2, DVec2, DVec3};
use nalgebra_sparse::CsrMatrix;

use super::anderson::Anderson;
use super::*;
use crate::error::{Error, Result};
use crate::mesh::Mesh;
use crate::preconditioner::SparseCholesky;
use crate::sparse::Triplets;

/// The eq. 4 solver of one garment on its transferred positions, prepared once per set of weights.
#[derive(Debug, Clone)]
pub struct TextureSolver {
    pub(super) name: String,
    /// #F wedge triangles.
    pub(super) wedges: Vec<[u32; 3]>,
    /// #F vertex triangles.
    pub(super) triangles: Vec<[u32; 3]>,
    /// #W source UVs.
    pub(super) source_uvs: Vec<DVec2>,
    /// #F source UV orientation: +1, -1, or 0 for a triangle degenerate in UV or 3D (no target
    /// shape: its edges keep their current direction and take the source length times the 3D
    /// length change).
    pub(super) orientation: Vec<f64>,
    /// #F source UV -> 3D frame maps (`P_src Euv_src^-1`, the inverses of the frame -> UV maps `M`).
    pub(super) frame_from_uv: Vec<DMat2>,
    /// #F x 3 per-half-edge length change over `sigma` (for degenerate triangles).
    pub(super) ratios: Vec<f64>,
    /// #F x 3 source UV length of each half-edge.
    pub(super) source_lengths: Vec<f64>,
    /// The UV seams: pairs of half-edges on the same 3D edge with different wedges.
    pub(super) seams: Vec<[usize; 2]>,
    /// #V vertex weights.
    pub(super) weights: Vec<f64>,
    /// #F triangles inside the weighted region (all three vertices heavier than 1).
    pub(super) heavy: Vec<bool>,
    /// #F x 3 half-edge weights.
    pub(super) term_weights: Vec<f64>,
    /// #F the proxy matrix's stiffness of each triangle's springs (1, or more where the area
    /// barrier is active: its curvature, so a step does not overshoot it).
    pub(super) stiffness: Vec<f64>,
    /// #W damping weights.
    pub(super) damping: Vec<f64>,
    /// #F twice the UV area of each triangle's target shape.
    pub(super) target_areas: Vec<f64>,
    /// #F the shape each triangle's local step turns (`y`: the output triangle in its own frame
    /// over `sigma`, columns edges 0->1, 0->2, or for a folded or crushed one the source's at the
    /// garment's growth), and that
    /// shape through the source's frame -> UV map, unturned and turned by 90 degrees (`M y`,
    /// `M y_perp`): the local step's target for the rotation `(c, s)` is `c M y + s M y_perp`.
    pub(super) fit_shapes: Vec<DMat2>,
    pub(super) shape_maps: Vec<[DMat2; 2]>,
    /// #F the rotation fit's constant sums `[p, q, x]` (`fit_terms`) for the current weights.
    pub(super) fit_constants: Vec<[f64; 3]>,
    pub(super) growth: f64,
    pub(super) sigma: f64,
    pub(super) chart_diagonal: f64,
    pub(super) options: TextureOptions,
    /// The matrix: its pattern is fixed at `new`; `slots` (#F x 3: entries aa, bb, ab, ba) and
    /// `diagonal_slots` (#W) index its values, so a new set of weights only rewrites them.
    pub(super) matrix: CsrMatrix<f64>,
    pub(super) slots: Vec<[usize; 4]>,
    pub(super) diagonal_slots: Vec<usize>,
    pub(super) factor: SparseCholesky,
    /// Numeric factorizations since the last `solve` (or since `new`).
    pub(super) factorizations: usize,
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

    pub(super) fn check_weights(&self, weights: &[f64]) -> Result<()> {
        let vertices = self.triangles.iter().flatten().map(|&v| v as usize + 1).max().unwrap_or(0);
        if weights.len() < vertices {
            return Err(Error::input(format!("{}: {} texture weights for {vertices} vertices", self.name, weights.len())));
        }
        if let Some(v) = weights.iter().position(|w| !(w.is_finite() && *w >= 1.0)) {
            return Err(Error::input(format!("{}: vertex {v} has texture weight {} (weights are 1 plus the brushed dabs: finite, >= 1)", self.name, weights[v])));
        }
        Ok(())
    }

    pub(super) fn named_error(&self, error: Error) -> Error {
        match error {
            Error::Input(message) => Error::input(format!("{}: texture (eq. 4): {message}", self.name)),
            other => other,
        }
    }

    /// Writes the matrix values for the current weights and proxy stiffness (the pattern is fixed).
    pub(super) fn assemble(&mut self) {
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

    pub(super) fn refactor(&mut self) -> Result<()> {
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
    pub(super) fn global_step(&self, current: &[DVec2], targets: &[DVec2], barrier_gradient: &[DVec2], block: &mut [f64]) -> Vec<DVec2> {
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
    pub(super) fn anchor_centroid(&self, uvs: &[DVec2]) -> DVec2 {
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

/// The eq. 4 matrix's pattern for `wedges` (#F wedge triangles) over `n` wedges, with the value
/// slots of each half-edge's four entries (aa, bb, ab, ba) and of each wedge's diagonal.
pub(super) fn matrix_pattern(wedges: &[[u32; 3]], n: usize, name: &str) -> Result<(CsrMatrix<f64>, Vec<[usize; 4]>, Vec<usize>)> {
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

pub(super) fn identity(n: usize) -> Result<CsrMatrix<f64>> {
    let mut t = Triplets::new(n, n);
    for i in 0..n {
        t.push(i, i, 1.0);
    }
    t.to_csr("identity")
}
