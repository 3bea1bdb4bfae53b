//! The sheet drawn: its marks (outlines, lines, text in sheet metres), written as one SVG in
//! millimetres and tiled on paper as a PDF at true scale.

use std::fmt::Write as _;

use glam::DVec2;

use super::{Panel, Pattern};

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
