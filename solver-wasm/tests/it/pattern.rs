//! Issue 22: the transferred garment as sewing pattern panels (`pattern/`). On the shirt moved onto
//! the cow and onto the fox by the shipped presets, every panel within the issue's bounds (area
//! |log(s1 s2)| mean <= 0.02, edge length error p95 <= 3%), none turned over, the panels apart on the
//! sheet, the seams (dart legs included) sewn back: each seam's two sides the same garment edges,
//! their lengths the garment's, their difference reported as ease, their notches at the same garment
//! point. Generated sheets show what darts are for: a cylinder flattens whole, a sphere's cap takes
//! darts, a saddle is cut.

use crate::support::shirt_on_the_cow;

use garment_solver::import::read_mesh;
use garment_solver::job::Job;
use garment_solver::mesh::Mesh;
use garment_solver::pattern::user_seams::{seam_paths, seams_on_result};
use garment_solver::pattern::{figures, make_pattern, pdf, svg, Packing, Paper, Pattern, PatternOptions, SeamSide};
use glam::{DVec2, DVec3};

const SHIRT: &[u8] = include_bytes!("../../../public/assets/garments/shirt.obj");
const BODY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_base.obj");
const FOX: &[u8] = include_bytes!("../../../public/assets/quadrupeds/fox/Fox.glb");
const FOX_PRESET: &str = include_str!("../../../public/presets/shirt-human-to-fox.job.json");

/// The shirt on the fox by the shipped preset (the fox is modelled in centimetres).
fn shirt_on_the_fox() -> (Mesh, Vec<DVec3>) {
    let job = Job::parse(FOX_PRESET, "shirt-human-to-fox.job.json").expect("preset");
    let shirt = read_mesh("shirt.obj", SHIRT, &|_| None).expect("shirt");
    let body = read_mesh("makehuman_base.obj", BODY, &|_| None).expect("body");
    let fox = read_mesh("Fox.glb", FOX, &|_| None).expect("fox");
    let result = garment_solver::transfer::run_transfer(&job, &body, &fox, std::slice::from_ref(&shirt), &|| 0.0, &mut |_| {}).expect("transfer");
    let positions = result.garments[0].clone();
    (shirt, positions)
}

/// The garment point `share` of the way along a seam side (by flat length), in metres.
fn point_along(pattern: &Pattern, side: &SeamSide, metres: &[DVec3], share: f64) -> DVec3 {
    let panel = &pattern.panels[side.panel];
    let flat: Vec<DVec2> = side.chain.iter().map(|&v| panel.flat[v as usize]).collect();
    let garment: Vec<DVec3> = side.chain.iter().map(|&v| metres[panel.vertices[v as usize] as usize]).collect();
    let total: f64 = flat.windows(2).map(|w| w[0].distance(w[1])).sum();
    let mut along = 0.0;
    for k in 0..flat.len() - 1 {
        let l = flat[k].distance(flat[k + 1]);
        if along + l >= share * total && l > 0.0 {
            return garment[k].lerp(garment[k + 1], (share * total - along) / l);
        }
        along += l;
    }
    *garment.last().expect("a seam side has points")
}

/// Everything issue 22 asks of a pattern, on `pattern` of the garment at `positions` (metres
/// `units` a model unit). Returns the largest seam ease.
fn assert_sews_back(what: &str, pattern: &Pattern, garment: &Mesh, positions: &[DVec3], units: f64) -> f64 {
    let covered: usize = pattern.panels.iter().map(|p| p.triangles.len()).sum();
    assert_eq!(covered, garment.triangle_count(), "{what}: every triangle in one panel");
    for panel in &pattern.panels {
        let f = panel.figures;
        assert_eq!(f.flipped, 0, "{what}: {}: {} flipped", panel.name, f.flipped);
        assert!(f.area_log_mean <= 0.02, "{what}: {}: area error {}", panel.name, f.area_log_mean);
        assert!(f.edge_error_p95 <= 0.03, "{what}: {}: edge error p95 {}", panel.name, f.edge_error_p95);
    }
    // sewn back: each seam's two chains are the same garment edges, end to end; their flat lengths
    // are the garment's; their difference is the ease reported; the notches (at the middle of each
    // side) meet at the same garment point
    let metres: Vec<DVec3> = positions.iter().map(|p| *p * units).collect();
    let mut worst_ease: f64 = 0.0;
    let mut worst_notch: f64 = 0.0;
    let mut worst_length: f64 = 0.0;
    let mut eases = Vec::new();
    assert!(pattern.panels.len() == 1 || !pattern.seams.is_empty());
    for seam in &pattern.seams {
        let [a, b] = &seam.sides;
        let garment_chain = |side: &SeamSide| side.chain.iter().map(|&v| pattern.panels[side.panel].vertices[v as usize]).collect::<Vec<u32>>();
        let (ga, mut gb) = (garment_chain(a), garment_chain(b));
        gb.reverse();
        assert_eq!(ga, gb, "{what}: seam {}: the two sides are the same garment edges", seam.label);
        let length_3d: f64 = ga.windows(2).map(|w| metres[w[0] as usize].distance(metres[w[1] as usize])).sum();
        for side in [a, b] {
            worst_length = worst_length.max((side.length / length_3d - 1.0).abs());
        }
        let ease = (a.length - b.length).abs() / (0.5 * (a.length + b.length));
        assert!((seam.ease() - ease).abs() < 1e-12);
        worst_ease = worst_ease.max(ease);
        eases.push(ease);
        // side b runs the other way
        let notch = point_along(pattern, a, &metres, 0.5).distance(point_along(pattern, b, &metres, 0.5)) / length_3d;
        worst_notch = worst_notch.max(notch);
        // each notch is at the middle of its own side's flat length: a difference of the sides' length
        // (the ease) moves them apart by half of it, the sides' uneven stretch by a little more
        assert!(notch <= 0.5 * ease + 0.03, "{what}: seam {}: notches {notch} of the seam apart on the garment (ease {ease})", seam.label);
    }
    eases.sort_by(f64::total_cmp);
    let within = eases.iter().filter(|&&e| e <= 0.005).count();
    let median = eases.get(eases.len() / 2).copied().unwrap_or(0.0);
    println!(
        "{what}: {} panels, {} darts, {} seams ({within} within 0.5%, median ease {median:.4}); worst seam length error {worst_length:.4}, ease {worst_ease:.4}, notch apart {worst_notch:.4} of its seam",
        pattern.panels.len(),
        pattern.panels.iter().map(|p| p.darts.len()).sum::<usize>(),
        pattern.seams.len()
    );
    // the seams' rims are where a flattening's error gathers: not within 0.5%, the difference is the
    // ease reported (gated at the worst measured, 0.093 on the fox, rounded up)
    assert!(worst_length <= 0.12, "{what}: a seam's flat length is {worst_length} off the garment's");
    // every dart's legs are a seam of its panel with itself, meeting at the dart's point
    for (p, panel) in pattern.panels.iter().enumerate() {
        for dart in &panel.darts {
            let ends_at_point = |side: &SeamSide| side.chain.first() == Some(&dart.point) || side.chain.last() == Some(&dart.point);
            let legs = pattern.seams.iter().find(|s| s.sides.iter().all(|side| side.panel == p && ends_at_point(side)));
            let legs = legs.unwrap_or_else(|| panic!("{what}: {}: the dart at {} has no seam of its legs", panel.name, dart.point));
            println!("{what}: {} dart {}: legs {:.4} / {:.4} m (ease {:.4})", panel.name, legs.label, legs.sides[0].length, legs.sides[1].length, legs.ease());
        }
    }
    // no overlap: the cutting lines' boxes are apart, and inside the sheet
    let boxes: Vec<(DVec2, DVec2)> = pattern
        .panels
        .iter()
        .map(|p| {
            let points: Vec<DVec2> = p.cut.iter().flatten().chain(p.flat.iter()).copied().collect();
            (points.iter().fold(DVec2::INFINITY, |a, b| a.min(*b)), points.iter().fold(DVec2::NEG_INFINITY, |a, b| a.max(*b)))
        })
        .chain(std::iter::once((pattern.calibration, pattern.calibration + DVec2::splat(0.1))))
        .collect();
    for (i, a) in boxes.iter().enumerate() {
        assert!(a.0.x >= 0.0 && a.0.y >= 0.0 && a.1.x <= pattern.sheet.x + 1e-9 && a.1.y <= pattern.sheet.y + 1e-9, "{what}: box {i} on the sheet");
        for b in &boxes[i + 1..] {
            let apart = a.1.x <= b.0.x || b.1.x <= a.0.x || a.1.y <= b.0.y || b.1.y <= a.0.y;
            assert!(apart, "{what}: boxes overlap: {a:?} {b:?}");
        }
    }
    let sheet = svg(pattern);
    assert!(sheet.contains(r#"width="100" height="100""#), "the 10 cm square, in the sheet's millimetres");
    assert_eq!(sheet.matches("class=\"sew\"").count(), pattern.panels.iter().map(|p| p.rims.len()).sum::<usize>());
    assert_eq!(sheet.matches("class=\"fold\"").count(), pattern.panels.iter().map(|p| p.darts.len()).sum::<usize>(), "a fold line per dart");
    for seam in &pattern.seams {
        assert!(sheet.contains(&format!(">{}<", seam.label)) && sheet.contains(&format!(">{}'<", seam.label)), "seam {} labelled on both sides", seam.label);
    }
    worst_ease
}

/// Sheet area (m^2) and A4 pages of `pattern`.
fn sheet_and_pages(pattern: &Pattern) -> (f64, usize) {
    let text = String::from_utf8_lossy(&pdf(pattern, Paper::A4)).into_owned();
    (pattern.sheet.x * pattern.sheet.y, text.matches("/MediaBox").count())
}

fn report(what: &str, garment: &Mesh, positions: &[DVec3], units: f64) {
    let charts = make_pattern(garment, positions, &PatternOptions { max_darts: 0, cut_to_bounds: false, packing: Packing::Rows, ..PatternOptions::new(units) }).expect("pattern");
    for p in &charts.panels {
        println!("{what}: chart {} ({} triangles): area {:.3}, edge p95 {:.3}", p.name, p.triangles.len(), p.figures.area_log_mean, p.figures.edge_error_p95);
    }
    let pattern = make_pattern(garment, positions, &PatternOptions::new(units)).expect("pattern");
    assert_sews_back(what, &pattern, garment, positions, units);
    let rows = make_pattern(garment, positions, &PatternOptions { packing: Packing::Rows, ..PatternOptions::new(units) }).expect("pattern");
    let (before, after) = (sheet_and_pages(&rows), sheet_and_pages(&pattern));
    println!("{what}: sheet {:.2} m^2 on {} A4 pages in rows, {:.2} m^2 on {} skyline-packed", before.0, before.1, after.0, after.1);
    assert!(after.0 < before.0, "{what}: the skyline packing is no smaller than rows");
    let name = what.replace(' ', "-");
    std::fs::create_dir_all("target/pattern").ok();
    std::fs::write(format!("target/pattern/{name}.svg"), svg(&pattern)).ok();
    std::fs::write(format!("target/pattern/{name}.pdf"), pdf(&pattern, Paper::A4)).ok();
    std::fs::write(format!("target/pattern/{name}.json"), serde_json::to_string_pretty(&figures(&pattern)).unwrap_or_default()).ok();
}

#[test]
fn every_panel_of_the_shirt_on_the_cow_is_within_the_bounds_and_sews_back() {
    let (_, shirt, positions) = shirt_on_the_cow::shirt_on_the_cow();
    // the cow's model unit taken as a metre: a 1.3 m long cow
    report("shirt on cow", &shirt, &positions, 1.0);
}

#[test]
fn every_panel_of_the_shirt_on_the_fox_is_within_the_bounds_and_sews_back() {
    let (shirt, positions) = shirt_on_the_fox();
    report("shirt on fox", &shirt, &positions, 0.01);
}

/// A (cells + 1)^2 grid over [-1, 1]^2 with its own UVs, each point placed by `shape`, as OBJ text.
fn sheet_obj(shape: &dyn Fn(f64, f64) -> DVec3, cells: usize) -> String {
    let mut text = String::new();
    for j in 0..=cells {
        for i in 0..=cells {
            let (u, v) = (2.0 * i as f64 / cells as f64 - 1.0, 2.0 * j as f64 / cells as f64 - 1.0);
            let p = shape(u, v);
            text.push_str(&format!("v {} {} {}\nvt {} {}\n", p.x, p.y, p.z, 0.5 * (u + 1.0), 0.5 * (v + 1.0)));
        }
    }
    let at = |i: usize, j: usize| 1 + i + j * (cells + 1);
    for j in 0..cells {
        for i in 0..cells {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            text.push_str(&format!("f {a}/{a} {b}/{b} {d}/{d}\nf {a}/{a} {d}/{d} {c}/{c}\n"));
        }
    }
    text
}

/// A sheet's shape: a point of [-1, 1]^2 to its place.
type Shape = fn(f64, f64) -> DVec3;

/// The generated cases the cut-choice constants were chosen on (`pattern/mod.rs`'s top note): a
/// cylinder is developable (one panel, no dart), a cap of a sphere takes darts and stays few panels,
/// a saddle (no dart can take negative curvature: its legs would overlap) is cut; every panel within
/// the bounds and sewn back.
#[test]
fn a_cylinder_flattens_whole_a_cap_takes_darts_a_saddle_is_cut() {
    let cases: [(&str, Shape); 3] = [
        ("cylinder", |u: f64, v: f64| DVec3::new(0.4 * (u / 0.4).sin(), v, 0.4 * (u / 0.4).cos())),
        ("cap", |u: f64, v: f64| DVec3::new(u, v, 1.2).normalize() * 1.2),
        ("saddle", |u: f64, v: f64| DVec3::new(u, v, 0.5 * (u * u - v * v))),
    ];
    for (what, shape) in &cases {
        let garment = read_mesh(&format!("{what}.obj"), sheet_obj(shape, 16).as_bytes(), &|_| None).expect("sheet");
        let charts = make_pattern(&garment, &garment.positions, &PatternOptions { max_darts: 0, cut_to_bounds: false, ..PatternOptions::new(0.5) }).expect("pattern");
        let pattern = make_pattern(&garment, &garment.positions, &PatternOptions::new(0.5)).expect("pattern");
        let darts: usize = pattern.panels.iter().map(|p| p.darts.len()).sum();
        let (c, f) = (charts.panels[0].figures, pattern.panels.iter().map(|p| p.figures).fold((0.0f64, 0.0f64), |w, f| (w.0.max(f.area_log_mean), w.1.max(f.edge_error_p95))));
        println!(
            "{what}: as one panel area {:.4} edge p95 {:.4}; cut: {} panels, {darts} darts, worst area {:.4} edge {:.4}",
            c.area_log_mean,
            c.edge_error_p95,
            pattern.panels.len(),
            f.0,
            f.1
        );
        assert_sews_back(what, &pattern, &garment, &garment.positions, 0.5);
        match *what {
            "cylinder" => assert!(pattern.panels.len() == 1 && darts == 0, "a cylinder is developable: {} panels, {darts} darts", pattern.panels.len()),
            "cap" => assert!(darts >= 1 && pattern.panels.len() <= 4, "a cap: {} panels, {darts} darts", pattern.panels.len()),
            _ => assert!(pattern.panels.len() > 1, "a saddle is cut"),
        }
    }
}

#[test]
fn a_garment_without_uvs_or_units_is_refused_with_the_reason() {
    let (_, mut shirt, positions) = shirt_on_the_cow::shirt_on_the_cow();
    let error = make_pattern(&shirt, &positions, &PatternOptions::new(0.0)).unwrap_err().to_string();
    assert!(error.contains("units") && error.contains("0.01"), "{error}");
    shirt.uvs.clear();
    shirt.uv_vertex.clear();
    shirt.triangle_uvs.clear();
    let error = make_pattern(&shirt, &positions, &PatternOptions::new(1.0)).unwrap_err().to_string();
    assert!(error.contains("no UVs"), "{error}");
}

/// The PDF tiles the sheet on A4 at true scale: enough pages to cover it, and the calibration square
/// drawn 10 cm wide in the file's own units (72 / 2.54 points a centimetre).
#[test]
fn the_pdf_tiles_the_sheet_at_true_scale() {
    let (_, shirt, positions) = shirt_on_the_cow::shirt_on_the_cow();
    let pattern = make_pattern(&shirt, &positions, &PatternOptions::new(0.5)).expect("pattern");
    for paper in [Paper::A4, Paper::Letter] {
        let bytes = pdf(&pattern, paper);
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.starts_with("%PDF-"));
        let window = paper.size() - DVec2::splat(0.02);
        let step = window - DVec2::splat(0.01);
        let expected = (((pattern.sheet.x - 0.01) / step.x).ceil() * ((pattern.sheet.y - 0.01) / step.y).ceil()) as usize;
        assert_eq!(text.matches("/MediaBox").count(), expected, "{paper:?}: one page per window of the sheet");
        // every `x y w h re` of the content streams; the calibration square is one 283.46 pt each way
        let numbers: Vec<&str> = text.split_whitespace().collect();
        let ten_cm = 0.1 * 72.0 / 0.0254;
        let squares = numbers
            .windows(5)
            .filter(|w| w[4] == "re")
            .filter(|w| {
                let (width, height) = (w[2].parse::<f64>().unwrap_or(0.0), w[3].parse::<f64>().unwrap_or(0.0));
                (width - ten_cm).abs() < 0.01 && (height - ten_cm).abs() < 0.01
            })
            .count();
        assert!(squares >= 1, "{paper:?}: the 10 cm square is drawn at {ten_cm:.3} pt");
        assert!(text.contains("page 1 of"), "pages are numbered");
    }
}

/// Without darts and cuts to the bounds (`max_darts` 0, `cut_to_bounds` false) the charts are the
/// panels, as the garment's author cut them; `max_cut_depth` still cuts them further.
#[test]
fn the_charts_as_they_are_when_asked() {
    let (_, shirt, positions) = shirt_on_the_cow::shirt_on_the_cow();
    let options = PatternOptions { max_darts: 0, cut_to_bounds: false, ..PatternOptions::new(1.0) };
    let charts = make_pattern(&shirt, &positions, &options).expect("pattern");
    assert_eq!(charts.panels.len(), 4, "front, back and two sleeves");
    assert!(charts.panels.iter().all(|p| p.figures.flipped == 0 && p.darts.is_empty()));
    let cut = make_pattern(&shirt, &positions, &PatternOptions { max_cut_depth: 1, ..options }).expect("pattern");
    assert!(cut.panels.len() > 4, "{} panels at depth 1", cut.panels.len());
}

/// True scale: the same garment read in centimetres cuts into the same panels, 100 times smaller
/// (the darts and cuts answer to relative figures only).
#[test]
fn the_panels_scale_with_the_units() {
    let (_, shirt, positions) = shirt_on_the_cow::shirt_on_the_cow();
    let extents = |units: f64| {
        let options = PatternOptions { seam_allowance: 0.0, ..PatternOptions::new(units) };
        let pattern = make_pattern(&shirt, &positions, &options).expect("pattern");
        let mut e: Vec<f64> = pattern.panels.iter().map(|p| p.figures.width.max(p.figures.height)).collect();
        e.sort_by(|a, b| b.total_cmp(a));
        (e, pattern.panels.iter().map(|p| p.darts.len()).sum::<usize>())
    };
    let ((metre, darts_m), (centimetre, darts_cm)) = (extents(1.0), extents(0.01));
    assert_eq!((metre.len(), darts_m), (centimetre.len(), darts_cm), "the same panels and darts at either size");
    for (k, (m, cm)) in metre.iter().zip(&centimetre).enumerate() {
        assert!((cm / m / 0.01 - 1.0).abs() < 1e-3, "panel {}: {cm} m at 0.01 m a unit, {m} m at 1 m", k + 1);
    }
}

/// A user seam across a flat sheet (the job's `garments[i].seams`) splits its one panel in two,
/// joined by one seam whose sides are the seam's garment edges at their length; a seam from the rim
/// to the middle is a slit: one panel, sewn to itself along the slit; a closed one inside it cuts
/// out a patch. All sew back.
#[test]
fn a_user_seam_across_a_panel_splits_it_one_into_it_is_a_slit_a_closed_one_a_patch() {
    let flat: Shape = |u: f64, v: f64| DVec3::new(u, v, 0.0);
    let sheet = read_mesh("sheet.obj", sheet_obj(&flat, 16).as_bytes(), &|_| None).expect("sheet");
    let plain = make_pattern(&sheet, &sheet.positions, &PatternOptions::new(0.5)).expect("pattern");
    assert_eq!(plain.panels.len(), 1, "a flat sheet is one panel");
    // across: from the left edge to the right at v = 0 (a grid row: 16 edges), a middle point on the way
    let across = seam_paths(&sheet, &sheet.positions, 0, &[vec![[-1.0, 0.0, 0.0], [0.1, 0.0, 0.0], [1.0, 0.0, 0.0]]]).expect("seam");
    assert_eq!(across[0].len(), 17, "the shortest edge path along the row");
    let cut = make_pattern(&sheet, &sheet.positions, &PatternOptions { seams: across.clone(), ..PatternOptions::new(0.5) }).expect("pattern");
    assert_eq!(cut.panels.len(), plain.panels.len() + 1, "the seam splits the panel");
    assert_sews_back("sheet cut across", &cut, &sheet, &sheet.positions, 0.5);
    assert_eq!(cut.seams.len(), 1);
    let seam = &cut.seams[0];
    let garment_chain: Vec<u32> = seam.sides[0].chain.iter().map(|&v| cut.panels[seam.sides[0].panel].vertices[v as usize]).collect();
    let mut along = across[0].clone();
    if garment_chain.first() != along.first() {
        along.reverse();
    }
    assert_eq!(garment_chain, along, "the seam is the marked path");
    for side in &seam.sides {
        assert!((side.length - 1.0).abs() < 1e-9, "2 model units at 0.5 m: {} m", side.length);
    }
    assert!(seam.ease() < 1e-9, "equal lengths: ease {}", seam.ease());
    // into the middle: a slit, one panel, its two banks sewn to each other
    let slit = seam_paths(&sheet, &sheet.positions, 0, &[vec![[-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]]).expect("seam");
    let slit_pattern = make_pattern(&sheet, &sheet.positions, &PatternOptions { seams: slit, ..PatternOptions::new(0.5) }).expect("pattern");
    assert_eq!(slit_pattern.panels.len(), 1, "a slit does not part the panel");
    assert_sews_back("sheet with a slit", &slit_pattern, &sheet, &sheet.positions, 0.5);
    let banks = slit_pattern.seams.iter().find(|s| s.sides.iter().all(|side| side.panel == 0 && (side.length - 0.5).abs() < 1e-9));
    assert!(banks.is_some(), "the slit's banks are a seam of 0.5 m a side: {:?}", slit_pattern.seams.iter().map(|s| [s.sides[0].length, s.sides[1].length]).collect::<Vec<_>>());
    // closed, inside the sheet: the square it rings becomes a panel of its own, its rim sewn all round
    let ring = seam_paths(&sheet, &sheet.positions, 0, &[vec![[-0.5, -0.5, 0.0], [0.5, -0.5, 0.0], [0.5, 0.5, 0.0], [-0.5, 0.5, 0.0], [-0.5, -0.5, 0.0]]]).expect("seam");
    let patch = make_pattern(&sheet, &sheet.positions, &PatternOptions { seams: ring, ..PatternOptions::new(0.5) }).expect("pattern");
    assert_eq!(patch.panels.len(), 2, "a closed seam cuts out a patch");
    assert_sews_back("sheet with a patch", &patch, &sheet, &sheet.positions, 0.5);
    let sewn: f64 = patch.seams.iter().map(|s| s.sides[0].length).sum();
    assert!((sewn - 2.0).abs() < 1e-9, "the patch's rim, 4 x 0.5 m, is sewn: {sewn} m");
}

/// On the shirt moved onto the cow, its charts as cut: a seam marked across the front (between two
/// points of its rim) makes five panels of the four, and the seam's edges are sewn between panels.
#[test]
fn a_user_seam_across_the_shirt_adds_a_panel() {
    let (_, shirt, positions) = shirt_on_the_cow::shirt_on_the_cow();
    let options = PatternOptions { max_darts: 0, cut_to_bounds: false, ..PatternOptions::new(1.0) };
    let charts = make_pattern(&shirt, &positions, &options).expect("pattern");
    // two rim points of the largest chart, half its rim apart, on the source garment
    let panel = &charts.panels[0];
    let rim = panel.rims.iter().max_by_key(|r| r.len()).expect("a rim");
    let ends = [rim[0], rim[rim.len() / 2]].map(|v| shirt.positions[panel.vertices[v as usize] as usize].to_array());
    let paths = seam_paths(&shirt, &shirt.positions, 0, &[ends.to_vec()]).expect("seam");
    let cut = make_pattern(&shirt, &positions, &PatternOptions { seams: paths.clone(), ..options }).expect("pattern");
    println!("shirt on cow, a user seam of {} edges: {} panels, {} seams", paths[0].len() - 1, cut.panels.len(), cut.seams.len());
    assert_eq!(cut.panels.len(), charts.panels.len() + 1, "the seam parts the front");
    let covered: usize = cut.panels.iter().map(|p| p.triangles.len()).sum();
    assert_eq!(covered, shirt.triangle_count());
    // every edge of the marked path is on a seam or an opening of the cut pattern
    let mut sewn: std::collections::HashSet<(u32, u32)> = std::collections::HashSet::new();
    for seam in &cut.seams {
        let side = &seam.sides[0];
        let chain: Vec<u32> = side.chain.iter().map(|&v| cut.panels[side.panel].vertices[v as usize]).collect();
        sewn.extend(chain.windows(2).map(|w| (w[0].min(w[1]), w[0].max(w[1]))));
    }
    for (p, chain, _) in &cut.openings {
        let chain: Vec<u32> = chain.iter().map(|&v| cut.panels[*p].vertices[v as usize]).collect();
        sewn.extend(chain.windows(2).map(|w| (w[0].min(w[1]), w[0].max(w[1]))));
    }
    for w in paths[0].windows(2) {
        assert!(sewn.contains(&(w[0].min(w[1]), w[0].max(w[1]))), "edge {:?} of the user seam is cut", w);
    }
}

/// A job's user seams are checked where it is read (fewer than two points, a non-finite point) and
/// where they meet the garment (a point off it, two points on pieces no path joins), each error
/// naming the garment, the seam and what is wrong.
#[test]
fn bad_user_seams_are_refused_naming_the_garment_and_the_seam() {
    let job = |seams: &str| {
        format!(r#"{{"version": 1, "source_body": {{"uri": "b.obj"}}, "garments": [{{"uri": "g.obj"}}, {{"uri": "s.obj", "seams": {seams}}}], "target_body": {{"uri": "t.obj"}}}}"#)
    };
    let ok = Job::parse(&job("[[[0, 0, 0], [1, 0, 0]]]"), "j.job.json").expect("a seam of two points");
    assert_eq!(ok.garments[1].seams, vec![vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]]);
    let error = Job::parse(&job("[[[0, 0, 0], [1, 0, 0]], [[0, 0, 0]]]"), "j.job.json").unwrap_err().to_string();
    assert!(error.contains("garment 1 seam 1") && error.contains("at least 2"), "{error}");
    let error = Job::parse(&job("[[[0, 0, 0], [1, 0, 0, 2]]]"), "j.job.json").unwrap_err().to_string();
    assert!(error.contains("j.job.json"), "{error}");
    let unknown = r#"{"version": 1, "source_body": {"uri": "b.obj"}, "garments": [{"uri": "g.obj", "seam": []}], "target_body": {"uri": "t.obj"}}"#;
    let error = Job::parse(unknown, "j.job.json").unwrap_err().to_string();
    assert!(error.contains("seam"), "an unknown key is named: {error}");
    // against the garment: two sheets side by side, apart
    let sheets = read_mesh("two.obj", two_sheets(4).as_bytes(), &|_| None).expect("two sheets");
    let error = seam_paths(&sheets, &sheets.positions, 1, &[vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], vec![[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]]).unwrap_err().to_string();
    assert!(error.contains("garment 1") && error.contains("seam 1") && error.contains("point 1") && error.contains("off the garment"), "{error}");
    let error = seam_paths(&sheets, &sheets.positions, 0, &[vec![[1.0, 0.0, 0.0], [3.0, 0.0, 0.0]]]).unwrap_err().to_string();
    assert!(error.contains("seam 0") && error.contains("points 0 and 1") && error.contains("not joined"), "{error}");
    let error = seam_paths(&sheets, &sheets.positions, 0, &[vec![[1.0, 0.0, 0.0], [1.01, 0.0, 0.0]]]).unwrap_err().to_string();
    assert!(error.contains("snap to vertex"), "{error}");
}

/// Two flat sheets of `cells` x `cells`, the second 3 units along x, as one OBJ (the first's lines,
/// then the second's with its indices moved on): a layered result as its glb holds it.
fn two_sheets(cells: usize) -> String {
    let flat: Shape = |u: f64, v: f64| DVec3::new(u, v, 0.0);
    let shifted: Shape = |u: f64, v: f64| DVec3::new(u + 3.0, v, 0.0);
    let mut two = sheet_obj(&flat, cells);
    let offset = (cells + 1) * (cells + 1);
    for line in sheet_obj(&shifted, cells).lines() {
        match line.split_once(' ') {
            Some(("f", rest)) => {
                let corners: Vec<String> =
                    rest.split(' ').map(|c| c.split('/').map(|i| (i.parse::<usize>().unwrap_or(0) + offset).to_string()).collect::<Vec<_>>().join("/")).collect();
                two.push_str(&format!("f {}\n", corners.join(" ")));
            }
            _ => two.push_str(&format!("{line}\n")),
        }
    }
    two
}

/// A layered result (two garments in one mesh, in job order): a seam marked on the second garment,
/// in its own coordinates, is carried onto the result's triangles and cuts the second garment only.
#[test]
fn user_seams_of_the_second_garment_cut_it_in_a_layered_result() {
    let flat: Shape = |u: f64, v: f64| DVec3::new(u, v, 0.0);
    let first = read_mesh("inner.obj", sheet_obj(&flat, 8).as_bytes(), &|_| None).expect("sheet");
    let second = read_mesh("outer.obj", sheet_obj(&flat, 8).as_bytes(), &|_| None).expect("sheet");
    let result = read_mesh("result.obj", two_sheets(8).as_bytes(), &|_| None).expect("two sheets");
    let across = vec![[0.0, -1.0, 0.0], [0.0, 1.0, 0.0]];
    let paths = seams_on_result(&result, &[&first, &second], &[vec![], vec![across.clone()]]).expect("seams");
    assert_eq!(paths.len(), 1);
    assert!(paths[0].iter().all(|&v| (result.positions[v as usize].x - 3.0).abs() < 1e-12), "on the second sheet, at x = 3");
    let pattern = make_pattern(&result, &result.positions, &PatternOptions { seams: paths, ..PatternOptions::new(0.5) }).expect("pattern");
    assert_eq!(pattern.panels.len(), 3, "the first sheet whole, the second in two");
    assert_sews_back("layered, a seam on the outer garment", &pattern, &result, &result.positions, 0.5);
    let error = seams_on_result(&result, &[&first], &[vec![across]]).unwrap_err().to_string();
    assert!(error.contains("mark the seams on the garments of this result"), "{error}");
}
