//! Rigging (issue 9): the shipped Fox's skin read onto its welded vertices, linear-blend skinning,
//! the transferred shirt's skin weights, and the shirt following the fox through every clip.

use garment_solver::bvh::Bvh;
use garment_solver::gltf_export::{write_rigged_glb, ExportItem, ExportRig};
use garment_solver::import::read_mesh;
use garment_solver::job::Job;
use garment_solver::mesh::Mesh;
use garment_solver::rigging::{pose_figures, rig_garments, sampled_times};
use garment_solver::skin::{read_body_rig, skin_positions, BodyRig, VertexSkin};
use garment_solver::skin_fit::MotionFitOptions;
use garment_solver::skin_weights::{garment_skin, GarmentSkinOptions};
use garment_solver::transfer::run_transfer;
use glam::DVec3;
use wasm_bindgen_test::wasm_bindgen_test;

const FOX: &[u8] = include_bytes!("../../../public/assets/quadrupeds/fox/Fox.glb");
const BODY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_base.obj");
const SHIRT: &[u8] = include_bytes!("../../../public/assets/garments/shirt.obj");
const PRESET: &str = include_str!("../../../public/presets/shirt-human-to-fox.job.json");
const COW: &[u8] = include_bytes!("../../../public/assets/quadrupeds/spot/spot.obj");

fn fox() -> (Mesh, BodyRig) {
    let mesh = read_mesh("Fox.glb", FOX, &|_| None).unwrap_or_else(|e| panic!("{e}"));
    let rig = read_body_rig(FOX, "Fox.glb", &|_| None, &mesh).unwrap_or_else(|e| panic!("{e}")).expect("the fox is skinned");
    (mesh, rig)
}

/// Every vertex: weights sum to 1, at most 4 influences (unused slots joint 0 weight 0), no NaN.
fn assert_valid(skin: &VertexSkin, joints: usize, what: &str) {
    for (v, (j, w)) in skin.joints.iter().zip(&skin.weights).enumerate() {
        assert!(w.iter().all(|x| x.is_finite() && *x >= 0.0), "{what} vertex {v}: {w:?}");
        let sum: f32 = w.iter().sum();
        assert!((sum - 1.0).abs() < 1e-5, "{what} vertex {v}: weights sum to {sum}");
        for k in 0..4 {
            assert!((j[k] as usize) < joints, "{what} vertex {v}: joint {}", j[k]);
            if w[k] == 0.0 {
                assert_eq!(j[k], 0, "{what} vertex {v}: an unused slot names joint {}", j[k]);
            }
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn fox_rig_reads_joints_weights_and_three_clips() {
    let (mesh, body) = fox();
    let rig = &body.rig;
    assert_eq!(rig.joints.len(), 24);
    assert_eq!(rig.inverse_bind.len(), 24);
    assert_eq!(body.skin.len(), mesh.vertex_count());
    assert_valid(&body.skin, 24, "fox");
    let names: Vec<&str> = rig.clips.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["Survey", "Walk", "Run"]);
    for clip in &rig.clips {
        assert!(clip.duration > 0.1 && clip.channels.len() == 21, "{}: {} s, {} channels", clip.name, clip.duration, clip.channels.len());
    }
    // Parents come before their children; the rest pose is the bind pose (skinning moves nothing).
    for (k, node) in rig.nodes.iter().enumerate() {
        assert!(node.parent.is_none_or(|p| p < k), "node {k} '{}'", node.name);
    }
    let rest = skin_positions(&mesh.positions, &body.skin, &rig.skinning_matrices(None, 0.0).unwrap()).unwrap();
    let moved = rest.iter().zip(&mesh.positions).map(|(a, b)| a.distance(*b)).fold(0.0, f64::max);
    assert!(moved < 1e-3 * mesh.diagonal(), "the rest pose moves a vertex by {moved}");
    // A walk frame moves the legs: some vertex moves by more than 2% of the diagonal.
    let walk = rig.clip_named("Walk").unwrap();
    let posed = skin_positions(&mesh.positions, &body.skin, &rig.skinning_matrices(Some(walk), 0.3).unwrap()).unwrap();
    let moved = posed.iter().zip(&mesh.positions).map(|(a, b)| a.distance(*b)).fold(0.0, f64::max);
    assert!(moved > 0.02 * mesh.diagonal(), "a walk frame moves the fox by only {moved}");
    // Clamped outside the keys: times before 0 and after the end give the first and last frames.
    assert_eq!(rig.skinning_matrices(Some(walk), -1.0).unwrap(), rig.skinning_matrices(Some(walk), 0.0).unwrap());
    let end = rig.clips[walk].duration;
    assert_eq!(rig.skinning_matrices(Some(walk), end + 5.0).unwrap(), rig.skinning_matrices(Some(walk), end).unwrap());
    assert!(rig.skinning_matrices(Some(7), 0.0).unwrap_err().to_string().contains("clip 7"));
}

#[wasm_bindgen_test(unsupported = test)]
fn a_static_body_has_no_rig() {
    let cow = read_mesh("spot.obj", COW, &|_| None).unwrap();
    assert!(read_body_rig(COW, "spot.obj", &|_| None, &cow).unwrap().is_none());
}

#[wasm_bindgen_test(unsupported = test)]
fn a_shell_around_the_fox_takes_its_weights_and_moves_with_it() {
    // The fox's own surface pushed out along its normals: the closest points are reliable, so
    // hardly any weight is inpainted.
    let (mesh, body) = fox();
    let normals = mesh.vertex_normals();
    let offset = 0.005 * mesh.diagonal();
    let shell: Vec<DVec3> = mesh.positions.iter().zip(&normals).map(|(p, n)| *p + *n * offset).collect();
    let bvh = Bvh::new(&mesh);
    let result = garment_skin(&mesh, &bvh, &body.skin, &shell, &mesh.triangles, &GarmentSkinOptions::default()).unwrap();
    assert_valid(&result.skin, 24, "shell");
    let inpainted = result.inpainted.iter().filter(|&&i| i).count();
    assert!(inpainted * 10 < shell.len(), "{inpainted} of {} shell vertices inpainted", shell.len());
    // Rigged (weights refined on the clips, moved out where the body folds), the shell stays out.
    let rigged = rig_garments(&mesh, &body, &[(&shell, &mesh.triangles)], &["shell".to_owned()]).unwrap();
    assert_valid(&rigged.fitted[0].skin, 24, "rigged shell");
    let cap = MotionFitOptions::default().max_offset_relative * mesh.diagonal();
    let (rest, _) = pose_figures(&mesh, &body, &[(&rigged.positions[0], &rigged.fitted[0].skin)], None, 0.0).unwrap();
    for (c, clip) in body.rig.clips.iter().enumerate() {
        for t in sampled_times(clip.duration, 9) {
            let (figures, _) = pose_figures(&mesh, &body, &[(&rigged.positions[0], &rigged.fitted[0].skin)], Some(c), t).unwrap();
            println!("shell {} {t:.3} s: {:?} {:?}", clip.name, figures.penetration_rate, figures.max_distance);
            assert!(figures.penetration_rate[0] <= 0.02, "{figures:?}");
            // The shell is 0.005 D out, and may be moved out by up to the offset cap where the body folds.
            assert!(figures.max_distance[0] < 0.005 * mesh.diagonal() + cap && figures.max_distance[0] <= 1.5 * rest.max_distance[0], "{figures:?} (rest {rest:?})");
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn inpainting_fills_far_vertices_from_their_neighbours() {
    // The shell with one leg's vertices pulled far out: those are inpainted, and the result still
    // sums to 1 with at most 4 influences.
    let (mesh, body) = fox();
    let normals = mesh.vertex_normals();
    let diagonal = mesh.diagonal();
    let mut shell: Vec<DVec3> = mesh.positions.iter().zip(&normals).map(|(p, n)| *p + *n * (0.005 * diagonal)).collect();
    let lowest = (0..shell.len()).min_by(|&a, &b| shell[a].y.total_cmp(&shell[b].y)).unwrap();
    let far: Vec<usize> = (0..shell.len()).filter(|&v| shell[v].distance(shell[lowest]) < 0.05 * diagonal).collect();
    for &v in &far {
        shell[v] += normals[v] * (0.2 * diagonal);
    }
    let bvh = Bvh::new(&mesh);
    let result = garment_skin(&mesh, &bvh, &body.skin, &shell, &mesh.triangles, &GarmentSkinOptions::default()).unwrap();
    assert_valid(&result.skin, 24, "pulled shell");
    assert!(result.far >= far.len(), "{} far of {} pulled", result.far, far.len());
    assert!(far.iter().all(|&v| result.inpainted[v]));
    assert!(result.iterations > 0);
}

#[wasm_bindgen_test(unsupported = test)]
fn the_shirt_on_the_fox_follows_every_clip() {
    let job = Job::parse(PRESET, "shirt-human-to-fox.job.json").unwrap_or_else(|e| panic!("{e}"));
    let (fox_mesh, body) = fox();
    let source = read_mesh("makehuman_base.obj", BODY, &|_| None).unwrap();
    let shirt = read_mesh("shirt.obj", SHIRT, &|_| None).unwrap();
    let result = run_transfer(&job, &source, &fox_mesh, std::slice::from_ref(&shirt), &|| 0.0, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    let transferred = &result.garments[0];
    let rigged = rig_garments(&fox_mesh, &body, &[(transferred, &shirt.triangles)], &["shirt".to_owned()]).unwrap_or_else(|e| panic!("{e}"));
    let skin = &rigged.fitted[0].skin;
    let fitted = &rigged.positions[0];
    // The rigged rest shape is the transferred one, moved out a little where the body folds over it.
    let offset = fitted.iter().zip(transferred).map(|(a, b)| a.distance(*b)).fold(0.0, f64::max);
    assert!(offset <= MotionFitOptions::default().max_offset_relative * fox_mesh.diagonal() + 1e-9, "rest offset {offset}");
    assert_valid(skin, 24, "shirt");
    println!("rigging report: {}", rigged.report);
    // The offsets bulge the garment without turning any triangle over (`skin_fit::keep_orientation`;
    // before it, 68 of the 1,528 turned over), and the rigged rest shape, which the file carries, is
    // the one the report measures.
    let normal = |p: &[DVec3], t: &[u32; 3]| (p[t[1] as usize] - p[t[0] as usize]).cross(p[t[2] as usize] - p[t[0] as usize]);
    let flipped = shirt.triangles.iter().filter(|t| normal(transferred, t).dot(normal(fitted, t)) <= 0.0).count();
    assert_eq!(flipped, 0, "{flipped} of {} triangles turned over by the rest offsets", shirt.triangles.len());
    let mut remeasured = result.clone();
    remeasured.remeasure(&job, &fox_mesh, std::slice::from_ref(&shirt), &rigged.positions, "rigged rest shape").unwrap_or_else(|e| panic!("{e}"));
    let (before, after) = (&result.report["metrics"][0], &remeasured.report["metrics"][0]);
    println!("fitted: {before}\nrigged: {after}");
    assert_eq!(after["measured_on"], "rigged rest shape");
    for key in ["max_penetration", "garment_turned", "edge_stretch", "texture_anisotropy"] {
        assert!(after[key].is_f64(), "{key} missing from the remeasured figures: {after}");
    }

    let (rest, _) = pose_figures(&fox_mesh, &body, &[(fitted, skin)], None, 0.0).unwrap();
    println!("rest: {rest:?}");
    let mut failures = Vec::new();
    for (c, clip) in body.rig.clips.iter().enumerate() {
        for t in sampled_times(clip.duration, 12) {
            let (pose, posed) = pose_figures(&fox_mesh, &body, &[(fitted, skin)], Some(c), t).unwrap();
            println!("{} {:.3} s: penetration {:.4}, max distance {:.3}", clip.name, t, pose.penetration_rate[0], pose.max_distance[0]);
            assert!(posed[0].iter().all(|p| p.is_finite()));
            // SPEC's penetration figure on the skinned meshes: at most 2% at every frame of every
            // clip, and no vertex farther from the posed body than 1.5x the rest pose's farthest.
            if pose.penetration_rate[0] > 0.02 || pose.max_distance[0] > 1.5 * rest.max_distance[0] {
                failures.push(format!("{} at {t:.3} s: {pose:?}", clip.name));
            }
        }
    }

    assert!(failures.is_empty(), "frames over the penetration limit or 1.5x the rest pose's distance (rest {rest:?}):\n{}", failures.join("\n"));
    // The check bites: the closest-point (inpainted) weights on the transferred shape, without the
    // motion fit and the rest offsets, go over 2% in some frame of Run.
    let run = body.rig.clip_named("Run").unwrap();
    let unfitted = sampled_times(body.rig.clips[run].duration, 12)
        .into_iter()
        .map(|t| pose_figures(&fox_mesh, &body, &[(transferred, &rigged.skins[0].skin)], Some(run), t).unwrap().0.penetration_rate[0])
        .fold(0.0, f64::max);
    println!("Run with the closest-point weights and no offsets: worst penetration {unfitted:.4}");
    assert!(unfitted > 0.02, "closest-point weights alone stay within 2% in Run ({unfitted})");

    // The rigged export holds the skeleton, the skin and the three clips, and parses back.
    let items = vec![
        ExportItem { name: "shirt".into(), buffers: shirt.render_buffers_with(fitted, &shirt.uvs), texture: None, material_name: None },
        ExportItem { name: "target_body".into(), buffers: fox_mesh.render_buffers(), texture: fox_mesh.texture.clone(), material_name: None },
    ];
    let skins = [Some(skin), Some(&body.skin)];
    let glb = write_rigged_glb(&items, &ExportRig { rig: &body.rig, skins: &skins }).unwrap();
    let document = gltf::Gltf::from_slice(&glb).unwrap_or_else(|e| panic!("{e}")).document;
    assert_eq!(document.skins().count(), 1);
    assert_eq!(document.skins().next().unwrap().joints().count(), 24);
    assert_eq!(document.animations().map(|a| a.name().unwrap_or("").to_owned()).collect::<Vec<_>>(), ["Survey", "Walk", "Run"]);
    assert!(document.nodes().take(2).all(|n| n.skin().is_some()));
    // Read back through the importer and the rig reader: the same weights on the same places.
    let back = read_mesh("rigged.glb", &glb, &|_| None).unwrap();
    let back_rig = read_body_rig(&glb, "rigged.glb", &|_| None, &back).unwrap().expect("skinned");
    assert_eq!(back_rig.rig.clips.len(), 3);
    assert_valid(&back_rig.skin, 24, "read back");
}

/// A one-triangle skinned .glb (two joints, no inverse bind matrices) whose JOINTS_0 and WEIGHTS_0
/// accessors have the given glTF component types (`joints`, `weights`: 5121 u8, 5123 u16, 5126 f32,
/// 5122 i16), dimensions and `normalized` flags. Every vertex weighs 0.2 on joint 0 and 0.8 on joint 1.
fn skinned_triangle(joints: (u32, &str, bool), weights: (u32, &str, bool)) -> Vec<u8> {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut push_view = |bin: &mut Vec<u8>, bytes: Vec<u8>| {
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        views.push(format!(r#"{{"buffer":0,"byteOffset":{},"byteLength":{}}}"#, bin.len(), bytes.len()));
        bin.extend(bytes);
    };
    let positions: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    push_view(&mut bin, positions.iter().flatten().flat_map(|x| x.to_le_bytes()).collect());
    push_view(&mut bin, [0u16, 1, 2].iter().flat_map(|x| x.to_le_bytes()).collect());
    let width = |dims: &str| if dims == "VEC4" { 4 } else { 3 };
    // One value per component: `x` as the component type stores it (normalised integers scaled).
    let encode = |kind: u32, normalized: bool, x: f64| -> Vec<u8> {
        match kind {
            5121 => vec![if normalized { (x * 255.0).round() as u8 } else { x as u8 }],
            5123 => (if normalized { (x * 65535.0).round() as u16 } else { x as u16 }).to_le_bytes().to_vec(),
            5122 => (if normalized { (x * 32767.0).round() as i16 } else { x as i16 }).to_le_bytes().to_vec(),
            _ => (x as f32).to_le_bytes().to_vec(),
        }
    };
    let joint_values = [0.0, 1.0, 0.0, 0.0];
    let weight_values = [0.2, 0.8, 0.0, 0.0];
    let column = |(kind, dims, normalized): (u32, &str, bool), values: [f64; 4]| -> Vec<u8> {
        (0..3).flat_map(|_| values[..width(dims)].iter().flat_map(|&x| encode(kind, normalized, x)).collect::<Vec<u8>>()).collect()
    };
    push_view(&mut bin, column(joints, joint_values));
    push_view(&mut bin, column(weights, weight_values));
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let accessor =
        |view: usize, (kind, dims, normalized): (u32, &str, bool)| format!(r#"{{"bufferView":{view},"componentType":{kind},"count":3,"type":"{dims}","normalized":{normalized}}}"#);
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0,1]}}],
        "nodes":[{{"mesh":0,"skin":0}},{{"name":"a","children":[2]}},{{"name":"b","translation":[0,1,0]}}],
        "skins":[{{"joints":[1,2]}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"JOINTS_0":2,"WEIGHTS_0":3}},"indices":1}}]}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
          {{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}},{},{}],
        "bufferViews":[{}],"buffers":[{{"byteLength":{}}}]}}"#,
        accessor(2, joints),
        accessor(3, weights),
        views.join(","),
        bin.len()
    );
    let mut json = json.into_bytes();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut glb = Vec::with_capacity(total);
    glb.extend(b"glTF");
    glb.extend(2u32.to_le_bytes());
    glb.extend((total as u32).to_le_bytes());
    glb.extend((json.len() as u32).to_le_bytes());
    glb.extend(b"JSON");
    glb.extend(json);
    glb.extend((bin.len() as u32).to_le_bytes());
    glb.extend(b"BIN\0");
    glb.extend(bin);
    glb
}

#[wasm_bindgen_test(unsupported = test)]
fn every_joints_and_weights_type_gltf_allows_is_read_and_others_are_refused() {
    for joints in [(5121, "VEC4", false), (5123, "VEC4", false)] {
        for weights in [(5126, "VEC4", false), (5121, "VEC4", true), (5123, "VEC4", true)] {
            let glb = skinned_triangle(joints, weights);
            let mesh = read_mesh("t.glb", &glb, &|_| None).unwrap_or_else(|e| panic!("{joints:?} {weights:?}: {e}"));
            let rig = read_body_rig(&glb, "t.glb", &|_| None, &mesh).unwrap_or_else(|e| panic!("{joints:?} {weights:?}: {e}")).expect("skinned");
            assert_eq!(rig.skin.len(), 3);
            for (j, w) in rig.skin.joints.iter().zip(&rig.skin.weights) {
                assert_eq!(j[..2], [1, 0], "{joints:?} {weights:?}");
                assert!((w[0] - 0.8).abs() < 1e-4 && (w[1] - 0.2).abs() < 1e-4 && w[2] == 0.0, "{joints:?} {weights:?}: {w:?}");
            }
        }
    }
    // Types glTF does not allow: a clear error naming the attribute and its accessor, never a panic.
    let refused = [
        ((5126, "VEC4", false), (5126, "VEC4", false), "JOINTS_0 (accessor 2)"),
        ((5121, "VEC4", true), (5126, "VEC4", false), "JOINTS_0 (accessor 2)"),
        ((5123, "VEC3", false), (5126, "VEC4", false), "JOINTS_0 (accessor 2)"),
        ((5122, "VEC4", false), (5126, "VEC4", false), "JOINTS_0 (accessor 2)"),
        ((5121, "VEC4", false), (5121, "VEC4", false), "WEIGHTS_0 (accessor 3)"),
        ((5121, "VEC4", false), (5123, "VEC4", false), "WEIGHTS_0 (accessor 3)"),
        ((5121, "VEC4", false), (5122, "VEC4", true), "WEIGHTS_0 (accessor 3)"),
        ((5121, "VEC4", false), (5126, "VEC3", false), "WEIGHTS_0 (accessor 3)"),
        ((5121, "VEC4", false), (5126, "VEC4", true), "WEIGHTS_0 (accessor 3)"),
    ];
    for (joints, weights, named) in refused {
        let glb = skinned_triangle(joints, weights);
        let mesh = read_mesh("t.glb", &glb, &|_| None).unwrap_or_else(|e| panic!("{joints:?} {weights:?}: the importer (no skin) refused: {e}"));
        let error = read_body_rig(&glb, "t.glb", &|_| None, &mesh).map(|_| ()).expect_err(&format!("{joints:?} {weights:?} was read"));
        let text = error.to_string();
        assert!(text.starts_with("t.glb: mesh node 0: ") && text.contains(named) && text.contains("glTF allows"), "{joints:?} {weights:?}: {text}");
    }
}
