//! Issue 18, live marker editing: a run kept for edits previews a marker's move from its stages (the
//! body moved by the markers-only system's factor, the garments' shape transfer and fitting solved
//! again). On the shirt-to-cow preset: the unmoved preview is the run's result; a moved marker's
//! preview has its vertex on the new target, leaves the body beyond its region where it was, and
//! comes nearer the full transfer of the moved job than the unmoved result does, on the shirt and on
//! the body near the marker; a job changed in more than its markers' targets is refused with the reason.

use garment_solver::error::Error;
use garment_solver::import::read_mesh;
use garment_solver::job::Job;
use garment_solver::mesh::Mesh;
use garment_solver::pipeline::preview_job_file;
use garment_solver::transfer::{job_context, TransferResult, TransferSession};
use glam::DVec3;
use wasm_bindgen_test::wasm_bindgen_test;

const SHIRT: &[u8] = include_bytes!("../../../public/assets/garments/shirt.obj");
const BODY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_base.obj");
const COW: &[u8] = include_bytes!("../../../public/assets/quadrupeds/spot/spot.obj");
const PRESET: &str = include_str!("../../../public/presets/shirt-human-to-cow.job.json");

fn load(name: &str, bytes: &[u8]) -> Mesh {
    read_mesh(name, bytes, &|_| None).unwrap_or_else(|e| panic!("{e}"))
}

fn run(session: &mut TransferSession, job: &Job, body: &Mesh, cow: &Mesh, shirt: &Mesh) -> TransferResult {
    session.run(job, body, cow, std::slice::from_ref(shirt), &job_context(job, body), &|| 0.0, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"))
}

fn mean_distance(a: &[DVec3], b: &[DVec3]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p.distance(*q)).sum::<f64>() / a.len() as f64
}

/// The preset's marker nearest the shirt's centroid on the cow (a marker the garment covers, chosen
/// by rule), and a point on the cow's surface `step` away from it, across the body's long axis.
fn moved_marker(job: &Job, cow: &Mesh, shirt_on_cow: &[DVec3], step: f64) -> (usize, [f64; 3]) {
    let centroid = shirt_on_cow.iter().sum::<DVec3>() / shirt_on_cow.len() as f64;
    let target = |k: usize| DVec3::from_array(job.markers[k].target.expect("preset markers have targets"));
    let k = (0..job.markers.len()).min_by(|&a, &b| target(a).distance(centroid).total_cmp(&target(b).distance(centroid))).expect("markers");
    let bvh = garment_solver::bvh::Bvh::new(cow);
    let at = bvh.closest_point(target(k)).expect("cow surface");
    let normal = cow.face_normals()[at.point.face as usize];
    // across the cow's longest bounding-box axis and along its surface
    let (lo, hi) = cow.positions.iter().fold((DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let extent = hi - lo;
    let long = if extent.x >= extent.y && extent.x >= extent.z {
        DVec3::X
    } else if extent.y >= extent.z {
        DVec3::Y
    } else {
        DVec3::Z
    };
    let across = normal.cross(long).normalize();
    let moved = bvh.closest_point(at.position + across * step).expect("cow surface").position;
    (k, moved.to_array())
}

#[wasm_bindgen_test(unsupported = test)]
fn a_moved_marker_previews_near_the_full_transfer_and_the_unmoved_preview_is_the_result() {
    let job = Job::parse(PRESET, "shirt-human-to-cow.job.json").unwrap_or_else(|e| panic!("{e}"));
    let (body, cow, shirt) = (load("makehuman_base.obj", BODY), load("spot.obj", COW), load("shirt.obj", SHIRT));
    let d = cow.diagonal();
    let mut session = TransferSession::new();
    session.keep_for_marker_edits();
    let before = run(&mut session, &job, &body, &cow, &shirt);
    let edits = session.edits().expect("a run kept for edits leaves its state");

    let same = edits.preview(&job, &|| 0.0).unwrap_or_else(|e| panic!("{e}"));
    let unmoved = mean_distance(&same.garments[0], &before.garments[0]) / d;
    println!("unmoved preview: mean distance to the result {unmoved:.2e} D");
    assert!(unmoved < 1e-9, "the preview of the unmoved job is not the result: {unmoved:e} D");
    assert_eq!(same.body, before.deformed_body);

    let (k, moved_to) = moved_marker(&job, &cow, &before.garments[0], 0.04 * d);
    let mut moved = job.clone();
    moved.markers[k].target = Some(moved_to);
    let preview = edits.preview(&moved, &|| 0.0).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(preview.report["markers_moved"], serde_json::json!([k]));
    let vertex = preview.report["body"]["displaced"].as_u64().expect("displaced count");
    assert!(vertex > 0, "nothing moved: {}", preview.report);

    let after = run(&mut TransferSession::new(), &moved, &body, &cow, &shirt);
    let stale = mean_distance(&before.garments[0], &after.garments[0]) / d;
    let previewed = mean_distance(&preview.garments[0], &after.garments[0]) / d;
    let body_stale = mean_distance(&before.deformed_body, &after.deformed_body) / d;
    let body_previewed = mean_distance(&preview.body, &after.deformed_body) / d;
    println!(
        "marker {k} moved 4% D: shirt from the full transfer {previewed:.5} D previewed, {stale:.5} D unmoved; body {body_previewed:.5} D previewed, {body_stale:.5} D unmoved; {}",
        preview.report
    );
    // near the moved marker (source vertices within 5% of the source's diagonal of its vertex), and
    // far from it: beyond the moved marker's region the preview is the unmoved body exactly
    let vertex = garment_solver::bvh::Bvh::new(&body).closest_point(DVec3::from_array(job.markers[k].source)).expect("body").point.nearest_vertex(&body) as usize;
    let near: Vec<usize> = (0..body.positions.len()).filter(|&i| body.positions[i].distance(body.positions[vertex]) < 0.05 * body.diagonal()).collect();
    let pick = |p: &[DVec3]| near.iter().map(|&i| p[i]).collect::<Vec<_>>();
    let near_stale = mean_distance(&pick(&before.deformed_body), &pick(&after.deformed_body)) / d;
    let near_previewed = mean_distance(&pick(&preview.body), &pick(&after.deformed_body)) / d;
    let still = (0..body.positions.len()).filter(|&i| preview.body[i] == before.deformed_body[i]).count();
    println!(
        "  body near the marker ({} vertices): {near_previewed:.4} D from the full transfer previewed, {near_stale:.4} D unmoved; {still} of {} vertices exactly still",
        near.len(),
        body.positions.len()
    );
    let target = DVec3::from_array(moved_to);
    assert!(preview.body[vertex].distance(target) / d < 1e-9, "the moved marker's vertex is {} D from its new target", preview.body[vertex].distance(target) / d);
    assert!(near_previewed < near_stale, "near the marker the preview ({near_previewed} D) is no nearer the full transfer than the unmoved body ({near_stale} D)");
    assert!(still > body.positions.len() / 2, "only {still} vertices kept their place: the preview is not local");
    assert!(previewed < stale, "the preview ({previewed} D) is no nearer the full transfer than the unmoved result ({stale} D)");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_preview_refuses_a_job_changed_in_more_than_its_targets() {
    let job = Job::parse(PRESET, "shirt-human-to-cow.job.json").unwrap_or_else(|e| panic!("{e}"));
    let (body, cow, shirt) = (load("makehuman_base.obj", BODY), load("spot.obj", COW), load("shirt.obj", SHIRT));
    let mut session = TransferSession::new();
    let text = serde_json::to_string(&job).expect("job");
    let Err(none) = preview_job_file(&session, &text, "job.json", &|| 0.0) else { panic!("no run, no preview") };
    assert!(matches!(&none, Error::Input(m) if m.contains("transfer first")), "{none}");

    session.keep_for_marker_edits();
    run(&mut session, &job, &body, &cow, &shirt);
    let mut source_moved = job.clone();
    source_moved.markers[0].source[1] += 0.01;
    let mut loop_moved = job.clone();
    loop_moved.loops[0].target[0][0] += 0.01;
    for (what, changed) in [("a marker's source point", source_moved), ("a loop's target point", loop_moved)] {
        let text = serde_json::to_string(&changed).expect("job");
        let error = preview_job_file(&session, &text, "job.json", &|| 0.0).err().unwrap_or_else(|| panic!("{what} moved and the preview went ahead"));
        assert!(matches!(&error, Error::Input(m) if m.contains("only markers' targets moved")), "{what}: {error}");
    }
    let mut off = job.clone();
    off.markers[1].target = Some([100.0, 100.0, 100.0]);
    let Err(error) = preview_job_file(&session, &serde_json::to_string(&off).expect("job"), "job.json", &|| 0.0) else { panic!("a target off the body") };
    assert!(matches!(&error, Error::Input(m) if m.starts_with("marker 1:") && m.contains("off its surface")), "{error}");
    let (garments, report) = preview_job_file(&session, &text, "job.json", &|| 0.0).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(garments.len(), 1);
    assert_eq!(garments[0].0.len(), shirt.render_buffers().positions.len());
    assert_eq!(report["markers_moved"], serde_json::json!([]));
}

/// Every marker moved in turn by 2% of D along the target's surface (directions spread by the golden
/// angle about its normal, a rule), on the cow preset and on two zoo characters: how far the
/// previewed shirt is from the whole transfer of the moved job, against how far the unmoved result
/// is. A preview is worth drawing only where it comes nearer; over the markers whose preview moves
/// the shirt at all, the previewed shirts' distances must sum to less than the unmoved ones', per
/// character (printed per marker). This chose the region's bound (`REGION_NEIGHBOURS`). Native only
/// (plain `#[test]`): about fifty transfers.
#[test]
fn over_every_marker_the_preview_comes_nearer_the_full_transfer_than_the_unmoved_result() {
    use crate::support::zoo;
    let (body, shirt) = (load("makehuman_base.obj", BODY), load("shirt.obj", SHIRT));
    let human: serde_json::Value = serde_json::from_str(PRESET).expect("preset");
    let mut characters = vec![("cow preset".to_string(), Job::parse(PRESET, "cow.job.json").unwrap_or_else(|e| panic!("{e}")), load("spot.obj", COW))];
    let breeds = zoo::breeds();
    for (breed, pose) in [("dog", zoo::Pose::Walk), ("giraffe", zoo::Pose::HeadTurned)] {
        let case = zoo::build(&breeds.iter().find(|(n, _)| *n == breed).expect("a breed").1, pose, false);
        let job = Job::parse(&zoo::job_json(&case, &human, None).to_string(), "zoo.job.json").unwrap_or_else(|e| panic!("{e}"));
        characters.push((case.name.clone(), job, case.mesh.clone()));
    }
    for (name, job, target) in &characters {
        let d = target.diagonal();
        let mut session = TransferSession::new();
        session.keep_for_marker_edits();
        let before = run(&mut session, job, &body, target, &shirt);
        let edits = session.edits().expect("a run kept for edits leaves its state");
        let bvh = garment_solver::bvh::Bvh::new(target);
        let normals = target.face_normals();
        let (mut previewed_sum, mut stale_sum, mut nearer, mut counted) = (0.0, 0.0, 0, 0);
        for k in 0..job.markers.len() {
            let at = bvh.closest_point(DVec3::from_array(job.markers[k].target.expect("targets"))).expect("surface");
            let normal = normals[at.point.face as usize];
            let (u, v) = (normal.any_orthonormal_vector(), normal.cross(normal.any_orthonormal_vector()));
            let angle = k as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
            let moved_to = bvh.closest_point(at.position + (u * angle.cos() + v * angle.sin()) * 0.02 * d).expect("surface").position;
            let mut moved = job.clone();
            moved.markers[k].target = Some(moved_to.to_array());
            let preview = edits.preview(&moved, &|| 0.0).unwrap_or_else(|e| panic!("{name}, marker {k}: {e}"));
            let shown = mean_distance(&preview.garments[0], &before.garments[0]) / d;
            if shown < 1e-6 {
                continue; // the shirt is outside the marker's region: the preview is the result
            }
            let after = run(&mut TransferSession::new(), &moved, &body, target, &shirt);
            let stale = mean_distance(&before.garments[0], &after.garments[0]) / d;
            let previewed = mean_distance(&preview.garments[0], &after.garments[0]) / d;
            println!(
                "{name}, marker {k:2} {:>12}: shirt from the full transfer {previewed:.5} D previewed, {stale:.5} D unmoved (the preview moved it {shown:.5} D); region {}",
                job.markers[k].name.as_deref().unwrap_or(""),
                preview.report["body"]["region_vertices"]
            );
            previewed_sum += previewed;
            stale_sum += stale;
            nearer += usize::from(previewed < stale);
            counted += 1;
        }
        println!("{name}: over the {counted} markers whose preview moves the shirt, nearer on {nearer}; distances summed {previewed_sum:.4} D previewed, {stale_sum:.4} D unmoved");
        assert!(counted > 0, "{name}: no marker's preview moved the shirt");
        assert!(previewed_sum < stale_sum, "{name}: the previews ({previewed_sum:.4} D summed) are no nearer the full transfers than the unmoved result ({stale_sum:.4} D)");
    }
}
