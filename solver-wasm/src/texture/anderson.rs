//! Anderson acceleration of the local-global map (Peng et al. 2018, window `ANDERSON_WINDOW`).

use glam::DVec2;

/// Anderson acceleration (type II, Walker and Ni 2011) of a fixed-point map `u -> G(u)` on vectors
/// of `len` reals, over the last `window` iterates: from the residuals `f = G(u) - u` it combines
/// the last map values so that the combined residual is least in the least-squares sense.
#[derive(Debug, Clone)]
pub(super) struct Anderson {
    window: usize,
    /// The previous iterate's `G(u)` and residual, flattened (x then y).
    last: Option<(Vec<f64>, Vec<f64>)>,
    /// Differences of consecutive map values and residuals, oldest first.
    d_g: Vec<Vec<f64>>,
    d_f: Vec<Vec<f64>>,
    len: usize,
}

impl Anderson {
    pub(super) fn new(window: usize, len: usize) -> Self {
        Self { window, last: None, d_g: Vec::new(), d_f: Vec::new(), len }
    }

    /// Records `u` and `G(u)`; returns the accelerated next iterate once there is a difference to
    /// combine (`None` on the first call, or when the least squares are degenerate).
    pub(super) fn extrapolate(&mut self, u: &[DVec2], g: &[DVec2]) -> Option<Vec<DVec2>> {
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
pub(super) fn solve_dense(a: &mut [f64], b: &mut [f64], m: usize) -> Option<Vec<f64>> {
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
