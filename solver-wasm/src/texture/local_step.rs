//! The local step: per triangle the rotation (in the brushed region, the similarity) that minimises
//! its springs, by safeguarded Newton steps from the frame fit and from the previous rotation.

use glam::DVec2;

use super::*;

impl TextureSolver {
    /// The half-edge targets (#F x 3) at the iterate `current`.
    /// `angles` (#F) holds each triangle's rotation `(cos, sin)` from the previous local step (zero
    /// for none) and receives the new ones: the local step never ends at a higher energy than that
    /// angle gives, so the iteration's energy does not rise through the local step.
    pub(super) fn targets(&self, current: &[DVec2], targets: &mut [DVec2], angles: &mut [DVec2]) -> f64 {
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
    pub(super) fn fit_terms(&self, f: usize, current: &[DVec2]) -> [f64; 5] {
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
    pub(super) fn shape_edge(&self, f: usize, which: usize, k: usize) -> DVec2 {
        let m = self.shape_maps[f][which];
        match k {
            0 => m.x_axis,
            1 => m.y_axis - m.x_axis,
            _ => -m.y_axis,
        }
    }
}

/// The rotation `(cos, sin)` that minimises a triangle's spring energy (`TextureSolver::fit_terms`)
/// at the similarity scale `scale`: safeguarded Newton steps on the angle from `previous` (the last
/// local step's; zero for none) and from `fit` (the fit in the 3D frame) when that starts lower; the
/// lower end. The source's UV -> 3D map is not a rotation, so the fit in the frame alone is not the
/// springs' minimiser.
pub(super) fn refine_rotation(&[alpha, beta, p, q, x]: &[f64; 5], scale: f64, fit: DVec2, previous: DVec2) -> DVec2 {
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
pub(super) fn scale_terms(&[alpha, beta, p, q, x]: &[f64; 5], z: DVec2) -> (f64, f64) {
    let (c, s) = (z.x, z.y);
    (alpha * c + beta * s, p * c * c + q * s * s + 2.0 * x * c * s)
}

/// The log scale `mu` of one weighted-region triangle: minimises
/// `-2 A e^mu + B e^(2 mu) + k (others + share mu)^2` (its springs, `(A, B)` from `scale_terms`,
/// and the region's prior on its mean log scale, `others` the other triangles' part of it) within
/// `+-ln REGION_SCALE_LIMIT`, by safeguarded Newton steps from `start`.
pub(super) fn region_scale((a, b): (f64, f64), k: f64, share: f64, others: f64, start: f64) -> f64 {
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
pub(super) fn safeguarded_newton<T: Copy>(start: T, value: impl Fn(T) -> f64, derivatives: impl Fn(T) -> (f64, f64), step_by: impl Fn(T, f64) -> T) -> (T, f64) {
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
