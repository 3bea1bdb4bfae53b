//! Brushed dabs -> vertex weights -> half-edge weights.

use glam::DVec3;

use super::WeightDab;
use crate::error::{Error, Result};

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

/// The eq. 4 weight of a half-edge between vertices of weights `a` and `b`: `min(a, b) sqrt(a b)`
/// (`w^2` inside a region brushed to `w`, `sqrt(w)` on an edge leaving it, 1 elsewhere).
pub fn edge_weight(a: f64, b: f64) -> f64 {
    a.min(b) * (a * b).sqrt()
}
