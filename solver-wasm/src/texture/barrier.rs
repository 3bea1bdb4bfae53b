//! The flip barrier: per triangle an area barrier on its UV area ratio, the proxy stiffness its
//! curvature asks for, the energy, and the largest step before a triangle inverts.

use glam::DVec2;

use super::*;

impl TextureSolver {
    /// Sets the proxy stiffness of each triangle whose area barrier's curvature at `uvs` wants
    /// `RESTIFFEN` times more than it has to what it wants; true when one changed (the matrix then
    /// needs refactoring).
    pub(super) fn restiffen(&mut self, uvs: &[DVec2]) -> bool {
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
    pub(super) fn wanted_stiffness(&self, uvs: &[DVec2], f: usize) -> f64 {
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
    pub(super) fn barrier(&self, uvs: &[DVec2], mut gradient: Option<&mut [DVec2]>) -> f64 {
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
    pub(super) fn barrier_area(&self, f: usize) -> f64 {
        if self.heavy[f] {
            REGION_BARRIER_AREA
        } else {
            BARRIER_AREA
        }
    }

    /// Eq. 4's energy without its damping term: `sum w |(u_b - u_a) - target|^2` over half-edges.
    pub(super) fn energy(&self, uvs: &[DVec2], targets: &[DVec2]) -> f64 {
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
    pub(super) fn first_inversion(&self, from: &[DVec2], to: &[DVec2], f: usize) -> f64 {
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
    pub(super) fn largest_step(&self, from: &[DVec2], to: &[DVec2], held: &mut [bool]) -> f64 {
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
}

/// The smallest positive root of `a t^2 + b t + c` (`c > 0`), infinity when there is none.
pub(super) fn first_positive_root(a: f64, b: f64, c: f64) -> f64 {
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
