//! The texture figures of SPEC section 5 for a garment's UVs on its transferred positions.
//!
//! Per triangle, `A` maps the triangle's UV edges to its 3D edges in the triangle's own 2D frame;
//! `J = A_out A_src^-1` is how the print seen on the source garment is drawn on the result.
//! - `texture_anisotropy`: `sigma_max / sigma_min` of `J`, mean weighted by the output 3D area, over
//!   the garment and over the weighted region alone (triangles whose three vertices carry a brushed
//!   weight; `None` when nothing is brushed). 1 = the print looks exactly as on the source.
//! - `texture_scale_spread`: area-weighted standard deviation of `log(sqrt(sigma_max sigma_min))`.
//! - `uv_flips`: triangles whose UV orientation differs from the source's.
//! - `seam_density_mismatch` (ours): over 3D edges cut by a UV seam, the largest `|log(l_1 / l_2)|`
//!   of the two sides' UV lengths: 0 = both sides of every seam have the same texel density.
//! - `seam_density_change` (ours): the same over the two sides' UV length changes from the source,
//!   `|log((l_1 / s_1) / (l_2 / s_2))|`: 0 = the solve changed both sides' texel density alike (the
//!   seam shows no more than on the source); `seam_density_change_mean` its mean over the seams.
//!
//! Triangles degenerate in UV or in 3D (source or result) have no `J` and are left out of the
//! means, and counted in `degenerate`.

use std::collections::HashMap;

use glam::{DMat2, DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::texture::{frame_edges, uv_edges};

/// Texture figures of one garment (SPEC section 5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TextureFigures {
    pub texture_anisotropy: f64,
    /// Over the weighted region only; `None` without brushed weights.
    pub texture_anisotropy_weighted: Option<f64>,
    pub texture_scale_spread: f64,
    pub uv_flips: usize,
    pub seam_density_mismatch: f64,
    pub seam_density_change: f64,
    pub seam_density_change_mean: f64,
    /// Triangles left out of the means (zero area in UV or 3D).
    pub degenerate: usize,
}

/// A garment's geometry for `texture_figures`.
#[derive(Debug, Clone, Copy)]
pub struct TextureInput<'a> {
    /// #V source garment positions.
    pub source_positions: &'a [DVec3],
    /// #W source UV wedges.
    pub source_uvs: &'a [DVec2],
    /// #V transferred positions.
    pub positions: &'a [DVec3],
    /// #W UV wedges on the transferred garment (the source's, for the "before" figures).
    pub uvs: &'a [DVec2],
    /// #F vertex triangles.
    pub triangles: &'a [[u32; 3]],
    /// #F wedge triangles.
    pub triangle_uvs: &'a [[u32; 3]],
    /// #F triangles of the weighted region, if any is brushed.
    pub weighted: Option<&'a [bool]>,
}

/// The singular values `(max, min)` of a 2x2 matrix.
pub fn singular_values(m: DMat2) -> (f64, f64) {
    let (a, b, c, d) = (m.x_axis.x, m.y_axis.x, m.x_axis.y, m.y_axis.y);
    let e = 0.5 * (a + d);
    let f = 0.5 * (a - d);
    let g = 0.5 * (c + b);
    let h = 0.5 * (c - b);
    let q = (e * e + h * h).sqrt();
    let r = (f * f + g * g).sqrt();
    (q + r, (q - r).abs())
}

/// The figures of `input`.
///
/// # Errors
/// `Error::Input` when the sizes disagree; `Error::NonFinite` when a figure comes out non-finite.
pub fn texture_figures(input: &TextureInput) -> Result<TextureFigures> {
    let faces = input.triangles.len();
    if input.triangle_uvs.len() != faces
        || input.uvs.len() != input.source_uvs.len()
        || input.positions.len() != input.source_positions.len()
        || input.weighted.is_some_and(|w| w.len() != faces)
    {
        return Err(Error::input(format!(
            "texture figures: {faces} triangles, {} UV triangles, {} / {} UVs, {} / {} positions",
            input.triangle_uvs.len(),
            input.uvs.len(),
            input.source_uvs.len(),
            input.positions.len(),
            input.source_positions.len()
        )));
    }
    let (mut anisotropy, mut area_sum) = (0.0, 0.0);
    let (mut weighted_anisotropy, mut weighted_area) = (0.0, 0.0);
    let mut log_scales: Vec<(f64, f64)> = Vec::with_capacity(faces);
    let (mut uv_flips, mut degenerate) = (0, 0);
    for f in 0..faces {
        let wedges = &input.triangle_uvs[f];
        let corners = |p: &[DVec3]| input.triangles[f].map(|v| p[v as usize]);
        let (uv_src, uv_out) = (uv_edges(input.source_uvs, wedges), uv_edges(input.uvs, wedges));
        let (p_src, p_out) = (frame_edges(corners(input.source_positions)), frame_edges(corners(input.positions)));
        let (det_src, det_out) = (uv_src.determinant(), uv_out.determinant());
        if det_src != 0.0 && det_out.signum() != det_src.signum() {
            uv_flips += 1;
        }
        let area = 0.5 * p_out.determinant();
        if det_src == 0.0 || det_out == 0.0 || p_src.determinant() <= 0.0 || area <= 0.0 {
            degenerate += 1;
            continue;
        }
        let j = p_out * uv_out.inverse() * uv_src * p_src.inverse();
        let (high, low) = singular_values(j);
        if !(low > 0.0) {
            degenerate += 1;
            continue;
        }
        let ratio = high / low;
        anisotropy += area * ratio;
        area_sum += area;
        if input.weighted.is_some_and(|w| w[f]) {
            weighted_anisotropy += area * ratio;
            weighted_area += area;
        }
        log_scales.push((area, 0.5 * (high * low).ln()));
    }
    let texture_anisotropy = if area_sum > 0.0 { anisotropy / area_sum } else { 1.0 };
    let texture_anisotropy_weighted = input.weighted.map(|_| if weighted_area > 0.0 { weighted_anisotropy / weighted_area } else { 1.0 });
    let mean = log_scales.iter().map(|(a, s)| a * s).sum::<f64>() / area_sum.max(f64::MIN_POSITIVE);
    let variance = log_scales.iter().map(|(a, s)| a * (s - mean).powi(2)).sum::<f64>() / area_sum.max(f64::MIN_POSITIVE);
    let texture_scale_spread = variance.sqrt();
    let seam_density_mismatch = seam_mismatch(input.uvs, input.triangles, input.triangle_uvs);
    let (seam_density_change, seam_density_change_mean) = seam_change(input.source_uvs, input.uvs, input.triangles, input.triangle_uvs);
    let figures = TextureFigures {
        texture_anisotropy,
        texture_anisotropy_weighted,
        texture_scale_spread,
        uv_flips,
        seam_density_mismatch,
        seam_density_change,
        seam_density_change_mean,
        degenerate,
    };
    let values = [texture_anisotropy, texture_scale_spread, seam_density_mismatch, seam_density_change, seam_density_change_mean, texture_anisotropy_weighted.unwrap_or(1.0)];
    if values.iter().any(|v| !v.is_finite()) {
        return Err(Error::NonFinite { what: format!("texture figures: {figures:?}") });
    }
    Ok(figures)
}

/// Largest `|log(l_1 / l_2)|` over 3D edges whose sides lie on different UV edges.
pub fn seam_mismatch(uvs: &[DVec2], triangles: &[[u32; 3]], triangle_uvs: &[[u32; 3]]) -> f64 {
    let mut sides: HashMap<[u32; 2], Vec<(u32, u32)>> = HashMap::new();
    for (tri, wedges) in triangles.iter().zip(triangle_uvs) {
        for k in 0..3 {
            let (i, j) = (tri[k], tri[(k + 1) % 3]);
            let (a, b) = (wedges[k], wedges[(k + 1) % 3]);
            let key = [i.min(j), i.max(j)];
            let side = if i < j { (a, b) } else { (b, a) };
            let list = sides.entry(key).or_default();
            if !list.contains(&side) {
                list.push(side);
            }
        }
    }
    let mut worst: f64 = 0.0;
    for list in sides.values().filter(|l| l.len() == 2) {
        let length = |(a, b): (u32, u32)| (uvs[b as usize] - uvs[a as usize]).length();
        let (l1, l2) = (length(list[0]), length(list[1]));
        if l1 > 0.0 && l2 > 0.0 {
            worst = worst.max((l1 / l2).ln().abs());
        }
    }
    worst
}

/// Largest and mean `|log((l_1 / s_1) / (l_2 / s_2))|` over the UV seams (`texture::seam_half_edges`),
/// `l` the UV lengths of the two sides in `uvs`, `s` in `source_uvs`; zeros without seams.
pub fn seam_change(source_uvs: &[DVec2], uvs: &[DVec2], triangles: &[[u32; 3]], triangle_uvs: &[[u32; 3]]) -> (f64, f64) {
    let length = |u: &[DVec2], h: usize| {
        let w = &triangle_uvs[h / 3];
        u[w[(h % 3 + 1) % 3] as usize].distance(u[w[h % 3] as usize])
    };
    let changes: Vec<f64> = crate::texture::seam_half_edges(triangles, triangle_uvs)
        .iter()
        .filter_map(|&[h1, h2]| {
            let (l1, l2, s1, s2) = (length(uvs, h1), length(uvs, h2), length(source_uvs, h1), length(source_uvs, h2));
            (l1 > 0.0 && l2 > 0.0 && s1 > 0.0 && s2 > 0.0).then(|| ((l1 / s1) / (l2 / s2)).ln().abs())
        })
        .collect();
    let worst = changes.iter().copied().fold(0.0, f64::max);
    (worst, changes.iter().sum::<f64>() / changes.len().max(1) as f64)
}
