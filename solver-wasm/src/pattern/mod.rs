//! Sewing pattern: the transferred garment cut into flat panels that sew back into it (issue 22).
//!
//! - **Panels** are the garment's UV charts (the shipped garments' charts are their panels: the shirt's
//!   front, back and sleeves, the trousers' legs): triangles joined across an edge whose two sides share
//!   both UV wedges. A garment without UVs has no seams to cut along and is refused with that reason.
//! - **Flattening**, per panel, in true scale: the chart's own UVs scaled to the panel's 3D area as the
//!   start, then local/global ARAP iterations (Liu et al. 2008, "A Local/Global Approach to Mesh
//!   Parameterization": per triangle the rotation nearest its current shape, then one sparse solve of
//!   the cotangent Laplacian, by PCG) against the fitted garment's own triangles, so lengths and areas
//!   are those of the garment as it sits on the target.
//! - **Darts, then cuts, to the bounds** (issue 22's: area |log(s1 s2)| mean <= 0.02, edge length
//!   error p95 <= 3%). While a flattened panel is past them, a dart (`dart.rs`): its point is the inner
//!   vertex of most gathered curvature (the angle defect summed over the vertex and its ring: a
//!   crumpled garment's defects alternate in sign, their ring sum is what a dart can take), its legs
//!   the shortest inner edge path from there to the rim, cut open and flattened again from where the
//!   panel was. A dart is kept only if it lowers the panel's excess over the bounds to 0.9 of what it
//!   was, turns nothing over and its legs do not cross (negative curvature would make them overlap).
//!   The 3 points of most curvature are tried per dart; at most 3 darts a panel. A panel still past
//!   the bounds is cut in two across its longest extent (the plane through the median of its
//!   triangles' centres) and each half gets the same, down to two triangles (which flatten exactly),
//!   so every panel ends within the bounds. Halving cuts more than the bounds need (often one half
//!   was fine), so then neighbouring panels of one chart are joined again, smallest pairs first,
//!   wherever the joined panel (with its own darts) is within the bounds, until none joins.
//! - **The user's seams** (`user_seams.rs`, the job's `garments[i].seams`): garment edge paths cut
//!   like chart boundaries before the panels are formed: no chart, halving piece or join crosses
//!   them, and a panel's vertices on one are parted into the fans it divides, so a seam across a
//!   panel makes two panels and one that ends inside a panel is a slit (its banks sewn as a seam).
//! - **Seams** (`seams.rs`) are the 3D edges whose two triangles lie in different panels (or on both
//!   sides of a chart's own cut, or a dart's two legs), in chains of edges that meet end to end between the same
//!   two panels, ended at a dart's point and at a dart's mouth on the other side. Each chain gets a
//!   letter, `A` on one side and `A'` on the other, with a notch at its middle on both; its two
//!   flattened lengths are reported, and their difference is ease. A dart's legs are such a pair: the
//!   same garment edges, flattened apart, so their difference is ease too (not equal by construction).
//! - **The sheet** (`layout.rs`): every panel turned so its longest extent (its grain line) runs down
//!   the sheet, outlined at the sewing line and at the cutting line (a seam allowance outside it),
//!   skyline-packed without overlap (turned by 90 degrees where that packs lower, the grain line with
//!   it), with a 10 cm calibration square. Darts drawn with their fold line (dash-dot, mouth to
//!   point), a cross at the point and a notch at each leg's end. Written as SVG in millimetres and a
//!   tiled PDF (`sheet.rs`).
//!
//! Measured (20 Dec 2026; `tests/it/pattern.rs`; panels, darts, worst area / edge p95 figure):
//!
//! | case | charts as cut | darts only (up to 8 a panel) | darts and halving | darts, halving, joining (default) |
//! |---|---|---|---|---|
//! | cylinder r 0.4 | 1, 0.000 / 0.000 | - | - | 1, no dart |
//! | cap of a sphere r 1.2 | 1, 0.033 / 0.049 | 1, 1 dart | - | 1, 1 dart, 0.017 / 0.029 |
//! | saddle z = (u^2 - v^2) / 2 | 1, 0.052 / 0.068 | no dart kept | - | 2, no dart, 0.016 / 0.023 |
//! | shirt on the cow (1 m a unit) | 4, 0.161 / 0.267 | 4, 8 darts, 0.162 / 0.260 | 130, 18 darts | 37, 34 darts, 0.019 / 0.030 |
//! | shirt on the fox (0.01 m a unit) | 4, 0.060 / 0.187 | - | 83, 17 darts | 20, 23 darts, 0.017 / 0.029 |
//!
//! Halving without darts: 183 panels on the cow. The dart point by the flattening's own stress (the
//! vertex whose triangles change area most) in place of the curvature: 131 panels and 16 darts on the
//! cow before joining, no better. A dart's gain of 0.98 in place of 0.9: 128-131 panels, more darts.
//! On the quadrupeds the fitted shirt is crumpled (its curvature changes sign from ring to ring),
//! which few darts cannot take: the cuts do much of the work; the charts as they are (`max_darts` 0,
//! `cut_to_bounds` false) stay one option away. The seams' lengths are the garment's within 6.8%
//! (cow) and 9.3% (fox) at worst (the rims are where a flattening's error gathers; 84 of the cow's
//! 140 seams within 0.5%, the rest reported as ease, largest 6.3% on the cow, 9.7% on the fox).
//! Packing, cow / fox: rows 11.0 m^2 on 240 A4 pages / 2.8 m^2 on 63; skyline 9.5 m^2 on 210 /
//! 2.1 m^2 on 55. The test suite's seven pattern tests take 50 s on the 2 shared cores.
//!
//! Lengths are in metres: the job's `options.units` (metres per model unit) converts the garment's.

use std::collections::HashMap;

use glam::{DMat2, DVec2, DVec3};
use nalgebra_sparse::{CooMatrix, CsrMatrix};

use crate::error::{Error, Result};
use crate::mesh::Mesh;
use crate::pcg::{PcgOptions, SpdSolver};
use crate::preconditioner::PreconditionerKind;

mod dart;
mod layout;
mod seams;
mod sheet;
pub mod user_seams;
pub use dart::Dart;
use layout::lay_out;
pub use layout::Packing;
use seams::seams;
pub use sheet::{marks, pdf, svg, Mark, Paper};
use user_seams::{corner_sides, is_cut, Cuts};

/// What the pattern is made with.
#[derive(Debug, Clone, PartialEq)]
pub struct PatternOptions {
    /// Metres per model unit (0.01 for a model in centimetres).
    pub metres_per_unit: f64,
    /// Seam allowance, metres. Default 0.01.
    pub seam_allowance: f64,
    /// ARAP iterations per panel. Default 30.
    pub iterations: usize,
    /// Gap between panels on the sheet, metres. Default 0.02.
    pub gap: f64,
    /// The bounds every panel is brought within (issue 22's, for a panel that sews into its garment):
    /// area-weighted mean |log(s1 s2)| (area within about 2%) and the 95th percentile of the edges'
    /// length error. Defaults 0.02 and 0.03.
    pub max_area_error: f64,
    pub max_edge_error: f64,
    /// Darts a panel may get before it is split instead. Default 3.
    pub max_darts: usize,
    /// A panel still past the bounds after its darts is cut in two across its longest extent, and its
    /// halves again, until each is within them or smaller than `min_panel_triangles`. Default true.
    /// Where false, at most `max_cut_depth` times (the way the pattern was cut before darts).
    pub cut_to_bounds: bool,
    /// A panel of fewer triangles than this is not cut further. Default 2 (two triangles flatten
    /// exactly: every panel ends within the bounds).
    pub min_panel_triangles: usize,
    /// With `cut_to_bounds` false, how many times a chart may be cut in two. Default 0.
    pub max_cut_depth: usize,
    /// How the panels are laid out on the sheet. Default `Packing::Skyline`.
    pub packing: Packing,
    /// Seams the user marked: garment vertex paths (`user_seams::seam_paths`), cut like the chart
    /// boundaries before the panels are formed. Default none.
    pub seams: Vec<Vec<u32>>,
}

impl PatternOptions {
    pub fn new(metres_per_unit: f64) -> Self {
        Self {
            metres_per_unit,
            seam_allowance: 0.01,
            iterations: 30,
            gap: 0.02,
            max_area_error: 0.02,
            max_edge_error: 0.03,
            max_darts: 3,
            cut_to_bounds: true,
            min_panel_triangles: 2,
            max_cut_depth: 0,
            packing: Packing::Skyline,
            seams: Vec::new(),
        }
    }
}

/// One flat panel.
#[derive(Debug, Clone)]
pub struct Panel {
    pub name: String,
    /// The garment's triangles in the panel.
    pub faces: Vec<u32>,
    /// Per panel vertex (a UV wedge of the garment), its garment vertex.
    pub vertices: Vec<u32>,
    /// Per panel vertex, its place on the sheet, metres.
    pub flat: Vec<DVec2>,
    /// The panel's triangles in panel vertices.
    pub triangles: Vec<[u32; 3]>,
    /// Its rims (sewing lines), each a loop of panel vertices, counter-clockwise around the panel.
    pub rims: Vec<Vec<u32>>,
    /// The cutting line around each rim (the seam allowance outside it), sheet metres.
    pub cut: Vec<Vec<DVec2>>,
    /// The grain line: from, to (sheet metres).
    pub grain: [DVec2; 2],
    pub figures: PanelFigures,
    /// Its darts (their legs are rim edges, sewn to each other as a seam of the panel with itself).
    pub darts: Vec<Dart>,
}

/// How true to the garment a panel is.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct PanelFigures {
    /// Area-weighted mean of |log(sigma_1 sigma_2)| over its triangles (0: every area kept).
    pub area_log_mean: f64,
    /// 95th percentile of |flat length / garment length - 1| over its edges.
    pub edge_error_p95: f64,
    /// Triangles whose flat orientation is turned over.
    pub flipped: usize,
    /// Width and height on the sheet (with the allowance), metres.
    pub width: f64,
    pub height: f64,
}

/// One side of a seam: a chain of rim edges of a panel.
#[derive(Debug, Clone)]
pub struct SeamSide {
    pub panel: usize,
    /// Panel vertices along the chain, in order.
    pub chain: Vec<u32>,
    /// Flat length, metres.
    pub length: f64,
}

/// A seam: two rim chains sewn together, `label` on the first side and `label'` on the second.
#[derive(Debug, Clone)]
pub struct Seam {
    pub label: String,
    pub sides: [SeamSide; 2],
}

impl Seam {
    /// Length difference of the two sides over their mean (ease where by design).
    pub fn ease(&self) -> f64 {
        let [a, b] = [&self.sides[0], &self.sides[1]];
        (a.length - b.length).abs() / (0.5 * (a.length + b.length)).max(f64::MIN_POSITIVE)
    }
}

/// The pattern of one garment.
#[derive(Debug, Clone)]
pub struct Pattern {
    pub garment: String,
    pub panels: Vec<Panel>,
    pub seams: Vec<Seam>,
    /// Openings: rim chains that sew to nothing (hems, collar, cuffs), per panel with their length.
    pub openings: Vec<(usize, Vec<u32>, f64)>,
    /// Sheet size, metres.
    pub sheet: DVec2,
    /// The calibration square's corner on the sheet (its side is 0.1 m).
    pub calibration: DVec2,
    /// The bounds the panels were cut to: area |log| mean, edge error p95 (`PatternOptions`).
    pub bounds: [f64; 2],
}

/// The panels (UV charts) of `garment`: per triangle its chart, numbered in order of first triangle.
/// Two triangles across one of the user's `cuts` are in different charts unless joined elsewhere.
fn charts(garment: &Mesh, cuts: &Cuts) -> Vec<u32> {
    let mut parent: Vec<u32> = (0..garment.triangle_count() as u32).collect();
    fn find(parent: &mut [u32], mut a: u32) -> u32 {
        while parent[a as usize] != a {
            parent[a as usize] = parent[parent[a as usize] as usize];
            a = parent[a as usize];
        }
        a
    }
    // an edge (as its two wedges) seen from two triangles joins them
    let mut seen: HashMap<(u32, u32), u32> = HashMap::new();
    for (f, w) in garment.triangle_uvs.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (w[k], w[(k + 1) % 3]);
            let key = (a.min(b), a.max(b));
            if is_cut(garment, cuts, a, b) {
                continue;
            }
            if let Some(&g) = seen.get(&key) {
                let (ra, rb) = (find(&mut parent, f as u32), find(&mut parent, g));
                parent[ra as usize] = rb;
            } else {
                seen.insert(key, f as u32);
            }
        }
    }
    let mut number: HashMap<u32, u32> = HashMap::new();
    (0..garment.triangle_count() as u32)
        .map(|f| {
            let root = find(&mut parent, f);
            let next = number.len() as u32;
            *number.entry(root).or_insert(next)
        })
        .collect()
}

fn cross2(a: DVec2, b: DVec2) -> f64 {
    a.perp_dot(b)
}

/// Makes the pattern of `garment` (its triangles and UV charts) at `positions` (the transferred
/// garment, model units).
///
/// # Errors
/// `Error::Input` when the garment has no UVs (no charts to cut along) or `metres_per_unit` is not a
/// positive number; solver errors from the flattening.
pub fn make_pattern(garment: &Mesh, positions: &[DVec3], options: &PatternOptions) -> Result<Pattern> {
    if !(options.metres_per_unit.is_finite() && options.metres_per_unit > 0.0) {
        return Err(Error::input(format!("pattern: the units are {} metres per model unit; give a number > 0 (0.01 for a model in centimetres)", options.metres_per_unit)));
    }
    if !(options.seam_allowance.is_finite() && options.seam_allowance >= 0.0) {
        return Err(Error::input(format!("pattern: the seam allowance is {} m; give a length >= 0 (0.01 for 1 cm)", options.seam_allowance)));
    }
    if !garment.has_uvs() {
        return Err(Error::input(format!("pattern: {} has no UVs, so no charts to cut it into panels along; unwrap it (each UV chart becomes a panel)", garment.name)));
    }
    if positions.len() != garment.vertex_count() {
        return Err(Error::input(format!("pattern: {} has {} vertices, the positions given {}", garment.name, garment.vertex_count(), positions.len())));
    }
    let metres: Vec<DVec3> = positions.iter().map(|&p| p * options.metres_per_unit).collect();
    let cuts = user_seams::cut_edges(garment, &options.seams)?;
    let chart = charts(garment, &cuts);
    let count = chart.iter().copied().max().map_or(0, |c| c as usize + 1);
    let mut panels = Vec::with_capacity(count);
    // each chart flattened; a panel the flattening distorts past the bounds cut in two, and again
    let mut work: Vec<(Vec<u32>, usize)> = (0..count).map(|c| ((0..garment.triangle_count() as u32).filter(|&f| chart[f as usize] == c as u32).collect(), 0)).collect();
    while let Some((faces, depth)) = work.pop() {
        let panel = flatten_panel(garment, &metres, &faces, &cuts, options)?;
        let depth_left = options.cut_to_bounds || depth < options.max_cut_depth;
        if excess(&panel.figures, options) > 1.0 && depth_left && faces.len() >= 2 * options.min_panel_triangles {
            let halves = split(garment, &metres, &faces, &cuts);
            if halves.len() > 1 {
                work.extend(halves.into_iter().map(|h| (h, depth + 1)));
                continue;
            }
        }
        panels.push(panel);
    }
    if options.cut_to_bounds {
        panels = merge_within_bounds(garment, &metres, panels, &cuts, options)?;
    }
    // names by size: the largest panels first (a stable sort keeps the order of equals)
    panels.sort_by_key(|p| std::cmp::Reverse(p.faces.len()));
    for (k, p) in panels.iter_mut().enumerate() {
        p.name = format!("{} panel {}", garment.name, k + 1);
    }
    let (seams, openings) = seams(&panels);
    let (sheet, calibration) = lay_out(&mut panels, options);
    Ok(Pattern { garment: garment.name.clone(), panels, seams, openings, sheet, calibration, bounds: [options.max_area_error, options.max_edge_error] })
}

/// Halving cuts where only a part of a panel was past the bounds: neighbouring panels of one chart
/// (sharing a chart edge) joined again, smallest pairs first, wherever the joined panel (with its own
/// darts) is within the bounds; until no pair joins.
fn merge_within_bounds(garment: &Mesh, metres: &[DVec3], mut panels: Vec<Panel>, cuts: &Cuts, options: &PatternOptions) -> Result<Vec<Panel>> {
    loop {
        let mut owner: HashMap<u32, usize> = HashMap::new();
        for (k, p) in panels.iter().enumerate() {
            for &f in &p.faces {
                owner.insert(f, k);
            }
        }
        let mut by_edge: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
        for (&f, &k) in &owner {
            let w = garment.triangle_uvs[f as usize];
            for e in 0..3 {
                let (a, b) = (w[e], w[(e + 1) % 3]);
                if !is_cut(garment, cuts, a, b) {
                    by_edge.entry((a.min(b), a.max(b))).or_default().push(k);
                }
            }
        }
        let mut pairs: Vec<(usize, usize)> = by_edge.values().filter(|o| o.len() == 2 && o[0] != o[1]).map(|o| (o[0].min(o[1]), o[0].max(o[1]))).collect();
        pairs.sort_unstable();
        pairs.dedup();
        pairs.sort_by_key(|&(a, b)| (panels[a].faces.len() + panels[b].faces.len(), a, b));
        let mut gone = vec![false; panels.len()];
        let mut joined = false;
        for (a, b) in pairs {
            if gone[a] || gone[b] {
                continue;
            }
            let mut faces = panels[a].faces.clone();
            faces.extend_from_slice(&panels[b].faces);
            faces.sort_unstable();
            let panel = flatten_panel(garment, metres, &faces, cuts, options)?;
            if excess(&panel.figures, options) <= 1.0 {
                panels[a] = panel;
                gone[b] = true;
                joined = true;
            }
        }
        let mut k = 0;
        panels.retain(|_| {
            k += 1;
            !gone[k - 1]
        });
        if !joined {
            return Ok(panels);
        }
    }
}

/// `faces` cut in two across their longest extent (the plane through the median of the triangles'
/// centres, across their principal axis), each side in its pieces joined through edges.
fn split(garment: &Mesh, metres: &[DVec3], faces: &[u32], cuts: &Cuts) -> Vec<Vec<u32>> {
    let centres: Vec<DVec3> = faces.iter().map(|&f| garment.triangles[f as usize].iter().map(|&v| metres[v as usize]).sum::<DVec3>() / 3.0).collect();
    let mean = centres.iter().sum::<DVec3>() / centres.len().max(1) as f64;
    // principal axis by power iteration on the covariance
    let mut covariance = glam::DMat3::ZERO;
    for c in &centres {
        let d = *c - mean;
        covariance += glam::DMat3::from_cols(d * d.x, d * d.y, d * d.z);
    }
    let mut axis = DVec3::new(1.0, 0.7, 0.3).normalize();
    for _ in 0..50 {
        axis = (covariance * axis).normalize_or_zero();
        if axis == DVec3::ZERO {
            return vec![faces.to_vec()];
        }
    }
    let mut along: Vec<f64> = centres.iter().map(|c| (*c - mean).dot(axis)).collect();
    let projections = along.clone();
    along.sort_by(f64::total_cmp);
    let median = along[along.len() / 2];
    let mut pieces = Vec::new();
    for side in [false, true] {
        let members: Vec<u32> = faces.iter().zip(&projections).filter(|(_, &t)| (t >= median) == side).map(|(&f, _)| f).collect();
        pieces.extend(edge_connected(garment, &members, cuts));
    }
    pieces.retain(|p| !p.is_empty());
    pieces
}

/// `faces` in the pieces joined through edges of the UV chart (shared wedges) that are not cut.
fn edge_connected(garment: &Mesh, faces: &[u32], cuts: &Cuts) -> Vec<Vec<u32>> {
    let mut by_edge: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (k, &f) in faces.iter().enumerate() {
        let w = garment.triangle_uvs[f as usize];
        for e in 0..3 {
            let (a, b) = (w[e], w[(e + 1) % 3]);
            if !is_cut(garment, cuts, a, b) {
                by_edge.entry((a.min(b), a.max(b))).or_default().push(k);
            }
        }
    }
    let mut piece = vec![usize::MAX; faces.len()];
    let mut out: Vec<Vec<u32>> = Vec::new();
    for start in 0..faces.len() {
        if piece[start] != usize::MAX {
            continue;
        }
        let id = out.len();
        piece[start] = id;
        let mut stack = vec![start];
        let mut members = Vec::new();
        while let Some(k) = stack.pop() {
            members.push(faces[k]);
            let w = garment.triangle_uvs[faces[k] as usize];
            for e in 0..3 {
                let (a, b) = (w[e], w[(e + 1) % 3]);
                for &j in by_edge.get(&(a.min(b), a.max(b))).into_iter().flatten() {
                    if piece[j] == usize::MAX {
                        piece[j] = id;
                        stack.push(j);
                    }
                }
            }
        }
        members.sort_unstable();
        out.push(members);
    }
    out
}

/// One panel of `faces`, flattened, with the darts it needs (at most `options.max_darts`); named once
/// all panels are known (`make_pattern`).
fn flatten_panel(garment: &Mesh, metres: &[DVec3], faces: &[u32], cuts: &Cuts, options: &PatternOptions) -> Result<Panel> {
    // panel vertices: the chart's wedges, a wedge on a user's cut parted into the fans it divides
    let sides = corner_sides(garment, faces, cuts);
    let mut local: HashMap<(u32, u32), u32> = HashMap::new();
    let mut wedges: Vec<u32> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = faces
        .iter()
        .zip(&sides)
        .map(|(&f, side)| {
            let w = garment.triangle_uvs[f as usize];
            [0, 1, 2].map(|k| {
                *local.entry((w[k], side[k])).or_insert_with(|| {
                    wedges.push(w[k]);
                    wedges.len() as u32 - 1
                })
            })
        })
        .collect();
    let mut vertices: Vec<u32> = wedges.iter().map(|&w| garment.uv_vertex[w as usize]).collect();
    let rest: Vec<[DVec2; 3]> = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| metres[vertices[v as usize] as usize]);
            crate::mesh::triangle_in_plane([a, b, c])
        })
        .collect();
    let area_3d: f64 = rest.iter().map(|r| 0.5 * cross2(r[1], r[2]).abs()).sum();
    // start: the chart's UVs, scaled to the panel's area (and mirrored if the chart is wound clockwise)
    let mut flat: Vec<DVec2> = wedges.iter().map(|&w| garment.uvs[w as usize]).collect();
    let area_uv: f64 = triangles.iter().map(|t| 0.5 * cross2(flat[t[1] as usize] - flat[t[0] as usize], flat[t[2] as usize] - flat[t[0] as usize])).sum();
    if area_uv < 0.0 {
        for p in &mut flat {
            p.x = -p.x;
        }
    }
    let scale = if area_uv.abs() > 0.0 { (area_3d / area_uv.abs()).sqrt() } else { 1.0 };
    for p in &mut flat {
        *p *= scale;
    }
    let mut figures = solve_flat(&mut flat, &triangles, &rest, options)?;
    let mut darts: Vec<Dart> = Vec::new();
    let mut cuts = 0;
    // darts: while the panel is past the bounds, a cut from the rim to where its curvature gathers
    'darts: while excess(&figures, options) > 1.0 && darts.len() < options.max_darts && cuts < 2 * options.max_darts {
        let rim = dart::on_rim(flat.len(), &triangles);
        let curvature = dart::gathered_curvature(flat.len(), &triangles, &rest, &rim);
        let mut points: Vec<(f64, u32)> = curvature.iter().enumerate().filter_map(|(v, c)| c.filter(|&c| c > DART_MIN_CURVATURE).map(|c| (c, v as u32))).collect();
        points.sort_by(|a, b| b.0.total_cmp(&a.0));
        for &(_, point) in points.iter().take(DART_TRIES) {
            let Some(path) = dart::path_to_rim(point, &triangles, &rest, &rim) else { continue };
            let (mut t, mut v, mut f) = (triangles.clone(), vertices.clone(), flat.clone());
            let Some(cut) = dart::cut(&path, &mut t, &mut v, &mut f) else { continue };
            let tried = solve_flat(&mut f, &t, &rest, options)?;
            let outlines: Vec<Vec<DVec2>> = rims(&t).iter().map(|r| r.iter().map(|&k| f[k as usize]).collect()).collect();
            if tried.flipped == 0 && excess(&tried, options) <= DART_GAIN * excess(&figures, options) && !dart::rims_cross(&outlines) {
                (triangles, vertices, flat, figures) = (t, v, f, tried);
                cuts += 1;
                // a cut from an earlier dart's point makes that dart longer
                match darts.iter_mut().find(|d: &&mut Dart| d.point == path[0]) {
                    Some(longer) => longer.point = cut.point,
                    None => darts.push(cut),
                }
                continue 'darts;
            }
        }
        break;
    }
    let rims = rims(&triangles);
    Ok(Panel { name: String::new(), faces: faces.to_vec(), vertices, flat, triangles, rims, cut: Vec::new(), grain: [DVec2::ZERO; 2], figures, darts })
}

/// A dart is cut only where it lowers the panel's excess over the bounds to this share of what it
/// was (see the top note for the measured cases).
const DART_GAIN: f64 = 0.9;
/// The dart points tried per dart, the vertices of most gathered curvature first.
const DART_TRIES: usize = 3;
/// Gathered curvature (radians, over a vertex and its ring) below which no dart is tried there.
const DART_MIN_CURVATURE: f64 = 0.01;

/// How far past the bounds a panel is: the larger of its area and edge figures over their bounds
/// (1 or less: within both), and infinite with a triangle turned over.
fn excess(figures: &PanelFigures, options: &PatternOptions) -> f64 {
    if figures.flipped > 0 {
        return f64::INFINITY;
    }
    (figures.area_log_mean / options.max_area_error).max(figures.edge_error_p95 / options.max_edge_error)
}

/// ARAP from `flat`, flips untangled; the figures of the result.
fn solve_flat(flat: &mut [DVec2], triangles: &[[u32; 3]], rest: &[[DVec2; 3]], options: &PatternOptions) -> Result<PanelFigures> {
    arap(flat, triangles, rest, options.iterations)?;
    untangle_flips(flat, triangles, rest);
    Ok(panel_figures(flat, triangles, rest))
}

/// Cotangent weight of the angle at corner `k` of a rest triangle, clamped at 0 (obtuse angles make
/// the weight negative and the system indefinite).
fn cot(r: &[DVec2; 3], k: usize) -> f64 {
    let (o, a, b) = (r[k], r[(k + 1) % 3], r[(k + 2) % 3]);
    let (u, v) = (a - o, b - o);
    (u.dot(v) / cross2(u, v).abs().max(f64::MIN_POSITIVE)).max(0.0)
}

/// Local/global ARAP from `flat`, against the rest triangles `rest`; vertex 0 stays where it is.
fn arap(flat: &mut [DVec2], triangles: &[[u32; 3]], rest: &[[DVec2; 3]], iterations: usize) -> Result<()> {
    let n = flat.len();
    if n < 3 || iterations == 0 {
        return Ok(());
    }
    let mut coo = CooMatrix::new(n, n);
    let mut total = 0.0;
    for (t, r) in triangles.iter().zip(rest) {
        for k in 0..3 {
            // edge (i, j) opposite corner k
            let (i, j) = (t[(k + 1) % 3] as usize, t[(k + 2) % 3] as usize);
            let w = 0.5 * cot(r, k);
            total += w;
            coo.push(i, i, w);
            coo.push(j, j, w);
            coo.push(i, j, -w);
            coo.push(j, i, -w);
        }
    }
    // the pin: vertex 0 held by a weight of the mean edge weight's order
    let pin = total / (3 * triangles.len()).max(1) as f64;
    coo.push(0, 0, pin);
    let matrix = CsrMatrix::from(&coo);
    let solver = SpdSolver::new(matrix, PreconditionerKind::IncompleteCholesky)?.with_options(PcgOptions { tolerance: 1e-10, ..Default::default() }).named("pattern flattening");
    for _ in 0..iterations {
        let mut rhs = [vec![0.0; n], vec![0.0; n]];
        for (t, r) in triangles.iter().zip(rest) {
            // local: the rotation nearest the map from the rest triangle to the current one
            let p = t.map(|v| flat[v as usize]);
            let mut s = DMat2::ZERO;
            for k in 0..3 {
                let (i, j) = ((k + 1) % 3, (k + 2) % 3);
                let w = cot(r, k);
                let (e, q) = (p[i] - p[j], r[i] - r[j]);
                s += DMat2::from_cols(e * q.x, e * q.y) * w;
            }
            let angle = (s.x_axis.y - s.y_axis.x).atan2(s.x_axis.x + s.y_axis.y);
            let rotation = DMat2::from_angle(angle);
            for k in 0..3 {
                let (i, j) = ((k + 1) % 3, (k + 2) % 3);
                let w = 0.5 * cot(r, k);
                let d = rotation * (r[i] - r[j]) * w;
                for axis in 0..2 {
                    rhs[axis][t[i] as usize] += d[axis];
                    rhs[axis][t[j] as usize] -= d[axis];
                }
            }
        }
        for axis in 0..2 {
            rhs[axis][0] += pin * flat[0][axis];
        }
        let warm: Vec<Vec<f64>> = (0..2).map(|axis| flat.iter().map(|p| p[axis]).collect()).collect();
        let solutions = solver.solve_many(rhs.as_ref(), Some(&warm))?;
        for (k, p) in flat.iter_mut().enumerate() {
            *p = DVec2::new(solutions[0].x[k], solutions[1].x[k]);
        }
    }
    Ok(())
}

/// Where ARAP left triangles turned over (it does not prevent it), the foldover-free energy of the
/// correspondence's crease repair (Garanzha et al. 2021) from there, every vertex free but the first,
/// against the true-scale triangles: it ends with none turned wherever it converges.
fn untangle_flips(flat: &mut [DVec2], triangles: &[[u32; 3]], rest: &[[DVec2; 3]]) {
    use crate::correspondence::crease_repair::{Corner, Problem, Shape};
    use crate::correspondence::foldover_free::Objective;
    let turned = |flat: &[DVec2]| {
        triangles.iter().any(|t| {
            let p = t.map(|v| flat[v as usize]);
            !(cross2(p[1] - p[0], p[2] - p[0]) > 0.0)
        })
    };
    if !turned(flat) || flat.is_empty() {
        return;
    }
    let pinned = flat[0];
    let corners: Vec<[Corner; 3]> = triangles.iter().map(|t| t.map(|v| if v == 0 { Corner::Rim(pinned) } else { Corner::Free(v as usize - 1) })).collect();
    let shapes: Vec<Shape> = rest.iter().map(|r| Shape::of(DMat2::from_cols(r[1] - r[0], r[2] - r[0]))).collect();
    let problem = Problem { corners: &corners, shapes: &shapes };
    let mut x: Vec<DVec2> = flat[1..].to_vec();
    problem.untangle(&mut x, 4000);
    if problem.min_det(&x) > 0.0 {
        flat[1..].copy_from_slice(&x);
    }
}

fn panel_figures(flat: &[DVec2], triangles: &[[u32; 3]], rest: &[[DVec2; 3]]) -> PanelFigures {
    let mut weighted = 0.0;
    let mut area = 0.0;
    let mut flipped = 0;
    let mut errors = Vec::with_capacity(3 * triangles.len());
    for (t, r) in triangles.iter().zip(rest) {
        let p = t.map(|v| flat[v as usize]);
        let a_flat = 0.5 * cross2(p[1] - p[0], p[2] - p[0]);
        let a_rest = 0.5 * cross2(r[1] - r[0], r[2] - r[0]).abs();
        if !(a_flat > 0.0) {
            flipped += 1;
        }
        if a_rest > 0.0 {
            weighted += a_rest * (a_flat.abs().max(f64::MIN_POSITIVE) / a_rest).ln().abs();
            area += a_rest;
        }
        for k in 0..3 {
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            let l = (r[i] - r[j]).length();
            if l > 0.0 {
                errors.push(((p[i] - p[j]).length() / l - 1.0).abs());
            }
        }
    }
    errors.sort_by(f64::total_cmp);
    let p95 = errors.get(((errors.len() as f64 * 0.95) as usize).min(errors.len().saturating_sub(1))).copied().unwrap_or(0.0);
    PanelFigures { area_log_mean: if area > 0.0 { weighted / area } else { 0.0 }, edge_error_p95: p95, flipped, width: 0.0, height: 0.0 }
}

/// Directed rim edges of `triangles` (edges of one triangle only), chained into loops.
fn rims(triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for t in triangles {
        for k in 0..3 {
            *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    let mut next: HashMap<u32, u32> = HashMap::new();
    let mut starts: Vec<u32> = Vec::new();
    for &(a, b) in directed.keys() {
        if !directed.contains_key(&(b, a)) {
            next.insert(a, b);
            starts.push(a);
        }
    }
    starts.sort_unstable();
    let mut used: std::collections::HashSet<u32> = std::collections::HashSet::new();
    let mut loops = Vec::new();
    for s in starts {
        if used.contains(&s) {
            continue;
        }
        let mut rim = vec![s];
        used.insert(s);
        let mut v = next[&s];
        while v != s && used.insert(v) {
            rim.push(v);
            match next.get(&v) {
                Some(&w) => v = w,
                None => break,
            }
        }
        loops.push(rim);
    }
    loops
}

/// The pattern's figures for the report: per panel, per seam, the sheet.
pub fn figures(pattern: &Pattern) -> serde_json::Value {
    serde_json::json!({
        "garment": pattern.garment,
        "sheet_m": [pattern.sheet.x, pattern.sheet.y],
        "bounds": { "area_log_mean": pattern.bounds[0], "edge_error_p95": pattern.bounds[1] },
        "panels": pattern.panels.iter().map(|p| serde_json::json!({
            "name": p.name,
            "triangles": p.triangles.len(),
            "area_log_mean": p.figures.area_log_mean,
            "edge_error_p95": p.figures.edge_error_p95,
            "flipped": p.figures.flipped,
            "darts": p.darts.len(),
            "within_bounds": p.figures.area_log_mean <= pattern.bounds[0] && p.figures.edge_error_p95 <= pattern.bounds[1] && p.figures.flipped == 0,
            "width_m": p.figures.width,
            "height_m": p.figures.height,
        })).collect::<Vec<_>>(),
        "seams": pattern.seams.iter().map(|s| serde_json::json!({
            "label": s.label,
            "panels": [pattern.panels[s.sides[0].panel].name, pattern.panels[s.sides[1].panel].name],
            "lengths_m": [s.sides[0].length, s.sides[1].length],
            "ease": s.ease(),
        })).collect::<Vec<_>>(),
        "openings": pattern.openings.iter().map(|(p, _, l)| serde_json::json!({ "panel": pattern.panels[*p].name, "length_m": l })).collect::<Vec<_>>(),
    })
}
