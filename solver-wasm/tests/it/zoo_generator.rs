//! The procedural quadruped zoo (issue 16, tests/support/zoo.rs) checked on its own: every case is a
//! clean, outward-oriented surface (closed, or with exactly its eye and mouth openings), its landmarks
//! and loop points lie on it where the presets put theirs on the cow, left and right mirror each other
//! at rest, sizes are what the breed says, similarities move everything together, the job files parse,
//! and generation is deterministic and fast.
//!
//!     cargo test --release --test zoo_generator
#![cfg(not(target_arch = "wasm32"))]

use crate::support::zoo;

use std::collections::HashMap;
use std::path::Path;
use std::sync::OnceLock;

use garment_solver::bvh::Bvh;
use garment_solver::job::Job;
use garment_solver::mesh::Mesh;
use glam::{DQuat, DVec3};
use zoo::{Pose, ZooCase};

fn cases() -> &'static [ZooCase] {
    static CASES: OnceLock<Vec<ZooCase>> = OnceLock::new();
    CASES.get_or_init(zoo::cases)
}

fn preset(name: &str) -> serde_json::Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../public/presets").join(name);
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).expect("preset JSON")
}

fn names(job: &serde_json::Value, key: &str) -> Vec<String> {
    job[key].as_array().expect("a list").iter().map(|m| m["name"].as_str().expect("a name").to_string()).collect()
}

fn untransformed(case: &ZooCase) -> bool {
    case.scale == 1.0 && case.rotation == DQuat::IDENTITY && case.translation == DVec3::ZERO
}

fn signed_volume(mesh: &Mesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

/// For each vertex, whether the triangles around it form one fan (a cycle inside, a path on the
/// boundary): the surface is a 2-manifold at its vertices too, not only at its edges.
fn vertices_are_manifold(mesh: &Mesh) -> Result<(), String> {
    let mut link: Vec<Vec<[u32; 2]>> = vec![Vec::new(); mesh.vertex_count()];
    for t in &mesh.triangles {
        for k in 0..3 {
            link[t[k] as usize].push([t[(k + 1) % 3], t[(k + 2) % 3]]);
        }
    }
    for (v, edges) in link.iter().enumerate() {
        let mut degree: HashMap<u32, Vec<u32>> = HashMap::new();
        for &[a, b] in edges {
            degree.entry(a).or_default().push(b);
            degree.entry(b).or_default().push(a);
        }
        if degree.values().any(|n| n.len() > 2) {
            return Err(format!("vertex {v}: a link vertex of degree > 2"));
        }
        // connected: walk from one link vertex
        let start = *degree.keys().min().ok_or(format!("vertex {v} has no triangle"))?;
        let mut seen = vec![start];
        let mut stack = vec![start];
        while let Some(u) = stack.pop() {
            for &w in &degree[&u] {
                if !seen.contains(&w) {
                    seen.push(w);
                    stack.push(w);
                }
            }
        }
        if seen.len() != degree.len() {
            return Err(format!("vertex {v}: its triangles form {} link vertices, {} reached (a pinch)", degree.len(), seen.len()));
        }
    }
    Ok(())
}

#[test]
fn the_zoo_has_the_breeds_poses_and_variants_asked_for() {
    let cases = cases();
    assert!(cases.len() >= 24, "{} cases", cases.len());
    for breed in ["dachshund", "dog", "cow", "horse", "giraffe", "lion", "cat", "pig", "greyhound"] {
        assert!(cases.iter().any(|c| c.breed == breed), "no {breed}");
    }
    for pose in Pose::all() {
        assert!(cases.iter().any(|c| c.pose == pose), "no {pose:?}");
    }
    assert!(cases.iter().filter(|c| c.open).count() >= 4);
    assert!(cases.iter().filter(|c| !untransformed(c)).count() >= 4);
    let mut seen = std::collections::HashSet::new();
    for c in cases {
        assert!(seen.insert(c.name.clone()), "two cases named {}", c.name);
        assert!(c.name.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '_'), "{}: a file-safe name", c.name);
    }
}

#[test]
fn every_case_is_a_clean_outward_surface() {
    for case in cases() {
        let mesh = &case.mesh;
        let name = &case.name;
        let d = mesh.diagonal();
        assert!((3000..=10000).contains(&mesh.triangle_count()), "{name}: {} triangles", mesh.triangle_count());
        mesh.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        let (non_manifold, loops, components, euler) = zoo::topology_figures(mesh);
        assert_eq!(non_manifold, 0, "{name}: non-manifold edges");
        assert_eq!(components, 1, "{name}: components");
        let holes = if case.open { 3 } else { 0 };
        assert_eq!(loops, holes, "{name}: boundary loops");
        // a sphere with `holes` discs removed
        assert_eq!(euler, 2 - holes as i64, "{name}: Euler characteristic");
        vertices_are_manifold(mesh).unwrap_or_else(|e| panic!("{name}: {e}"));
        let topology = garment_solver::topology::Topology::new(mesh);
        for l in &topology.boundary_loops {
            assert!(l.len() >= 5, "{name}: a boundary loop of {} vertices", l.len());
        }
        // no degenerate triangle: repeated corners or an area far below the typical one
        let areas = mesh.face_areas();
        let mean = areas.iter().sum::<f64>() / areas.len() as f64;
        for (f, t) in mesh.triangles.iter().enumerate() {
            assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2], "{name}: triangle {f} repeats a corner");
            assert!(areas[f] > 1e-4 * mean && areas[f] > 1e-10 * d * d, "{name}: triangle {f} has area {:e} (mean {mean:e})", areas[f]);
        }
        // outward: positive volume (for an open case, its few small holes change it little)
        let volume = signed_volume(mesh);
        assert!(volume > 1e-4 * d * d * d, "{name}: signed volume {volume:e} (diagonal {d})");
        // no fold: neighbouring triangles never face opposite ways
        let normals = mesh.face_normals();
        let mut worst = 1.0f64;
        for faces in &topology.edge_faces {
            if let [a, b] = faces[..] {
                worst = worst.min(normals[a as usize].dot(normals[b as usize]));
            }
        }
        assert!(worst > -0.5, "{name}: two neighbouring triangles at {:.0} degrees", worst.acos().to_degrees());
    }
}

#[test]
fn landmarks_and_loops_lie_on_the_surface_with_the_presets_names() {
    let cow = preset("shirt-human-to-cow.job.json");
    let fox = preset("shirt-human-to-fox.job.json");
    let mut wanted = names(&cow, "markers");
    for n in names(&fox, "markers") {
        if !wanted.contains(&n) {
            wanted.push(n);
        }
    }
    assert_eq!(wanted.len(), 30, "28 markers of the cow preset and the fox's 'side l' and 'side r'");
    let loops = names(&cow, "loops");
    for case in cases() {
        let name = &case.name;
        let d = case.mesh.diagonal();
        let bvh = Bvh::new(&case.mesh);
        let got: Vec<&str> = case.landmarks.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(got.len(), wanted.len(), "{name}: {got:?}");
        for w in &wanted {
            let p = case.landmark(w).unwrap_or_else(|| panic!("{name}: no landmark '{w}'"));
            let off = bvh.closest_point(p).unwrap().distance;
            assert!(off <= 1e-3 * d, "{name}: '{w}' is {:.2e} D off the surface", off / d);
        }
        for l in &loops {
            let points = case.loop_points(l).unwrap_or_else(|| panic!("{name}: no loop '{l}'"));
            assert_eq!(points.len(), 4, "{name}: loop '{l}'");
            for p in points {
                assert!(bvh.closest_point(*p).unwrap().distance <= 1e-3 * d, "{name}: a point of loop '{l}' off the surface");
            }
        }
        // the construction (rays cut with the implicit surface) and the mesh agree
        let limit = if case.open { 0.02 } else { 0.01 };
        assert!(case.snap_distance < limit, "{name}: landmarks moved {:.2e} D when snapped", case.snap_distance);
        // no two landmarks on the same spot
        for (i, (a, p)) in case.landmarks.iter().enumerate() {
            for (b, q) in &case.landmarks[i + 1..] {
                assert!((*p - *q).length() > 1e-3 * d, "{name}: '{a}' and '{b}' coincide");
            }
        }
    }
}

#[test]
fn left_and_right_mirror_each_other_at_rest_with_left_at_negative_x() {
    let cow = preset("shirt-human-to-cow.job.json");
    // the preset's own convention: the human's left on the cow's left, at x < 0 (the cow faces -z)
    let target = |name: &str| cow["markers"].as_array().unwrap().iter().find(|m| m["name"] == name).unwrap()["target"][0].as_f64().unwrap();
    assert!(target("shoulder l") < 0.0 && target("shoulder r") > 0.0);
    let mirror = |p: DVec3| DVec3::new(-p.x, p.y, p.z);
    let mut checked = 0;
    for case in cases().iter().filter(|c| c.pose == Pose::Rest && untransformed(c)) {
        let d = case.mesh.diagonal();
        for (n, p) in &case.landmarks {
            let Some(stem) = n.strip_suffix(" l") else { continue };
            let q = case.landmark(&format!("{stem} r")).unwrap();
            assert!(p.x < 0.0 && q.x > 0.0, "{}: '{n}' at x = {}, its partner at {}", case.name, p.x, q.x);
            // built as exact mirror images on the implicit surface, each then snapped to the mesh
            let limit = 2.0 * case.snap_distance * d + 1e-9 * d;
            assert!((mirror(*p) - q).length() <= limit, "{}: '{n}' and its partner are {:.2e} D from mirror images", case.name, (mirror(*p) - q).length() / d);
            checked += 1;
        }
        for (n, p) in &case.landmarks {
            if !n.ends_with(" l") && !n.ends_with(" r") {
                assert!(p.x.abs() <= case.snap_distance * d + 1e-9 * d, "{}: '{n}' off the middle (x = {})", case.name, p.x);
            }
        }
        // the surface is its own mirror image (the triangulation is not: decimation breaks ties by
        // vertex number; nor are the holes of an open case)
        if case.open {
            continue;
        }
        let bvh = Bvh::new(&case.mesh);
        let worst = case.mesh.positions.iter().map(|p| bvh.closest_point(mirror(*p)).unwrap().distance).fold(0.0, f64::max);
        assert!(worst <= 5e-3 * d, "{}: the surface is {:.2e} D from its mirror image", case.name, worst / d);
    }
    assert!(checked >= 7 * 10, "{checked} pairs checked");
}

/// What the presets say of where each target sits on the cow, checked on every untransformed case in
/// its own frame (+y up, facing -z).
#[test]
fn landmarks_sit_where_the_presets_put_them() {
    for case in cases().iter().filter(|c| untransformed(c)) {
        let name = &case.name;
        let at = |n: &str| case.landmark(n).unwrap();
        let (lo, hi) = case.mesh.bounding_box();
        let height = hi.y - lo.y;
        for s in ["l", "r"] {
            let f = |n: &str| at(&format!("{n} {s}"));
            let sign = if s == "l" { -1.0 } else { 1.0 };
            assert!(sign * f("shoulder").x > 0.0 && sign * f("hip").x > 0.0, "{name}: {s} side");
            if case.pose == Pose::Rest {
                // hands are the front feet, feet the hind feet, on the ground
                assert!(f("hand").y < 0.12 * height && f("foot").y < 0.12 * height && f("heel").y < 0.2 * height, "{name}: {s} feet off the ground");
                assert!(f("hand").z < f("foot").z, "{name}: the hand ahead of the foot");
                assert!(f("heel").z > f("foot").z, "{name}: the heel behind the toes");
                assert!(f("shoulder").z < f("hip").z && f("elbow").z < f("knee").z, "{name}: front leg ahead of the hind");
                assert!(f("knee").z < f("heel").z, "{name}: the knee in front of the hind foot's heel");
                assert!(f("elbow").y < f("shoulder").y && f("knee").y < f("hip").y, "{name}: joints below the roots");
                assert!(f("armpit").x.abs() < f("shoulder").x.abs(), "{name}: the armpit inside the shoulder");
                assert!(f("groin").z < at("crotch").z && f("groin").z > at("chest").z, "{name}: the groin between the chest and the crotch");
            }
        }
        if case.pose == Pose::Rest {
            let nose = at("nose");
            assert!(case.landmarks.iter().all(|(n, p)| n == "nose" || p.z > nose.z), "{name}: the nose is the most forward landmark");
            assert!(at("head top").y > at("chin").y && at("head top").y > at("nape").y - 0.2 * height, "{name}: the head's top and chin");
            assert!(at("upper back").y > at("chest").y && at("lower back").y > at("belly").y, "{name}: back above belly");
            assert!(at("chest").z < at("belly").z && at("belly").z < at("crotch").z, "{name}: chest, belly, crotch from front to back");
            assert!(at("upper back").z < at("lower back").z, "{name}: upper back in front of the lower back");
            assert!(["crotch", "lower back", "belly", "chest"].iter().all(|n| at(n).z < at("rump").z), "{name}: the rump at the back");
        }
        // loops: bottom, left (-x), top, right (+x), around the torso front to back, then the neck
        for (l, points) in &case.loops {
            if case.pose == Pose::Rest || l != "neck" {
                assert!(points[0].y < points[2].y, "{name}: loop '{l}' goes bottom first, top third");
            }
            if case.pose != Pose::HeadTurned || l != "neck" {
                assert!(points[1].x < 0.0 && points[3].x > 0.0, "{name}: loop '{l}' goes left second, right fourth");
            }
        }
        let z = |l: &str| case.loop_points(l).unwrap().iter().map(|p| p.z).sum::<f64>() / 4.0;
        if case.pose != Pose::Sit {
            assert!(z("neck") < z("chest") && z("chest") < z("waist") && z("waist") < z("hips"), "{name}: loops in order along the body");
        }
        // the poses, seen on the landmarks
        match case.pose {
            Pose::Sit => {
                let (u, l) = (at("upper back"), at("lower back"));
                let tilt = (u.y - l.y).atan2(l.z - u.z).to_degrees();
                assert!((30.0..=50.0).contains(&tilt), "{name}: the torso tilted {tilt:.0} degrees");
            }
            Pose::HeadTurned => assert!(at("nose").x < -0.05 * height, "{name}: the head turned to the left"),
            Pose::Grazing => assert!(at("nose").y < 0.4 * height, "{name}: the head lowered ({:.2} of the height)", at("nose").y / height),
            Pose::Walk => assert!((at("hand l").z - at("hand r").z).abs() > 0.02 * height, "{name}: the front feet apart"),
            _ => {}
        }
    }
}

#[test]
fn sizes_follow_the_breeds() {
    let all = zoo::breeds();
    for case in cases() {
        let name = &case.name;
        let (lo, hi) = case.mesh.bounding_box();
        let d = case.mesh.diagonal();
        if !untransformed(case) {
            continue; // (the box of a turned box is larger than the turned mesh's)
        }
        // the mesh fills the skeleton's box (the polygonization loses little at the tips)
        let (blo, bhi) = case.skeleton_box;
        assert!((lo - blo).abs().max_element() < 0.03 * d && (hi - bhi).abs().max_element() < 0.03 * d, "{name}: mesh box {lo:?}..{hi:?}, skeleton box {blo:?}..{bhi:?}");
        let breed = &all.iter().find(|(n, _)| *n == case.breed).unwrap().1;
        let (width, height, length) = (hi.x - lo.x, hi.y - lo.y, hi.z - lo.z);
        assert!(width > 2.0 * breed.chest_radius.max(breed.hip_radius) * 0.95, "{name}: width {width}");
        if case.pose == Pose::Rest {
            assert!(
                length > breed.body_length + breed.chest_radius
                    && length < breed.body_length + 2.5 * (breed.neck_length + breed.snout_length + breed.head_radius * 2.0 + breed.tail_length + breed.chest_radius),
                "{name}: length {length}"
            );
            assert!(
                height > breed.leg_length + breed.hip_radius
                    && height < breed.leg_length * breed.front_legs + breed.chest_radius + breed.neck_length + 3.0 * breed.head_radius + 0.1,
                "{name}: height {height}"
            );
            assert!(lo.y.abs() < 0.01 * d, "{name}: standing on y = 0 (lowest point at {})", lo.y);
            let torso = height / length;
            match case.breed.as_str() {
                "dachshund" => assert!(torso < 0.6, "{name}: height / length {torso:.2}"),
                "giraffe" => assert!(torso > 1.1, "{name}: height / length {torso:.2}"),
                _ => assert!((0.4..1.6).contains(&torso), "{name}: height / length {torso:.2}"),
            }
        }
    }
    // the cow is about the size of the preset's spot (a bit under 2 units long) or larger, the cat smaller
    let length = |n: &str| {
        let c = cases().iter().find(|c| c.name == n).unwrap();
        let (lo, hi) = c.mesh.bounding_box();
        hi.z - lo.z
    };
    assert!(length("cow_rest") > 1.7 && length("cow_rest") < 4.0);
    assert!(length("dachshund_rest") < 1.2 && length("giraffe_rest") > 2.0);
}

#[test]
fn similarities_move_the_mesh_landmarks_and_loops_together() {
    let cases = cases();
    let mut checked = 0;
    for case in cases.iter().filter(|c| !untransformed(c)) {
        let base = cases.iter().find(|b| untransformed(b) && case.name.starts_with(&format!("{}_", b.name))).unwrap_or_else(|| panic!("{}: its base case", case.name));
        let map = |p: DVec3| case.rotation * p * case.scale + case.translation;
        let d = case.mesh.diagonal();
        assert!((d - base.mesh.diagonal() * case.scale).abs() < 0.3 * d, "{}: diagonal", case.name);
        assert_eq!(case.mesh.triangles, base.mesh.triangles);
        for (p, q) in base.mesh.positions.iter().zip(&case.mesh.positions) {
            assert!((map(*p) - *q).length() <= 1e-9 * d);
        }
        for ((n, p), (m, q)) in base.landmarks.iter().zip(&case.landmarks) {
            assert_eq!(n, m);
            assert!((map(*p) - *q).length() <= 1e-9 * d, "{}: '{n}'", case.name);
        }
        for ((_, ps), (_, qs)) in base.loops.iter().zip(&case.loops) {
            for (p, q) in ps.iter().zip(qs) {
                assert!((map(*p) - *q).length() <= 1e-9 * d);
            }
        }
        let ratio = signed_volume(&case.mesh) / signed_volume(&base.mesh);
        assert!((ratio / case.scale.powi(3) - 1.0).abs() < 1e-6, "{}: volume ratio {ratio}", case.name);
        checked += 1;
    }
    assert!(checked >= 4);
    // the transforms asked for: x100 units, a quarter turn about y, z up
    let find = |n: &str| cases.iter().find(|c| c.name == n).unwrap_or_else(|| panic!("no case {n}"));
    assert_eq!(find("cow_rest_x100").scale, 100.0);
    let turned = find("horse_walk_turn90");
    assert!((turned.rotation * DVec3::NEG_Z - DVec3::NEG_X).length() < 1e-12, "turned 90 degrees: it faces -x");
    let zup = find("dog_sit_zup");
    assert!((zup.rotation * DVec3::Y - DVec3::Z).length() < 1e-12, "z up");
}

#[test]
fn job_files_take_the_case_targets_and_keep_the_sources() {
    let human = preset("shirt-human-to-cow.job.json");
    let case = cases().iter().find(|c| c.name == "dog_walk").unwrap();
    let job = zoo::job_json(case, &human, None);
    assert_eq!(job["target_body"]["uri"], "dog_walk.obj");
    assert_eq!(job["source_body"], human["source_body"]);
    assert_eq!(job["garments"], human["garments"]);
    let parsed = Job::parse(&job.to_string(), "dog_walk.job.json").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(parsed.markers.len(), 28);
    assert_eq!(parsed.loops.len(), 4);
    for (m, h) in job["markers"].as_array().unwrap().iter().zip(human["markers"].as_array().unwrap()) {
        assert_eq!(m["source"], h["source"]);
        let p = case.landmark(m["name"].as_str().unwrap()).unwrap();
        assert_eq!(m["target"], serde_json::json!([p.x, p.y, p.z]));
    }
    for (l, h) in job["loops"].as_array().unwrap().iter().zip(human["loops"].as_array().unwrap()) {
        assert_eq!(l["source"], h["source"]);
        let points = case.loop_points(l["name"].as_str().unwrap()).unwrap();
        assert_eq!(l["target"], serde_json::Value::Array(points.iter().map(|p| serde_json::json!([p.x, p.y, p.z])).collect()));
    }
    // perturbed: seeded, within the reach (plus the snap), back on the surface, and not all in place
    let d = case.mesh.diagonal();
    let a = zoo::job_json(case, &human, Some((0.02, 7)));
    assert_eq!(a, zoo::job_json(case, &human, Some((0.02, 7))), "the same seed, the same job");
    assert_ne!(a, zoo::job_json(case, &human, Some((0.02, 8))), "another seed, another job");
    let bvh = Bvh::new(&case.mesh);
    let mut moved = 0;
    for m in a["markers"].as_array().unwrap() {
        let t = m["target"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect::<Vec<_>>();
        let t = DVec3::new(t[0], t[1], t[2]);
        let p = case.landmark(m["name"].as_str().unwrap()).unwrap();
        assert!((t - p).length() <= 2.0 * 0.02 * d + 1e-9, "moved {:.3} D", (t - p).length() / d);
        assert!(bvh.closest_point(t).unwrap().distance <= 1e-9 * d);
        moved += ((t - p).length() > 1e-4 * d) as usize;
    }
    assert!(moved >= 20, "{moved} of 28 markers moved");
    // a marker name the case lacks loses its target (the transfer suggests it)
    let mut odd = human.clone();
    odd["markers"][0]["name"] = "tail tip".into();
    assert!(zoo::job_json(case, &odd, None)["markers"][0].get("target").is_none());
}

#[test]
fn generation_is_deterministic() {
    // (its speed is not a test's business, issue 24: the zoo example prints the build time)
    let breed = zoo::Breed::horse();
    let a = zoo::build(&breed, Pose::Walk, true);
    let b = zoo::build(&breed, Pose::Walk, true);
    assert_eq!(a.name, "horse_walk_open");
    assert_eq!(a.mesh.positions, b.mesh.positions);
    assert_eq!(a.mesh.triangles, b.mesh.triangles);
    assert_eq!(a.landmarks, b.landmarks);
    assert_eq!(a.loops, b.loops);
    let from_list = cases().iter().find(|c| c.name == "cow_rest").unwrap();
    assert_eq!(zoo::build(&zoo::Breed::cow(), Pose::Rest, false).mesh.positions, from_list.mesh.positions);
    // the OBJ text reads back as the same mesh
    let text = zoo::obj_text(&a.mesh);
    let back = garment_solver::import::read_mesh("horse.obj", text.as_bytes(), &|_| None).unwrap();
    assert_eq!(back.positions, a.mesh.positions);
    assert_eq!(back.triangles, a.mesh.triangles);
}
