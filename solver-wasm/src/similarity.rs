//! The similarity transform (uniform scale, rotation, translation) that best maps one point set onto
//! another in least squares (Umeyama 1991), used to bring the source body into the target's frame
//! and units before the non-rigid correspondence.

use glam::{DMat3, DVec3};

use crate::error::{Error, Result};

/// `p -> scale * rotation * p + translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Similarity {
    pub scale: f64,
    pub rotation: DMat3,
    pub translation: DVec3,
}

impl Similarity {
    pub const IDENTITY: Similarity = Similarity { scale: 1.0, rotation: DMat3::IDENTITY, translation: DVec3::ZERO };

    /// Applies the transform to a point.
    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.scale * (self.rotation * p) + self.translation
    }

    /// The linear part `scale * rotation`.
    pub fn linear(&self) -> DMat3 {
        self.rotation * self.scale
    }
}

/// The similarity minimising `sum_k |s R from_k + t - to_k|^2` (a proper rotation, no reflection).
///
/// # Errors
/// `Error::Input` when there are fewer than 3 pairs, the lengths differ, or the `from` points are
/// all at one place or on one line (the rotation is then undetermined).
pub fn fit_similarity(from: &[DVec3], to: &[DVec3]) -> Result<Similarity> {
    if from.len() != to.len() || from.len() < 3 {
        return Err(Error::input(format!("alignment needs at least 3 point pairs, got {}", from.len().min(to.len()))));
    }
    let n = from.len() as f64;
    let mean_from = from.iter().sum::<DVec3>() / n;
    let mean_to = to.iter().sum::<DVec3>() / n;
    let variance_from: f64 = from.iter().map(|p| (*p - mean_from).length_squared()).sum::<f64>() / n;
    let mut covariance = nalgebra::Matrix3::<f64>::zeros();
    for (p, q) in from.iter().zip(to) {
        let (a, b) = (*p - mean_from, *q - mean_to);
        covariance += nalgebra::Vector3::new(b.x, b.y, b.z) * nalgebra::Vector3::new(a.x, a.y, a.z).transpose();
    }
    covariance /= n;
    let svd = covariance.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(Error::internal("alignment: SVD failed"));
    };
    let sigma = svd.singular_values;
    let largest = sigma.max();
    if !(variance_from > 0.0) || !(largest > 0.0) || sigma.iter().filter(|&&s| s > 1e-9 * largest).count() < 2 {
        return Err(Error::input("the markers on the source lie at one place or on one line; spread them over the body"));
    }
    let mut d = nalgebra::Matrix3::<f64>::identity();
    if (u * v_t).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = u * d * v_t;
    let scale = (sigma[0] * d[(0, 0)] + sigma[1] * d[(1, 1)] + sigma[2] * d[(2, 2)]) / variance_from;
    let rotation = DMat3::from_cols(DVec3::new(r[(0, 0)], r[(1, 0)], r[(2, 0)]), DVec3::new(r[(0, 1)], r[(1, 1)], r[(2, 1)]), DVec3::new(r[(0, 2)], r[(1, 2)], r[(2, 2)]));
    let translation = mean_to - scale * (rotation * mean_from);
    Ok(Similarity { scale, rotation, translation })
}
