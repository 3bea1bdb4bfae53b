//! Built-in textures (a checker, stripes, a logo) as RGBA images and PNG bytes, and the resolution of
//! a job's `texture` reference: a built-in name, a `data:` URI, or a file.
//!
//! The checker and stripes tile (the export's sampler repeats), so a print that keeps its world size
//! on a bigger garment simply shows more repeats. The logo is a crisp, asymmetric motif (a bold "F"
//! beside a disc with a notch and a bar under both): any shear, stretch or mirror shows at once. It is
//! placed on the garment: centred at the source UV of the garment vertex nearest the first weight dab
//! of that garment (or at the UV chart's centre without one), its size the dab's diameter at the
//! source texel density, over a light fabric tone.

use base64::Engine;
use glam::{DVec2, DVec3};

use crate::error::{Error, Result};
use crate::job::WeightDab;
use crate::mesh::{Mesh, Texture};

/// Names of the built-in textures.
pub const BUILT_IN: [&str; 3] = ["checker", "stripes", "logo"];

/// The pixels a side of a built-in print has, in the export and in the app's preview (which asks the
/// solver for the same image: one renderer of the print, issue 19 and 23).
pub const BUILT_IN_SIZE: u32 = 512;

/// Checker squares per UV unit. 16, the density the app's preview had chosen (8 left two or three
/// blotches a side on a shirt shrunk onto a cow, too coarse to read stretch from, and one flat
/// square on a garment whose UVs fill a small part of the unit square); 32 pixels a square at
/// `BUILT_IN_SIZE`.
pub const CHECKER_CELLS: f64 = 16.0;

/// An RGBA8 image, rows top to bottom (glTF's v down).
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// #width x #height x 4
    pub rgba: Vec<u8>,
}

impl Image {
    fn from_fn(size: u32, mut colour: impl FnMut(f64, f64) -> [u8; 3]) -> Image {
        let mut rgba = Vec::with_capacity((size * size * 4) as usize);
        for y in 0..size {
            for x in 0..size {
                let (u, v) = ((x as f64 + 0.5) / size as f64, (y as f64 + 0.5) / size as f64);
                let [r, g, b] = colour(u, v);
                rgba.extend([r, g, b, 255]);
            }
        }
        Image { width: size, height: size, rgba }
    }

    /// The colour at UV `uv` (glTF convention), repeating, nearest texel.
    pub fn sample(&self, uv: DVec2) -> [u8; 3] {
        let x = ((uv.x.rem_euclid(1.0) * self.width as f64) as u32).min(self.width - 1);
        let y = ((uv.y.rem_euclid(1.0) * self.height as f64) as u32).min(self.height - 1);
        let i = 4 * (y * self.width + x) as usize;
        [self.rgba[i], self.rgba[i + 1], self.rgba[i + 2]]
    }

    /// PNG bytes.
    ///
    /// # Errors
    /// `Error::Internal` if the encoder fails.
    pub fn png(&self) -> Result<Vec<u8>> {
        let mut bytes = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut bytes, self.width, self.height);
            encoder.set_color(png::ColorType::Rgba);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header().map_err(|e| Error::internal(format!("PNG: {e}")))?;
            writer.write_image_data(&self.rgba).map_err(|e| Error::internal(format!("PNG: {e}")))?;
        }
        Ok(bytes)
    }
}

/// A `CHECKER_CELLS` x `CHECKER_CELLS` checker of dark blue and cream per UV unit, with a thin red
/// line at the left edge of the first column (so a mirrored or turned layout shows).
pub fn checker(size: u32) -> Image {
    Image::from_fn(size, |u, v| {
        let (i, j) = ((u * CHECKER_CELLS) as i32, (v * CHECKER_CELLS) as i32);
        if (u * CHECKER_CELLS).fract() < 0.06 && i == 0 {
            return [200, 40, 40];
        }
        if (i + j) % 2 == 0 {
            [30, 50, 110]
        } else {
            [235, 225, 200]
        }
    })
}

/// Diagonal-free vertical stripes: 10 per UV unit, alternating teal and white with a thin dark line.
pub fn stripes(size: u32) -> Image {
    Image::from_fn(size, |u, _| {
        let t = (u * 10.0).fract();
        if t < 0.06 {
            [20, 20, 20]
        } else if t < 0.5 {
            [0, 130, 130]
        } else {
            [245, 245, 240]
        }
    })
}

/// The logo motif in its own square `[0, 1]^2` (x right, y down): true where it is ink.
pub fn logo_ink(p: DVec2) -> bool {
    let inside = |x0: f64, y0: f64, x1: f64, y1: f64| p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1;
    // a bold "F" on the left
    let f = inside(0.08, 0.1, 0.2, 0.72) || inside(0.08, 0.1, 0.45, 0.22) || inside(0.08, 0.36, 0.36, 0.47);
    // a disc on the right with a square notch at its upper right
    let disc = (p - DVec2::new(0.7, 0.42)).length() < 0.2 && !inside(0.72, 0.2, 0.95, 0.4);
    // a bar under both, longer to the right
    let bar = inside(0.08, 0.8, 0.92, 0.88);
    f || disc || bar
}

/// A light fabric with the logo: centred at `center` (UV), `extent` UV units wide.
pub fn logo(size: u32, center: DVec2, extent: f64) -> Image {
    Image::from_fn(size, |u, v| {
        let local = (DVec2::new(u, v) - center) / extent.max(1e-9) + DVec2::splat(0.5);
        if (0.0..=1.0).contains(&local.x) && (0.0..=1.0).contains(&local.y) && logo_ink(local) {
            [200, 30, 40]
        } else {
            [232, 232, 236]
        }
    })
}

/// Where the logo goes on `garment`: `(centre, extent)` in source UVs, from the first dab (source
/// garment coordinates) or the chart's centre.
pub fn logo_placement(garment: &Mesh, dab: Option<&WeightDab>) -> (DVec2, f64) {
    let (lo, hi) = garment.uvs.iter().fold((DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let Some(dab) = dab else {
        return ((lo + hi) * 0.5, 0.2 * (hi - lo).max_element());
    };
    let center = DVec3::from_array(dab.center);
    let nearest = garment.uv_vertex.iter().enumerate().min_by(|a, b| {
        let (da, db) = (garment.positions[*a.1 as usize].distance(center), garment.positions[*b.1 as usize].distance(center));
        da.total_cmp(&db)
    });
    // source texel density: UV length per world length, over the whole garment
    let (mut uv_length, mut length) = (0.0, 0.0);
    for (tri, wedges) in garment.triangles.iter().zip(&garment.triangle_uvs) {
        for k in 0..3 {
            uv_length += (garment.uvs[wedges[(k + 1) % 3] as usize] - garment.uvs[wedges[k] as usize]).length();
            length += (garment.positions[tri[(k + 1) % 3] as usize] - garment.positions[tri[k] as usize]).length();
        }
    }
    let density = if length > 0.0 { uv_length / length } else { 1.0 };
    match nearest {
        Some((w, _)) => (garment.uvs[w], 2.0 * dab.radius * density),
        None => ((lo + hi) * 0.5, 0.2),
    }
}

/// The built-in texture `name` for `garment` (see the top of the file), or `None` for another name.
pub fn built_in(name: &str, garment: &Mesh, dab: Option<&WeightDab>, size: u32) -> Option<Image> {
    match name {
        "checker" => Some(checker(size)),
        "stripes" => Some(stripes(size)),
        "logo" => {
            let (center, extent) = logo_placement(garment, dab);
            Some(logo(size, center, extent))
        }
        _ => None,
    }
}

/// Resolves a job's `texture` reference for `garment`: a built-in name, a `data:image/...;base64,`
/// URI, or a file fetched by `fetch(uri)`. `dab` places the logo.
///
/// # Errors
/// `Error::Input` naming the reference: a file that is missing, a data URI that is not base64, or
/// bytes that are neither PNG nor JPEG.
pub fn garment_texture(reference: &str, garment: &Mesh, dab: Option<&WeightDab>, fetch: &dyn Fn(&str) -> Option<Vec<u8>>) -> Result<Texture> {
    if let Some(image) = built_in(reference, garment, dab, BUILT_IN_SIZE) {
        return Ok(Texture { bytes: image.png()?, mime_type: "image/png".into() });
    }
    let bytes = if let Some(rest) = reference.strip_prefix("data:") {
        let (_, data) =
            rest.split_once(";base64,").ok_or_else(|| Error::input(format!("{}: the texture data URI is not base64 (expected data:image/png;base64,...)", garment.name)))?;
        base64::engine::general_purpose::STANDARD.decode(data.trim()).map_err(|e| Error::input(format!("{}: the texture data URI does not decode: {e}", garment.name)))?
    } else {
        fetch(reference)
            .ok_or_else(|| Error::input(format!("{}: the texture '{reference}' is neither a built-in ({}) nor a file that could be read", garment.name, BUILT_IN.join(", "))))?
    };
    Texture::sniff(bytes).ok_or_else(|| Error::input(format!("{}: the texture '{}' is not a PNG or JPEG image", garment.name, short(reference))))
}

fn short(reference: &str) -> String {
    if reference.len() > 40 {
        format!("{}...", &reference[..reference.char_indices().nth(40).map_or(reference.len(), |(i, _)| i)])
    } else {
        reference.to_owned()
    }
}
