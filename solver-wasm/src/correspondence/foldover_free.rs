//! The foldover-free energy of Garanzha et al. 2021 ("Foldover-free maps in 50 lines of code") and its
//! minimizer, shared by the untangling problems: the crease repair's chart (`crease_repair`), the
//! untangling on the target's surface (`surface_untangle`) and the pattern's flattening
//! (`pattern`).
//!
//! Per triangle, with `J` its 2x2 Jacobian against its rest shape:
//! `(1 - theta) |J|^2 / chi(det J, eps) + theta (det J^2 + 1) / chi(det J, eps)`,
//! `chi(d, eps) = (d + sqrt(eps^2 + d^2)) / 2`. It is finite for any `eps > 0`, a folded start
//! included (unlike a barrier's), and as `eps` falls by the paper's rule its minimizers have every
//! `det J > 0` wherever the boundary admits such a map. The first term is the shape (conformal)
//! distortion, scale-free; the second holds the area near the rest area.

use glam::{DMat2, DVec2};

/// The weight of the area term against the shape term (the paper's 2D value).
pub(crate) const THETA: f64 = 1.0 / 128.0;

fn chi(d: f64, eps: f64) -> f64 {
    0.5 * (d + (eps * eps + d * d).sqrt())
}

fn chi_derivative(d: f64, eps: f64) -> f64 {
    0.5 * (1.0 + d / (eps * eps + d * d).sqrt())
}

/// One triangle's energy at Jacobian `j` and its derivative with respect to `j`.
pub(crate) fn triangle_energy(j: DMat2, eps: f64) -> (f64, DMat2) {
    let d = j.determinant();
    let c = chi(d, eps);
    let frobenius = j.x_axis.length_squared() + j.y_axis.length_squared();
    let energy = (1.0 - THETA) * frobenius / c + THETA * (d * d + 1.0) / c;
    let dc = chi_derivative(d, eps);
    // d/dJ of |J|^2 / chi and of (d^2 + 1) / chi; d(det J)/dJ is J's cofactor matrix.
    let cofactor = DMat2::from_cols(DVec2::new(j.y_axis.y, -j.y_axis.x), DVec2::new(-j.x_axis.y, j.x_axis.x));
    let d_shape_dd = -frobenius * dc / (c * c);
    let d_area_dd = 2.0 * d / c - (d * d + 1.0) * dc / (c * c);
    (energy, j * (2.0 * (1.0 - THETA) / c) + cofactor * ((1.0 - THETA) * d_shape_dd + THETA * d_area_dd))
}

/// An untangling problem over 2D unknowns.
pub(crate) trait Objective {
    /// The energy at `eps` and, when `gradient` is given, its gradient (overwritten).
    fn energy(&self, x: &[DVec2], eps: f64, gradient: Option<&mut [DVec2]>) -> f64;
    /// The smallest `det J` over the triangles.
    fn min_det(&self, x: &[DVec2]) -> f64;
}

/// Garanzha et al. 2021's loop: minimize at `eps`, lower `eps` by how far the minimum moved and by the
/// smallest determinant, until every determinant is positive and the energy has settled, or
/// `max_iterations` L-BFGS steps are spent. Returns whether every triangle came out with `det J > 0`.
pub(crate) fn minimize(problem: &dyn Objective, x: &mut [DVec2], max_iterations: usize) -> bool {
    minimize_from(problem, x, max_iterations, problem.min_det(x))
}

/// `minimize` with the first `eps` set from `d0` in place of the smallest determinant at the start
/// (a low quantile of them, where one triangle far out of shape would otherwise set `eps` so high that
/// the first minimization shrinks the whole map).
pub(crate) fn minimize_from(problem: &dyn Objective, x: &mut [DVec2], max_iterations: usize, d0: f64) -> bool {
    let mut eps = if d0 > 0.0 { 1e-9 } else { (1e-8 + 0.04 * d0 * d0).sqrt() };
    let mut iterations = 0;
    let mut e_before = problem.energy(x, eps, None);
    while iterations < max_iterations {
        // an outer step counts at least once: a line search that cannot move still lowers `eps`
        iterations += lbfgs(problem, x, eps, (max_iterations - iterations).min(200)).max(1);
        let e = problem.energy(x, eps, None);
        let dmin = problem.min_det(x);
        let sigma = (1.0 - e / e_before).max(0.1);
        let mu = (1.0 - sigma) * chi(dmin, eps);
        let settled = (e_before - e).abs() <= 1e-6 * e.abs();
        if dmin > 0.0 && settled {
            return true;
        }
        eps = if dmin < mu { 2.0 * (mu * (mu - dmin)).sqrt() } else { 1e-9 };
        e_before = problem.energy(x, eps, None);
    }
    problem.min_det(x) > 0.0
}

/// L-BFGS (memory 8, backtracking Armijo line search) on `problem` at `eps` from `x`, at most
/// `iterations` steps; returns the steps taken.
fn lbfgs(problem: &dyn Objective, x: &mut [DVec2], eps: f64, iterations: usize) -> usize {
    const MEMORY: usize = 8;
    let m = x.len();
    let dot = |a: &[DVec2], b: &[DVec2]| a.iter().zip(b).map(|(p, q)| p.dot(*q)).sum::<f64>();
    let mut g = vec![DVec2::ZERO; m];
    let mut e = problem.energy(x, eps, Some(&mut g));
    let g0 = dot(&g, &g).sqrt();
    let mut history: std::collections::VecDeque<(Vec<DVec2>, Vec<DVec2>, f64)> = std::collections::VecDeque::new();
    let mut trial = vec![DVec2::ZERO; m];
    let mut g_trial = vec![DVec2::ZERO; m];
    for step in 0..iterations {
        // two-loop recursion
        let mut q = g.clone();
        let mut alphas = Vec::with_capacity(history.len());
        for (s, y, rho) in history.iter().rev() {
            let a = rho * dot(s, &q);
            for (qi, yi) in q.iter_mut().zip(y) {
                *qi -= *yi * a;
            }
            alphas.push(a);
        }
        if let Some((s, y, _)) = history.back() {
            let gamma = dot(s, y) / dot(y, y).max(f64::MIN_POSITIVE);
            for qi in q.iter_mut() {
                *qi *= gamma;
            }
        } else {
            let scale = 1.0 / g0.max(f64::MIN_POSITIVE);
            for qi in q.iter_mut() {
                *qi *= scale;
            }
        }
        for ((s, y, rho), a) in history.iter().zip(alphas.iter().rev()) {
            let b = rho * dot(y, &q);
            for (qi, si) in q.iter_mut().zip(s) {
                *qi += *si * (a - b);
            }
        }
        let mut slope = -dot(&g, &q);
        if !(slope < 0.0) {
            // not a descent direction: restart along the gradient
            history.clear();
            let scale = 1.0 / dot(&g, &g).sqrt().max(f64::MIN_POSITIVE);
            q = g.iter().map(|&v| v * scale).collect();
            slope = -dot(&g, &q);
            if !(slope < 0.0) {
                return step;
            }
        }
        let mut alpha = 1.0;
        let accepted = loop {
            for k in 0..m {
                trial[k] = x[k] - q[k] * alpha;
            }
            let e_trial = problem.energy(&trial, eps, Some(&mut g_trial));
            if e_trial <= e + 1e-4 * alpha * slope {
                break Some(e_trial);
            }
            alpha *= 0.5;
            if alpha < 1e-12 {
                break None;
            }
        };
        let Some(e_new) = accepted else { return step };
        let s: Vec<DVec2> = (0..m).map(|k| trial[k] - x[k]).collect();
        let y: Vec<DVec2> = (0..m).map(|k| g_trial[k] - g[k]).collect();
        let sy = dot(&s, &y);
        x.copy_from_slice(&trial);
        g.copy_from_slice(&g_trial);
        let decrease = e - e_new;
        e = e_new;
        if sy > 1e-16 {
            if history.len() == MEMORY {
                history.pop_front();
            }
            history.push_back((s, y, 1.0 / sy));
        }
        if decrease <= 1e-12 * e.abs() || dot(&g, &g).sqrt() <= 1e-9 * g0 {
            return step + 1;
        }
    }
    iterations
}
