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
//! - **Seams** are the 3D edges whose two triangles lie in different panels (or on both sides of a
//!   chart's own cut, or a dart's two legs), in chains of edges that meet end to end between the same
//!   two panels, ended at a dart's point and at a dart's mouth on the other side. Each chain gets a
//!   letter, `A` on one side and `A'` on the other, with a notch at its middle on both; its two
//!   flattened lengths are reported, and their difference is ease. A dart's legs are such a pair: the
//!   same garment edges, flattened apart, so their difference is ease too (not equal by construction).
//! - **The sheet** (`layout.rs`): every panel turned so its longest extent (its grain line) runs down
//!   the sheet, outlined at the sewing line and at the cutting line (a seam allowance outside it),
//!   skyline-packed without overlap (turned by 90 degrees where that packs lower, the grain line with
//!   it), with a 10 cm calibration square. Darts drawn with their fold line (dash-dot, mouth to
//!   point), a cross at the point and a notch at each leg's end. Written as SVG in millimetres.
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
use std::fmt::Write as _;

use glam::{DMat2, DVec2, DVec3};
use nalgebra_sparse::{CooMatrix, CsrMatrix};

use crate::error::{Error, Result};
use crate::mesh::Mesh;
use crate::pcg::{PcgOptions, SpdSolver};
use crate::preconditioner::PreconditionerKind;

mod dart;
mod layout;
pub use dart::Dart;
use layout::lay_out;
pub use layout::Packing;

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
fn charts(garment: &Mesh) -> Vec<u32> {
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
    let chart = charts(garment);
    let count = chart.iter().copied().max().map_or(0, |c| c as usize + 1);
    let mut panels = Vec::with_capacity(count);
    // each chart flattened; a panel the flattening distorts past the bounds cut in two, and again
    let mut work: Vec<(Vec<u32>, usize)> = (0..count).map(|c| ((0..garment.triangle_count() as u32).filter(|&f| chart[f as usize] == c as u32).collect(), 0)).collect();
    while let Some((faces, depth)) = work.pop() {
        let panel = flatten_panel(garment, &metres, &faces, options)?;
        let depth_left = options.cut_to_bounds || depth < options.max_cut_depth;
        if excess(&panel.figures, options) > 1.0 && depth_left && faces.len() >= 2 * options.min_panel_triangles {
            let halves = split(garment, &metres, &faces);
            if halves.len() > 1 {
                work.extend(halves.into_iter().map(|h| (h, depth + 1)));
                continue;
            }
        }
        panels.push(panel);
    }
    if options.cut_to_bounds {
        panels = merge_within_bounds(garment, &metres, panels, options)?;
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
fn merge_within_bounds(garment: &Mesh, metres: &[DVec3], mut panels: Vec<Panel>, options: &PatternOptions) -> Result<Vec<Panel>> {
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
                by_edge.entry((a.min(b), a.max(b))).or_default().push(k);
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
            let panel = flatten_panel(garment, metres, &faces, options)?;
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
fn split(garment: &Mesh, metres: &[DVec3], faces: &[u32]) -> Vec<Vec<u32>> {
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
        pieces.extend(edge_connected(garment, &members));
    }
    pieces.retain(|p| !p.is_empty());
    pieces
}

/// `faces` in the pieces joined through edges of the UV chart (shared wedges).
fn edge_connected(garment: &Mesh, faces: &[u32]) -> Vec<Vec<u32>> {
    let mut by_edge: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (k, &f) in faces.iter().enumerate() {
        let w = garment.triangle_uvs[f as usize];
        for e in 0..3 {
            let (a, b) = (w[e], w[(e + 1) % 3]);
            by_edge.entry((a.min(b), a.max(b))).or_default().push(k);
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
                for &j in &by_edge[&(a.min(b), a.max(b))] {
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
fn flatten_panel(garment: &Mesh, metres: &[DVec3], faces: &[u32], options: &PatternOptions) -> Result<Panel> {
    // panel vertices: the chart's wedges
    let mut local: HashMap<u32, u32> = HashMap::new();
    let mut wedges: Vec<u32> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = faces
        .iter()
        .map(|&f| {
            garment.triangle_uvs[f as usize].map(|w| {
                *local.entry(w).or_insert_with(|| {
                    wedges.push(w);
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

/// The seams between panels and the openings (rim chains that sew to nothing).
fn seams(panels: &[Panel]) -> (Vec<Seam>, Vec<(usize, Vec<u32>, f64)>) {
    // each rim edge by its garment vertices: which panel edges it is
    let mut by_edge: HashMap<(u32, u32), Vec<(usize, u32, u32)>> = HashMap::new();
    for (p, panel) in panels.iter().enumerate() {
        for rim in &panel.rims {
            for k in 0..rim.len() {
                let (a, b) = (rim[k], rim[(k + 1) % rim.len()]);
                let (ga, gb) = (panel.vertices[a as usize], panel.vertices[b as usize]);
                by_edge.entry((ga.min(gb), ga.max(gb))).or_default().push((p, a, b));
            }
        }
    }
    // walk each rim: runs of consecutive edges that sew to the same other panel (or to nothing)
    let mut seams: Vec<Seam> = Vec::new();
    let mut openings = Vec::new();
    let mut done: std::collections::HashSet<(usize, u32, u32)> = std::collections::HashSet::new();
    for (p, panel) in panels.iter().enumerate() {
        for rim in &panel.rims {
            let m = rim.len();
            let partner = |k: usize| -> Option<(usize, u32, u32)> {
                let (a, b) = (rim[k], rim[(k + 1) % m]);
                let (ga, gb) = (panel.vertices[a as usize], panel.vertices[b as usize]);
                by_edge[&(ga.min(gb), ga.max(gb))].iter().copied().find(|&(q, c, d)| !(q == p && c == a && d == b))
            };
            let kind = |k: usize| partner(k).map(|(q, _, _)| q);
            // a run ends where the partner panel changes, at a dart's point (where the rim turns back
            // along the edges it came by: the edge before sews to this one), and where the partner's
            // edges do not follow on (a dart's mouth on the partner's side)
            let begins = |k: usize| {
                let before = (k + m - 1) % m;
                let (here, there) = (partner(k), partner(before));
                let apart = matches!((here, there), (Some((_, _, d)), Some((_, c, _))) if c != d);
                kind(k) != kind(before) || there == Some((p, rim[k], rim[(k + 1) % m])) || apart
            };
            // start the walk where a run begins, so that no run is split at the loop's start
            let start = (0..m).find(|&k| begins(k)).unwrap_or(0);
            let mut k = 0;
            while k < m {
                let first = (start + k) % m;
                let this = kind(first);
                let mut run = vec![rim[first]];
                let mut edges = Vec::new();
                while k < m && kind((start + k) % m) == this && (edges.is_empty() || !begins((start + k) % m)) {
                    let e = (start + k) % m;
                    run.push(rim[(e + 1) % m]);
                    edges.push(e);
                    k += 1;
                }
                let length: f64 = run.windows(2).map(|w| panel.flat[w[0] as usize].distance(panel.flat[w[1] as usize])).sum();
                match this {
                    None => openings.push((p, run, length)),
                    Some(q) => {
                        if done.contains(&(p, rim[edges[0]], rim[(edges[0] + 1) % m])) {
                            continue;
                        }
                        // the partner's chain: the partner edges of this run, in the partner's order
                        let partner_edges: Vec<(usize, u32, u32)> = edges.iter().filter_map(|&e| partner(e)).collect();
                        for &(q2, c, d) in &partner_edges {
                            done.insert((q2, c, d));
                        }
                        for &e in &edges {
                            done.insert((p, rim[e], rim[(e + 1) % m]));
                        }
                        let mut chain: Vec<u32> = partner_edges.iter().rev().flat_map(|&(_, c, d)| [c, d]).collect();
                        chain.dedup();
                        let other = &panels[q];
                        let other_length: f64 = partner_edges.iter().map(|&(_, c, d)| other.flat[c as usize].distance(other.flat[d as usize])).sum();
                        let label = seam_label(seams.len());
                        seams.push(Seam { label, sides: [SeamSide { panel: p, chain: run, length }, SeamSide { panel: q, chain, length: other_length }] });
                    }
                }
            }
        }
    }
    (seams, openings)
}

/// A, B, ..., Z, AA, AB, ...
fn seam_label(k: usize) -> String {
    let letters = b"ABCDEFGHIJKLMNOPQRSTUVWXYZ";
    if k < 26 {
        (letters[k] as char).to_string()
    } else {
        format!("{}{}", letters[k / 26 - 1] as char, letters[k % 26] as char)
    }
}

/// What a sheet is drawn with, in sheet metres (y down): the same marks for the SVG and the PDF.
#[derive(Debug, Clone, PartialEq)]
pub enum Mark {
    /// A closed outline: `kind` is "cut", "sew" (dashed, filled) or "calibration".
    Outline { kind: &'static str, points: Vec<DVec2> },
    /// A line: `kind` is "grain" (arrowed both ends), "notch", "fold" (a dart's middle, dashed: fold
    /// the panel along it to sew the dart's legs) or "dart point" (a cross at a dart's point).
    Line { kind: &'static str, from: DVec2, to: DVec2 },
    /// Text centred at `at`, `size` metres high.
    Text { at: DVec2, size: f64, text: String },
}

/// The sheet's marks: the calibration square, each panel's cutting and sewing lines, grain line,
/// name and size, the seams' letters and notches, the openings' names and lengths.
pub fn marks(pattern: &Pattern) -> Vec<Mark> {
    let mut out = Vec::new();
    let c = pattern.calibration;
    out.push(Mark::Outline { kind: "calibration", points: vec![c, c + DVec2::new(0.1, 0.0), c + DVec2::new(0.1, 0.1), c + DVec2::new(0.0, 0.1)] });
    out.push(Mark::Text { at: c + DVec2::new(0.05, 0.05), size: 0.006, text: "10 cm".into() });
    for panel in &pattern.panels {
        for cut in &panel.cut {
            out.push(Mark::Outline { kind: "cut", points: cut.clone() });
        }
        for rim in &panel.rims {
            out.push(Mark::Outline { kind: "sew", points: rim.iter().map(|&v| panel.flat[v as usize]).collect() });
        }
        for dart in &panel.darts {
            // the fold line from the mouth's middle to the point, a notch at each leg's end, and the
            // point marked by a small cross
            let [a, b] = dart.mouth.map(|v| panel.flat[v as usize]);
            let point = panel.flat[dart.point as usize];
            out.push(Mark::Line { kind: "fold", from: (a + b) * 0.5, to: point });
            for end in [a, b] {
                let out_along = (end - point).normalize_or_zero();
                out.push(Mark::Line { kind: "notch", from: end, to: end + out_along * 0.006 });
            }
            for d in [DVec2::new(0.003, 0.003), DVec2::new(0.003, -0.003)] {
                out.push(Mark::Line { kind: "dart point", from: point - d, to: point + d });
            }
        }
        let [g0, g1] = panel.grain;
        out.push(Mark::Line { kind: "grain", from: g0, to: g1 });
        let middle = (g0 + g1) * 0.5 + DVec2::new(0.004, 0.0);
        out.push(Mark::Text { at: middle, size: 0.007, text: panel.name.clone() });
        out.push(Mark::Text {
            at: middle + DVec2::new(0.0, 0.007),
            size: 0.005,
            text: format!("{:.1} x {:.1} cm, grain line", 100.0 * panel.figures.width, 100.0 * panel.figures.height),
        });
    }
    for seam in &pattern.seams {
        for (s, side) in seam.sides.iter().enumerate() {
            let panel = &pattern.panels[side.panel];
            let Some((point, normal)) = chain_middle(panel, &side.chain) else { continue };
            out.push(Mark::Line { kind: "notch", from: point, to: point + normal * 0.006 });
            out.push(Mark::Text { at: point - normal * 0.012, size: 0.006, text: if s == 0 { seam.label.clone() } else { format!("{}'", seam.label) } });
        }
    }
    for (k, (p, chain, length)) in pattern.openings.iter().enumerate() {
        let Some((point, normal)) = chain_middle(&pattern.panels[*p], chain) else { continue };
        out.push(Mark::Text { at: point - normal * 0.015, size: 0.0045, text: format!("opening {} ({:.1} cm)", k + 1, 100.0 * length) });
    }
    out
}

/// The pattern as one SVG sheet in millimetres.
pub fn svg(pattern: &Pattern) -> String {
    let mm = |v: f64| v * 1000.0;
    let mut out = String::new();
    let size = pattern.sheet;
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{:.1}mm" height="{:.1}mm" viewBox="0 0 {:.1} {:.1}" font-family="Helvetica, Arial, sans-serif">"#,
        mm(size.x),
        mm(size.y),
        mm(size.x),
        mm(size.y)
    );
    let _ = writeln!(out, "<title>Sewing pattern: {} ({} panels)</title>", escape(&pattern.garment), pattern.panels.len());
    let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for mark in marks(pattern) {
        match mark {
            Mark::Outline { kind: "calibration", points } => {
                let _ = writeln!(
                    out,
                    r#"<rect class="calibration" x="{:.2}" y="{:.2}" width="100" height="100" fill="none" stroke="black" stroke-width="0.5"/>"#,
                    mm(points[0].x),
                    mm(points[0].y)
                );
            }
            Mark::Outline { kind, points } => {
                let mut d = String::new();
                for (k, p) in points.iter().enumerate() {
                    let _ = write!(d, "{}{:.2},{:.2} ", if k == 0 { "M" } else { "L" }, mm(p.x), mm(p.y));
                }
                d.push('Z');
                let style =
                    if kind == "sew" { r##"fill="#f4f1ea" stroke="#555" stroke-width="0.35" stroke-dasharray="3 2""## } else { r#"fill="none" stroke="black" stroke-width="0.6""# };
                let _ = writeln!(out, r#"<path class="{kind}" d="{d}" {style}/>"#);
            }
            Mark::Line { kind, from, to } => {
                let _ = writeln!(
                    out,
                    r#"<line class="{kind}" x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="black" stroke-width="{}"{}/>"#,
                    mm(from.x),
                    mm(from.y),
                    mm(to.x),
                    mm(to.y),
                    if kind == "notch" { 0.6 } else { 0.4 },
                    if kind == "fold" { r#" stroke-dasharray="4 1.5 1 1.5""# } else { "" }
                );
                if kind == "grain" {
                    let _ = writeln!(out, r#"<path d="M{:.2},{:.2} l-2,-5 l4,0 Z M{:.2},{:.2} l-2,5 l4,0 Z" fill="black"/>"#, mm(to.x), mm(to.y), mm(from.x), mm(from.y));
                }
            }
            Mark::Text { at, size, text } => {
                let _ = writeln!(
                    out,
                    r#"<text x="{:.2}" y="{:.2}" font-size="{:.1}" text-anchor="middle" dominant-baseline="middle">{}</text>"#,
                    mm(at.x),
                    mm(at.y),
                    mm(size),
                    escape(&text)
                );
            }
        }
    }
    out.push_str("</svg>\n");
    out
}

/// Paper sizes for the tiled PDF, millimetres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Paper {
    A4,
    Letter,
}

impl Paper {
    /// Width and height, metres.
    pub fn size(self) -> DVec2 {
        match self {
            Paper::A4 => DVec2::new(0.210, 0.297),
            Paper::Letter => DVec2::new(0.2159, 0.2794),
        }
    }
}

/// Margin of every page (no printer prints to the edge), and the overlap of neighbouring pages.
const PAGE_MARGIN: f64 = 0.010;
const PAGE_OVERLAP: f64 = 0.010;

/// The sheet tiled on `paper` as a PDF, at true scale (1 mm of the pattern is 72 / 25.4 points):
/// each page holds a window of the sheet inside a margin, neighbouring windows overlap by 1 cm, whose
/// edges are marked on both pages (line them up to tape the pages), with the page's row, column and
/// number. Written with `pdf-writer` (the Typst project's PDF writer: no dependencies of note, a
/// direct map of the PDF operators, so that what is drawn is exactly what is asked; uncompressed).
pub fn pdf(pattern: &Pattern, paper: Paper) -> Vec<u8> {
    use pdf_writer::{Content, Finish, Name, Pdf, Rect, Ref, Str};
    let point = 72.0 / 0.0254; // points per metre
    let page = paper.size();
    let window = page - DVec2::splat(2.0 * PAGE_MARGIN);
    let step = window - DVec2::splat(PAGE_OVERLAP);
    let columns = (((pattern.sheet.x - PAGE_OVERLAP) / step.x).ceil().max(1.0)) as usize;
    let rows = (((pattern.sheet.y - PAGE_OVERLAP) / step.y).ceil().max(1.0)) as usize;
    let marks = marks(pattern);
    let mut pdf = Pdf::new();
    let catalog = Ref::new(1);
    let tree = Ref::new(2);
    let font = Ref::new(3);
    let pages: Vec<(Ref, Ref)> = (0..rows * columns).map(|k| (Ref::new(4 + 2 * k as i32), Ref::new(5 + 2 * k as i32))).collect();
    pdf.catalog(catalog).pages(tree);
    pdf.pages(tree).kids(pages.iter().map(|p| p.0)).count(pages.len() as i32);
    pdf.type1_font(font).base_font(Name(b"Helvetica"));
    for row in 0..rows {
        for column in 0..columns {
            let k = row * columns + column;
            let origin = DVec2::new(column as f64 * step.x, row as f64 * step.y);
            // sheet metres (y down) to page points (y up)
            let to_page = |p: DVec2| ((PAGE_MARGIN + p.x - origin.x) * point, (page.y - PAGE_MARGIN - (p.y - origin.y)) * point);
            let mut content = Content::new();
            // the window, clipped
            content.save_state();
            content.rect((PAGE_MARGIN * point) as f32, (PAGE_MARGIN * point) as f32, (window.x * point) as f32, (window.y * point) as f32);
            content.clip_nonzero();
            content.end_path();
            for mark in &marks {
                match mark {
                    Mark::Outline { kind: "calibration", points } => {
                        let (x, y) = to_page(points[3]);
                        content.set_line_width(0.6);
                        content.rect(x as f32, y as f32, (0.1 * point) as f32, (0.1 * point) as f32);
                        content.stroke();
                    }
                    Mark::Outline { kind, points } => {
                        content.set_line_width(if *kind == "sew" { 0.5 } else { 0.9 });
                        content.set_dash_pattern(if *kind == "sew" { vec![4.0, 3.0] } else { vec![] }, 0.0);
                        for (i, p) in points.iter().enumerate() {
                            let (x, y) = to_page(*p);
                            if i == 0 {
                                content.move_to(x as f32, y as f32);
                            } else {
                                content.line_to(x as f32, y as f32);
                            }
                        }
                        content.close_path();
                        content.stroke();
                        content.set_dash_pattern(Vec::<f32>::new(), 0.0);
                    }
                    Mark::Line { from, to, .. } => {
                        let ((x0, y0), (x1, y1)) = (to_page(*from), to_page(*to));
                        content.set_line_width(0.7);
                        content.move_to(x0 as f32, y0 as f32);
                        content.line_to(x1 as f32, y1 as f32);
                        content.stroke();
                    }
                    Mark::Text { at, size, text } => {
                        let (x, y) = to_page(*at);
                        let height = size * point;
                        // Helvetica's mean advance is about half its size: centred by that estimate
                        let width = 0.5 * height * text.chars().count() as f64;
                        content.begin_text();
                        content.set_font(Name(b"F1"), height as f32);
                        content.next_line((x - 0.5 * width) as f32, (y - 0.35 * height) as f32);
                        content.show(Str(latin(text).as_bytes()));
                        content.end_text();
                    }
                }
            }
            content.restore_state();
            // the overlap's edges (where the neighbouring page's window begins and ends), and the label
            content.set_line_width(0.4);
            content.set_dash_pattern(vec![2.0, 2.0], 0.0);
            let (lo, hi) = (PAGE_MARGIN * point, (PAGE_MARGIN + PAGE_OVERLAP) * point);
            let (right, top) = ((page.x - PAGE_MARGIN - PAGE_OVERLAP) * point, (page.y - PAGE_MARGIN - PAGE_OVERLAP) * point);
            content.rect(lo as f32, lo as f32, (window.x * point) as f32, (window.y * point) as f32);
            content.stroke();
            for x in [hi, right] {
                content.move_to(x as f32, lo as f32);
                content.line_to(x as f32, ((page.y - PAGE_MARGIN) * point) as f32);
            }
            for y in [hi, top] {
                content.move_to(lo as f32, y as f32);
                content.line_to(((page.x - PAGE_MARGIN) * point) as f32, y as f32);
            }
            content.stroke();
            content.set_dash_pattern(Vec::<f32>::new(), 0.0);
            content.begin_text();
            content.set_font(Name(b"F1"), 8.0);
            content.next_line(lo as f32, (0.4 * PAGE_MARGIN * point) as f32);
            content.show(Str(format!(
                "{}: row {} of {}, column {} of {} (page {} of {}); tape along the dashed overlap lines",
                latin(&pattern.garment),
                row + 1,
                rows,
                column + 1,
                columns,
                k + 1,
                rows * columns
            )
            .as_bytes()));
            content.end_text();
            let (page_id, content_id) = pages[k];
            let mut p = pdf.page(page_id);
            p.media_box(Rect::new(0.0, 0.0, (page.x * point) as f32, (page.y * point) as f32));
            p.parent(tree);
            p.contents(content_id);
            p.resources().fonts().pair(Name(b"F1"), font);
            p.finish();
            pdf.stream(content_id, &content.finish());
        }
    }
    pdf.finish()
}

/// `text` with what Helvetica's standard encoding lacks replaced by '?'.
fn latin(text: &str) -> String {
    text.chars().map(|c| if c.is_ascii() && !c.is_ascii_control() { c } else { '?' }).collect()
}

/// The point half way along `chain` (by length) on `panel` and the outward normal there.
fn chain_middle(panel: &Panel, chain: &[u32]) -> Option<(DVec2, DVec2)> {
    let points: Vec<DVec2> = chain.iter().map(|&v| panel.flat[v as usize]).collect();
    let total: f64 = points.windows(2).map(|w| w[0].distance(w[1])).sum();
    let mut along = 0.0;
    for w in points.windows(2) {
        let l = w[0].distance(w[1]);
        if along + l >= 0.5 * total && l > 0.0 {
            let t = (0.5 * total - along) / l;
            let d = (w[1] - w[0]) / l;
            // rims run counter-clockwise around the panel: outward is to the right
            return Some((w[0].lerp(w[1], t), DVec2::new(d.y, -d.x)));
        }
        along += l;
    }
    None
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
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
