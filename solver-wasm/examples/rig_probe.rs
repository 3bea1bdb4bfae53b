//! Development probe for the rigging stage (issue 9): rigs a transferred garment (an OBJ written by
//! `run_job`) on the shipped Fox and prints, per clip and sampled frame, the penetration rate on the
//! skinned meshes, the farthest vertex, and which body joints the penetrating vertices sit on.
//!
//!     cargo run --release --example run_job -- public/presets/shirt-human-to-fox.job.json /tmp/out
//!     cargo run --release --example rig_probe -- /tmp/out/shirt.obj [FRAMES_PER_CLIP]
use garment_solver::bvh::Bvh;
use garment_solver::garment_metrics::signed_distances;
use garment_solver::import::read_mesh;
use garment_solver::rigging::{pose_figures, sampled_times};
use garment_solver::skin::{read_body_rig, skin_positions};
use garment_solver::skin_fit::{fit_to_clips, rest_offsets, MotionFitOptions};
use garment_solver::skin_weights::{garment_skin, GarmentSkinOptions};
use std::collections::BTreeMap;

const FOX: &[u8] = include_bytes!("../../public/assets/quadrupeds/fox/Fox.glb");

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let garment_path = args.get(1).expect("usage: rig_probe GARMENT.obj [FRAMES_PER_CLIP]");
    let frames: usize = args.get(2).map_or(12, |f| f.parse().expect("frames"));
    let fox = read_mesh("Fox.glb", FOX, &|_| None).unwrap_or_else(|e| panic!("{e}"));
    let body = read_body_rig(FOX, "Fox.glb", &|_| None, &fox).unwrap_or_else(|e| panic!("{e}")).expect("skinned");
    let mut garment = if garment_path == "preset" {
        // The shipped shirt preset, transferred here as tests/skinning.rs does it.
        let job = garment_solver::job::Job::parse(include_str!("../../public/presets/shirt-human-to-fox.job.json"), "preset").unwrap();
        let source = read_mesh("makehuman_base.obj", include_bytes!("../../public/assets/human/makehuman_base.obj"), &|_| None).unwrap();
        let mut shirt = read_mesh("shirt.obj", include_bytes!("../../public/assets/garments/shirt.obj"), &|_| None).unwrap();
        let result = garment_solver::transfer::run_transfer(&job, &source, &fox, std::slice::from_ref(&shirt), &|| 0.0, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
        shirt.positions = result.garments[0].clone();
        shirt
    } else {
        let bytes = std::fs::read(garment_path).expect("garment");
        read_mesh("garment.obj", &bytes, &|_| None).unwrap_or_else(|e| panic!("{e}"))
    };
    // RIG_INFLATE: move the garment along its normals by this many units (a stand-in for another fitting).
    if let Ok(inflate) = std::env::var("RIG_INFLATE") {
        let d: f64 = inflate.parse().expect("RIG_INFLATE");
        let normals = garment.vertex_normals();
        let (mesh_bvh, before) = (Bvh::new(&fox), garment.positions.clone());
        let signed = signed_distances(&before, &fox, &mesh_bvh).unwrap();
        for (v, p) in garment.positions.iter_mut().enumerate() {
            // normals may point in or out: step away from the body
            let hit = mesh_bvh.closest_point(before[v]).unwrap();
            let out = if (before[v] - hit.position).dot(normals[v]) * signed[v].signum() >= 0.0 { 1.0 } else { -1.0 };
            *p += normals[v] * (out * d);
        }
    }
    // Options from the environment (RIG_ROUNDS, RIG_MU, RIG_GROWTH, RIG_POLISH, RIG_MARGIN, RIG_CAP, RIG_ALTERNATE, RIG_INFLATE, RIG_LIST), defaults otherwise.
    let env = |name: &str| std::env::var(name).ok().map(|v| v.parse::<f64>().unwrap_or_else(|e| panic!("{name}: {e}")));
    let mut options = MotionFitOptions::default();
    if let Some(x) = env("RIG_ROUNDS") {
        options.offset_rounds = x as usize;
    }
    if let Some(x) = env("RIG_MU") {
        options.smoothness = x;
    }
    if let Some(x) = env("RIG_POLISH") {
        options.polish_rounds = x as usize;
    }
    if let Some(x) = env("RIG_GROWTH") {
        options.penalty_growth = x;
    }
    if let Some(x) = env("RIG_MARGIN") {
        options.offset_margin_relative = x;
    }
    if let Some(x) = env("RIG_CAP") {
        options.max_offset_relative = x;
    }
    let alternate = env("RIG_ALTERNATE").unwrap_or(0.0) as usize;
    let clock = std::time::Instant::now();
    let bvh = Bvh::new(&fox);
    let first = garment_skin(&fox, &bvh, &body.skin, &garment.positions, &garment.triangles, &GarmentSkinOptions::default()).unwrap();
    let mut fit = fit_to_clips(&fox, &body, &bvh, &garment.positions, &first.skin, &options).unwrap();
    let mut offsets = rest_offsets(&fox, &body, &garment.positions, &garment.triangles, &fit.skin, &options).unwrap();
    for _ in 0..alternate {
        fit = fit_to_clips(&fox, &body, &bvh, &offsets.positions, &fit.skin, &options).unwrap();
        offsets = rest_offsets(&fox, &body, &garment.positions, &garment.triangles, &fit.skin, &options).unwrap();
    }
    println!(
        "rigging {:.1} s; fit rms {:.3} -> {:.3}; offsets max {:.3} on {} vertices, {} rounds, {} vertex-frames left",
        clock.elapsed().as_secs_f64(),
        fit.rms_before,
        fit.rms_after,
        offsets.max,
        offsets.vertices,
        offsets.rounds,
        offsets.remaining
    );
    let (positions, skin) = (&offsets.positions, &fit.skin);
    // Crumpling: triangles whose normal turns by more than 90 degrees from the transferred shape, and
    // the largest edge stretch or shrink.
    let normal = |p: &[glam::DVec3], t: &[u32; 3]| (p[t[1] as usize] - p[t[0] as usize]).cross(p[t[2] as usize] - p[t[0] as usize]);
    let flipped = garment.triangles.iter().filter(|t| normal(&garment.positions, t).dot(normal(positions, t)) < 0.0).count();
    let turned = garment.triangles.iter().filter(|t| normal(&garment.positions, t).normalize_or_zero().dot(normal(positions, t).normalize_or_zero()) < 0.5).count();
    let mut stretch = (f64::INFINITY, 0.0f64);
    for t in &garment.triangles {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            let r = positions[a].distance(positions[b]) / garment.positions[a].distance(garment.positions[b]).max(1e-12);
            stretch = (stretch.0.min(r), stretch.1.max(r));
        }
    }
    println!("crumple: {flipped} of {} triangles flipped, {turned} turned by over 60 degrees; edge length ratio {:.2}..{:.2}", garment.triangles.len(), stretch.0, stretch.1);
    let (rest, _) = pose_figures(&fox, &body, &[(positions, skin)], None, 0.0).unwrap();
    println!("rest: penetration {:.4} max distance {:.3} (D {:.2})", rest.penetration_rate[0], rest.max_distance[0], fox.diagonal());
    {
        let bvh = Bvh::new(&fox);
        let before = signed_distances(&garment.positions, &fox, &bvh).unwrap();
        let after = signed_distances(positions, &fox, &bvh).unwrap();
        for v in 0..positions.len() {
            if after[v] < -0.001 * fox.diagonal() {
                println!(
                    "  rest-inside vertex {v}: before {:.3} after {:.3}, offset {:.3}, weights {:?} {:?}",
                    before[v],
                    after[v],
                    positions[v].distance(garment.positions[v]),
                    skin.joints[v],
                    skin.weights[v]
                );
            }
        }
    }
    let rest_signed = signed_distances(positions, &fox, &Bvh::new(&fox)).unwrap();
    let joint_name = |j: u16| body.rig.nodes[body.rig.joints[j as usize]].name.clone();
    let threshold = -0.001 * fox.diagonal();
    for (c, clip) in body.rig.clips.iter().enumerate() {
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        let mut by_joint: BTreeMap<String, usize> = BTreeMap::new();
        for t in sampled_times(clip.duration, frames) {
            let (pose, posed) = pose_figures(&fox, &body, &[(positions, skin)], Some(c), t).unwrap();
            worst.0 = worst.0.max(pose.penetration_rate[0]);
            worst.1 = worst.1.max(pose.max_distance[0]);
            let matrices = body.rig.skinning_matrices(Some(c), t).unwrap();
            let mut posed_body = fox.clone();
            posed_body.positions = skin_positions(&fox.positions, &body.skin, &matrices).unwrap();
            let bvh = Bvh::new(&posed_body);
            let signed = signed_distances(&posed[0], &posed_body, &bvh).unwrap();
            let mut deepest = 0.0f64;
            for (v, &d) in signed.iter().enumerate() {
                if d < threshold {
                    deepest = deepest.max(-d);
                    let hit = bvh.closest_point(posed[0][v]).unwrap();
                    let corner = posed_body.triangles[hit.point.face as usize][0] as usize;
                    if std::env::var("RIG_LIST").is_ok() {
                        println!("    inside v{v} {d:.3} offset {:.3} weights {:?} {:?}", positions[v].distance(garment.positions[v]), skin.joints[v], skin.weights[v]);
                    }
                    *by_joint.entry(format!("{}<-{}", joint_name(body.skin.joints[corner][0]), joint_name(skin.joints[v][0]))).or_default() += 1;
                }
            }
            worst.2 = worst.2.max(deepest);
            let far = (0..signed.len()).max_by(|&a, &b| signed[a].abs().total_cmp(&signed[b].abs())).unwrap();
            if signed[far].abs() > 1.2 * rest.max_distance[0] {
                println!("  far vertex {far} at {t:.3} s: {:.3}; rest distance {:.3}; weights {:?} {:?}", signed[far], rest_signed[far], skin.joints[far], skin.weights[far]);
            }
            println!("  {} {:.3} s: penetration {:.4} max distance {:.3} deepest {:.3}", clip.name, t, pose.penetration_rate[0], pose.max_distance[0], deepest);
        }
        let mut tally: Vec<_> = by_joint.into_iter().collect();
        tally.sort_by_key(|t| std::cmp::Reverse(t.1));
        tally.truncate(8);
        println!(
            "{}: worst penetration {:.4}, farthest {:.3} ({:.2}x rest), deepest {:.3}; (body joint <- garment joint, vertex-frames) {tally:?}",
            clip.name,
            worst.0,
            worst.1,
            worst.1 / rest.max_distance[0],
            worst.2
        );
    }
}
