//! The sheet's layout: every panel turned so its longest extent (its grain line) runs down the sheet,
//! its cutting line a seam allowance outside its rims, and the panels' boxes packed without overlap
//! with the 10 cm calibration square.
//!
//! Packing (measured on the shirt on the cow and on the fox in `docs/pattern/README.md`): `Rows`
//! (rows of a width 1.3 times the square root of the panels' area, tallest first: what the pattern
//! had first) against `Skyline` (bottom-left skyline packing of the boxes, tallest first, each box
//! upright or turned by 90 degrees, whichever ends lower; the sheet's width chosen among twelve from
//! the widest box to twice the square root of the boxes' area for the smallest sheet).

use glam::{DMat2, DVec2};

use super::{Panel, PatternOptions};

/// How the panels are laid out on the sheet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Packing {
    /// Rows, tallest panels first, none turned.
    Rows,
    /// A skyline packing, panels upright or turned by 90 degrees (the grain line turns with them).
    Skyline,
}

/// Turns each panel so its longest extent runs down the sheet, adds the cutting lines, and packs the
/// panels; returns the sheet's size and the calibration square's corner.
pub(super) fn lay_out(panels: &mut [Panel], options: &PatternOptions) -> (DVec2, DVec2) {
    for panel in panels.iter_mut() {
        // principal axis of the flat vertices, turned to the sheet's vertical
        let centre = panel.flat.iter().sum::<DVec2>() / panel.flat.len().max(1) as f64;
        let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
        for p in &panel.flat {
            let d = *p - centre;
            xx += d.x * d.x;
            xy += d.x * d.y;
            yy += d.y * d.y;
        }
        let axis_angle = 0.5 * (2.0 * xy).atan2(xx - yy);
        let turn = DMat2::from_angle(std::f64::consts::FRAC_PI_2 - axis_angle);
        for p in panel.flat.iter_mut() {
            *p = turn * (*p - centre);
        }
        panel.cut = panel.rims.iter().map(|rim| offset_outline(&rim.iter().map(|&v| panel.flat[v as usize]).collect::<Vec<_>>(), options.seam_allowance)).collect();
    }
    let boxes: Vec<(DVec2, DVec2)> = panels.iter().map(bounds).collect();
    // the calibration square is the first box
    let mut sizes: Vec<DVec2> = vec![DVec2::splat(0.1)];
    sizes.extend(boxes.iter().map(|(lo, hi)| *hi - *lo));
    let (places, sheet) = match options.packing {
        Packing::Rows => rows(&sizes, options.gap),
        Packing::Skyline => skyline_smallest(&sizes, options.gap),
    };
    for (k, panel) in panels.iter_mut().enumerate() {
        let (corner, turned) = places[k + 1];
        let (lo, hi) = boxes[k];
        // turned: (x, y) -> (hi.y - y, x - lo.x) keeps the box's corner at the origin
        let place = |p: DVec2| if turned { corner + DVec2::new(hi.y - p.y, p.x - lo.x) } else { corner + (p - lo) };
        for p in panel.flat.iter_mut().chain(panel.cut.iter_mut().flatten()) {
            *p = place(*p);
        }
        let size = if turned { DVec2::new(hi.y - lo.y, hi.x - lo.x) } else { hi - lo };
        panel.figures.width = size.x;
        panel.figures.height = size.y;
        panel.grain = if turned {
            let y = corner.y + 0.5 * size.y;
            [DVec2::new(corner.x + 0.2 * size.x, y), DVec2::new(corner.x + 0.8 * size.x, y)]
        } else {
            let x = corner.x + 0.5 * size.x;
            [DVec2::new(x, corner.y + 0.2 * size.y), DVec2::new(x, corner.y + 0.8 * size.y)]
        };
    }
    (sheet, places[0].0)
}

fn bounds(panel: &Panel) -> (DVec2, DVec2) {
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for p in panel.cut.iter().flatten().chain(panel.flat.iter()) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    (lo, hi)
}

/// Rows: the first box (the calibration square) first, then tallest first; per box its corner and
/// whether it is turned (never), and the sheet's size. A margin of `gap` all round.
fn rows(sizes: &[DVec2], gap: f64) -> (Vec<(DVec2, bool)>, DVec2) {
    let total: f64 = sizes[1..].iter().map(|s| s.x * s.y).sum();
    let widest = sizes.iter().map(|s| s.x).fold(0.1, f64::max);
    let row_width = widest.max(1.3 * total.sqrt()) + 2.0 * gap;
    let mut order: Vec<usize> = (1..sizes.len()).collect();
    order.sort_by(|&a, &b| sizes[b].y.total_cmp(&sizes[a].y).then(a.cmp(&b)));
    order.insert(0, 0);
    let mut places = vec![(DVec2::ZERO, false); sizes.len()];
    let (mut x, mut y, mut row_height, mut width) = (gap, gap, 0.0_f64, 0.0_f64);
    for k in order {
        let size = sizes[k];
        if x + size.x + gap > row_width && x > gap {
            y += row_height + gap;
            x = gap;
            row_height = 0.0;
        }
        places[k] = (DVec2::new(x, y), false);
        x += size.x + gap;
        width = width.max(x);
        row_height = row_height.max(size.y);
    }
    (places, DVec2::new(width + gap, y + row_height + gap))
}

/// The skyline packing of `sizes` at the sheet width of twelve tried that gives the smallest sheet.
fn skyline_smallest(sizes: &[DVec2], gap: f64) -> (Vec<(DVec2, bool)>, DVec2) {
    let total: f64 = sizes.iter().map(|s| (s.x + gap) * (s.y + gap)).sum();
    // every box fits across in one of its turns
    let narrowest = sizes.iter().map(|s| s.x.min(s.y)).fold(0.0, f64::max) + 3.0 * gap;
    let low = narrowest.max(0.8 * total.sqrt());
    let high = low.max(2.0 * total.sqrt());
    (0..12)
        .map(|k| skyline(sizes, gap, low + (high - low) * k as f64 / 11.0))
        .min_by(|a, b| (a.1.x * a.1.y).total_cmp(&(b.1.x * b.1.y)).then(a.1.y.total_cmp(&b.1.y)))
        .unwrap_or_else(|| rows(sizes, gap))
}

/// Bottom-left skyline packing in a sheet `width` wide (margins of `gap` included): the boxes
/// tallest first, each at the place along the skyline where its top ends lowest (then leftmost),
/// upright or turned.
fn skyline(sizes: &[DVec2], gap: f64, width: f64) -> (Vec<(DVec2, bool)>, DVec2) {
    // the skyline: (x, y) steps from left to right, each running to the next one's x (the last to
    // the sheet's inner right edge)
    let right = width - gap;
    let mut line: Vec<(f64, f64)> = vec![(gap, gap)];
    let mut order: Vec<usize> = (0..sizes.len()).collect();
    order.sort_by(|&a, &b| sizes[b].max_element().total_cmp(&sizes[a].max_element()).then(a.cmp(&b)));
    let mut places = vec![(DVec2::ZERO, false); sizes.len()];
    let mut bottom: f64 = gap;
    for k in order {
        let mut best: Option<(f64, f64, bool, DVec2)> = None;
        for turned in [false, true] {
            let size = if turned { DVec2::new(sizes[k].y, sizes[k].x) } else { sizes[k] };
            for i in 0..line.len() {
                let x = line[i].0;
                if x + size.x > right + 1e-12 {
                    break;
                }
                // the highest step under [x, x + size.x)
                let y = line[i..].iter().take_while(|s| s.0 < x + size.x + gap).map(|s| s.1).fold(0.0, f64::max);
                let top = y + size.y;
                if best.is_none_or(|b| (top, x) < (b.0, b.1)) {
                    best = Some((top, x, turned, DVec2::new(x, y)));
                }
            }
        }
        // a box wider than the sheet (not chosen by skyline_smallest) goes below everything
        let (top, _, turned, corner) = best.unwrap_or((bottom + sizes[k].y, gap, false, DVec2::new(gap, bottom)));
        places[k] = (corner, turned);
        bottom = bottom.max(top + gap);
        let size = if turned { DVec2::new(sizes[k].y, sizes[k].x) } else { sizes[k] };
        let (x0, x1) = (corner.x, corner.x + size.x + gap);
        // the step the box leaves where it ends
        let after = line.iter().rev().find(|s| s.0 <= x1).map_or(gap, |s| s.1);
        line.retain(|s| s.0 < x0 || s.0 > x1);
        line.push((x0, top + gap));
        if x1 < right && !line.iter().any(|s| s.0 == x1) {
            line.push((x1, after));
        }
        line.sort_by(|a, b| a.0.total_cmp(&b.0));
        line.dedup_by(|b, a| a.1 == b.1);
    }
    (places, DVec2::new(width, bottom))
}

/// `outline` (a loop, counter-clockwise around what it bounds) moved outward by `distance`, corners
/// mitred up to three times the distance.
fn offset_outline(outline: &[DVec2], distance: f64) -> Vec<DVec2> {
    let m = outline.len();
    (0..m)
        .map(|k| {
            let (prev, here, next) = (outline[(k + m - 1) % m], outline[k], outline[(k + 1) % m]);
            let out = |a: DVec2, b: DVec2| {
                let d = (b - a).normalize_or_zero();
                DVec2::new(d.y, -d.x)
            };
            let (n1, n2) = (out(prev, here), out(here, next));
            let sum = n1 + n2;
            let denominator = 1.0 + n1.dot(n2);
            let miter = if denominator > 1e-6 { sum * (distance / denominator) } else { n1 * distance };
            here + miter.clamp_length_max(3.0 * distance)
        })
        .collect()
}
