//! The per-vertex scale field `s` on the source body, spread from the loop ratios (paper eq. 1).
//!
//! Each loop pair gives a ratio `r = L_target / L_source`, put on the vertices of the faces the
//! source loop crosses with weights `w_v` (the path length inside each face, shared among its corners
//! by where the path crosses), and spread over the body.
//!
//! Design note (measured on makehuman_base, three torso loops with ratios 1.5 / 0.8 / 1.2, see the
//! test `paper_energy_overshoots_and_harmonic_stays_in_range`): the paper's eq. 1,
//! `sum_i (s_i - mean_{j in N(i)} s_j)^2` over *all* vertices, is a squared-Laplacian energy whose
//! minimiser extrapolates linearly past the last loop: on the arms, legs and head it leaves the range
//! of the ratios (the test prints how far). We keep eq. 1's own condition, "each vertex is the mean
//! of its neighbours", but impose it exactly on the vertices no loop constrains instead of in least
//! squares over every vertex: that is the discrete harmonic function of the uniform graph Laplacian,
//! the minimiser of `s^T (-L) s + mu sum_v w_v (s_v - r_v)^2 + delta |s - s_default|^2`. Its matrix
//! `-L + mu W + delta I` is an M-matrix whose rows sum to the diagonal of `mu W + delta I`, so every
//! `s_v` is a convex combination of the ratios and the default: the field cannot leave
//! `[min r, max r]` (a discrete maximum principle), and it is smooth (harmonic) away from the loops.
//! The paper's energy stays available as `ScaleEnergy::Paper` for comparison.
//!
//! Defaults: `delta` is tiny (1e-6 of the mean vertex degree), so a body part or a whole component
//! that no loop reaches takes `s_default` (the caller passes the median ratio, or the ratio of the
//! bounding-box diagonals when there are no loops at all) and the field is never undefined.
//!
//! Precompute once, solve many: the matrix pattern is that of `L` whatever the loops are (they touch
//! only the diagonal), so `ScaleFieldSolver` analyses the sparse Cholesky once per body and a changed
//! loop costs one numeric refactorization and one solve.

use nalgebra_sparse::CsrMatrix;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::laplacian::{umbrella_operator, uniform_laplacian};
use crate::pcg::SpdSolver;
use crate::preconditioner::PreconditionerKind;
use crate::solve_context::SolveContext;
use crate::sparse::{add_diagonal, normal_matrix};

/// Which energy spreads the ratios.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ScaleEnergy {
    /// Exact mean-of-neighbours condition off the loops (harmonic): stays within the ratios' range.
    #[default]
    Harmonic,
    /// Paper eq. 1, the squared umbrella operator over every vertex: may overshoot.
    Paper,
}

/// One loop's pull on the field: a ratio and the weights of the vertices it reaches.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopConstraint {
    pub ratio: f64,
    /// `(vertex, weight > 0)` pairs; a vertex may appear more than once (weights add).
    pub vertex_weights: Vec<(u32, f64)>,
}

/// The solved field.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScaleField {
    /// #V scale per body vertex.
    pub values: Vec<f64>,
    pub min: f64,
    pub max: f64,
    pub mean: f64,
    pub iterations: usize,
    pub relative_residual: f64,
}

/// Constraint stiffness relative to the mean vertex degree: the field at a fully weighted loop vertex
/// is within ~1e-3 of the ratio.
const CONSTRAINT_STIFFNESS: f64 = 1e3;
/// Pull toward the default, relative to the mean vertex degree.
const DEFAULT_PULL: f64 = 1e-6;

/// The per-body part of the scale solve, prepared once.
pub struct ScaleFieldSolver {
    energy: ScaleEnergy,
    /// The energy's matrix without loops: `-L` or the squared umbrella operator.
    base: CsrMatrix<f64>,
    mean_degree: f64,
    /// #V index into `base.values()` of each diagonal entry (`base` stores every diagonal).
    diagonal_slots: Vec<usize>,
    solver: SpdSolver,
}

impl ScaleFieldSolver {
    /// Prepares the field's matrix for a body of `vertex_count` vertices and `triangles`.
    ///
    /// # Errors
    /// `Error::Input` for an index out of range or an empty body.
    pub fn new(vertex_count: usize, triangles: &[[u32; 3]], energy: ScaleEnergy) -> Result<Self> {
        if vertex_count == 0 || triangles.is_empty() {
            return Err(Error::input("scale field: the body has no triangles"));
        }
        let laplacian = uniform_laplacian(vertex_count, triangles)?;
        let mean_degree = -(0..vertex_count).map(|i| diagonal_entry(&laplacian, i)).sum::<f64>() / vertex_count as f64;
        let base = match energy {
            ScaleEnergy::Harmonic => {
                let mut negated = laplacian;
                negated.values_mut().iter_mut().for_each(|v| *v = -*v);
                negated
            }
            ScaleEnergy::Paper => normal_matrix(&umbrella_operator(vertex_count, triangles)?, None)?,
        };
        // Store every diagonal entry once, so a solve only rewrites values in a fixed pattern.
        let base = add_diagonal(&base, &vec![0.0; vertex_count])?;
        let diagonal_slots = (0..vertex_count)
            .map(|i| {
                let (start, row) = (base.row_offsets()[i], base.row(i));
                row.col_indices().iter().position(|&j| j == i).map(|k| start + k)
            })
            .collect::<Option<Vec<usize>>>()
            .ok_or_else(|| Error::internal("scale field: a diagonal entry is missing"))?;
        let mut first = base.clone();
        for &slot in &diagonal_slots {
            first.values_mut()[slot] += DEFAULT_PULL * mean_degree.max(1.0);
        }
        let solver = SpdSolver::new(first, PreconditionerKind::Cholesky)?.named("scale field");
        Ok(Self { energy, base, mean_degree: mean_degree.max(1.0), diagonal_slots, solver })
    }

    /// Solves through `context`'s route (the GPU, where the job's backend chose it).
    pub fn routed(mut self, context: &SolveContext) -> Self {
        self.solver = context.adopt(self.solver);
        self
    }

    /// The energy this solver uses.
    pub fn energy(&self) -> ScaleEnergy {
        self.energy
    }

    /// Solves the field for `loops`; vertices no loop reaches tend to `default_ratio`.
    ///
    /// # Errors
    /// `Error::Input` for a non-finite or non-positive ratio or weight, or a vertex out of range;
    /// solver errors as `SpdSolver::solve`.
    pub fn solve(&mut self, loops: &[LoopConstraint], default_ratio: f64) -> Result<ScaleField> {
        let n = self.solver.size();
        if !(default_ratio.is_finite() && default_ratio > 0.0) {
            return Err(Error::input(format!("scale field: the default ratio {default_ratio} must be a positive number")));
        }
        let mut weight = vec![0.0; n];
        let mut weighted_ratio = vec![0.0; n];
        for (k, constraint) in loops.iter().enumerate() {
            if !(constraint.ratio.is_finite() && constraint.ratio > 0.0) {
                return Err(Error::input(format!("scale field: loop {k} has ratio {}, which must be a positive number", constraint.ratio)));
            }
            for &(v, w) in &constraint.vertex_weights {
                if v as usize >= n {
                    return Err(Error::input(format!("scale field: loop {k} refers to vertex {v}, but the body has {n}")));
                }
                if !(w.is_finite() && w >= 0.0) {
                    return Err(Error::input(format!("scale field: loop {k} gives vertex {v} the weight {w}")));
                }
                weight[v as usize] += w;
                weighted_ratio[v as usize] += w * constraint.ratio;
            }
        }
        // Normalise so the strongest-pulled vertex has weight 1, whatever the loops' lengths.
        let strongest = weight.iter().cloned().fold(0.0, f64::max);
        let scale = if strongest > 0.0 { CONSTRAINT_STIFFNESS * self.mean_degree / strongest } else { 0.0 };
        let pull = DEFAULT_PULL * self.mean_degree;
        let diagonal: Vec<f64> = weight.iter().map(|w| scale * w + pull).collect();
        let rhs: Vec<f64> = (0..n).map(|v| scale * weighted_ratio[v] + pull * default_ratio).collect();
        let mut matrix = self.base.clone();
        for (&slot, d) in self.diagonal_slots.iter().zip(&diagonal) {
            matrix.values_mut()[slot] += d;
        }
        self.solver.refactor(matrix)?;
        let warm = vec![default_ratio; n];
        let solution = self.solver.solve(&rhs, Some(&warm))?;
        let values = solution.x;
        if let Some(v) = values.iter().position(|s| !s.is_finite()) {
            return Err(Error::NonFinite { what: format!("scale field, vertex {v}") });
        }
        let (min, max) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &s| (lo.min(s), hi.max(s)));
        let mean = values.iter().sum::<f64>() / n as f64;
        Ok(ScaleField { values, min, max, mean, iterations: solution.iterations, relative_residual: solution.relative_residual })
    }
}

fn diagonal_entry(matrix: &CsrMatrix<f64>, i: usize) -> f64 {
    let row = matrix.row(i);
    row.col_indices().iter().position(|&j| j == i).map(|k| row.values()[k]).unwrap_or(0.0)
}

/// The default ratio: the median of the loop ratios, or `fallback` (the ratio of the bodies'
/// bounding-box diagonals) when there are none.
pub fn default_ratio(ratios: &[f64], fallback: f64) -> f64 {
    let mut sorted: Vec<f64> = ratios.iter().copied().filter(|r| r.is_finite() && *r > 0.0).collect();
    if sorted.is_empty() {
        return fallback;
    }
    sorted.sort_by(f64::total_cmp);
    let mid = sorted.len() / 2;
    if sorted.len() % 2 == 1 {
        sorted[mid]
    } else {
        0.5 * (sorted[mid - 1] + sorted[mid])
    }
}

impl LoopConstraint {
    /// The constraint of a measured source loop with `ratio`: each crossed face gives its corners the
    /// length of path inside it, shared by where the path crosses (`CrossedFace::weights`).
    pub fn from_crossings(triangles: &[[u32; 3]], crossed: &[crate::geodesic::CrossedFace], ratio: f64) -> LoopConstraint {
        let mut vertex_weights = Vec::with_capacity(3 * crossed.len());
        for c in crossed {
            let Some(tri) = triangles.get(c.face as usize) else { continue };
            for k in 0..3 {
                let w = c.length * c.weights[k];
                if w > 0.0 {
                    vertex_weights.push((tri[k], w));
                }
            }
        }
        LoopConstraint { ratio, vertex_weights }
    }
}
