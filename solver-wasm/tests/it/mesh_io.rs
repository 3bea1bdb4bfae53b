//! Import, welding, topology, closest points and export on the shipped meshes and on small files
//! written here. The same cases run natively (`cargo test`) and in wasm (`wasm-pack test --node`).

use garment_solver::bvh::{closest_point_on_triangle, Bvh};
use garment_solver::gltf_export::{write_glb, ExportItem};
use garment_solver::import::read_mesh;
use garment_solver::inspect::{mesh_figures, MeshFigures};
use garment_solver::mesh::Mesh;
use garment_solver::topology::Topology;
use glam::DVec3;
use wasm_bindgen_test::wasm_bindgen_test;

const BODY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_base.obj");
const SHIRT: &[u8] = include_bytes!("../../../public/assets/garments/shirt.obj");
const FOX: &[u8] = include_bytes!("../../../public/assets/quadrupeds/fox/Fox.glb");
const COW: &[u8] = include_bytes!("../../../public/assets/quadrupeds/spot/spot.obj");
const PROXY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_proxy1591.obj");

fn load(name: &str, bytes: &[u8]) -> Mesh {
    match read_mesh(name, bytes, &|_| None) {
        Ok(mesh) => mesh,
        Err(e) => panic!("{name} failed to load: {e}"),
    }
}

fn figures(mesh: &Mesh) -> MeshFigures {
    mesh_figures(mesh, &Topology::new(mesh))
}

fn load_error(name: &str, bytes: &[u8]) -> String {
    match read_mesh(name, bytes, &|_| None) {
        Ok(_) => panic!("{name} should have been refused"),
        Err(e) => {
            assert!(e.is_input(), "{name}: expected an input error, got {e}");
            e.to_string()
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn makehuman_base_figures() {
    let f = figures(&load("makehuman_base.obj", BODY));
    assert_eq!((f.vertices, f.triangles, f.components, f.boundary_loops), (13_380, 26_756, 1, 0));
    assert!(f.closed);
    assert_eq!(f.non_manifold_edges, 0);
    assert!(f.has_uvs && f.uv_wedges > f.vertices, "a closed body with UVs has seams: {} wedges", f.uv_wedges);
}

#[wasm_bindgen_test(unsupported = test)]
fn shirt_has_four_openings() {
    let mesh = load("shirt.obj", SHIRT);
    let topology = Topology::new(&mesh);
    let f = mesh_figures(&mesh, &topology);
    assert_eq!((f.vertices, f.triangles, f.boundary_loops), (810, 1_528, 4));
    assert!(!f.closed);
    // Every boundary loop is a cycle of boundary edges, in order.
    for cycle in &topology.boundary_loops {
        assert!(cycle.len() >= 3);
        for k in 0..cycle.len() {
            let (a, b) = (cycle[k], cycle[(k + 1) % cycle.len()]);
            assert!(topology.one_ring(a).contains(&b), "loop step {a}->{b} is not an edge");
        }
    }
    let loop_vertices: usize = topology.boundary_loops.iter().map(Vec::len).sum();
    assert_eq!(loop_vertices, topology.boundary_edge_count());
}

#[wasm_bindgen_test(unsupported = test)]
fn fox_glb_welds_to_a_closed_mesh() {
    let mesh = load("Fox.glb", FOX);
    let f = figures(&mesh);
    assert_eq!((f.vertices, f.triangles), (290, 576));
    assert!(f.closed, "{f:?}");
    assert!(f.has_uvs && f.has_texture);
    assert_eq!(mesh.texture.as_ref().map(|t| t.mime_type.as_str()), Some("image/png"));
    // The file's 1,728 corners map onto the 290 welded vertices.
    assert_eq!(mesh.file_vertex_to_vertex.len(), 1_728);
    assert!(mesh.file_vertex_to_vertex.iter().all(|&v| v < 290));
}

#[wasm_bindgen_test(unsupported = test)]
fn cow_is_closed_genus_zero() {
    let mesh = load("spot.obj", COW);
    let topology = Topology::new(&mesh);
    let f = mesh_figures(&mesh, &topology);
    assert_eq!((f.vertices, f.triangles), (2_930, 5_856));
    assert!(f.closed);
    // Euler characteristic V - E + F = 2 for a closed genus-0 surface.
    let euler = f.vertices as i64 - topology.edges.len() as i64 + f.triangles as i64;
    assert_eq!(euler, 2);
}

#[wasm_bindgen_test(unsupported = test)]
fn proxy_has_several_parts_and_holes() {
    let f = figures(&load("makehuman_proxy1591.obj", PROXY));
    assert_eq!((f.components, f.boundary_loops), (2, 4), "{f:?}");
    assert!(!f.closed);
}

#[wasm_bindgen_test(unsupported = test)]
fn obj_polygons_negative_indices_and_groups() {
    // A unit cube: quads, a pentagon-free fan check, negative indices and groups.
    let text = b"o cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
        g bottom\nf 1 4 3 2\ng top\nf -4 -3 -2 -1\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
    let mesh = load("cube.obj", text);
    let topology = Topology::new(&mesh);
    assert_eq!((mesh.vertex_count(), mesh.triangle_count()), (8, 12));
    assert!(topology.is_closed());
    // Fan from the first corner, in file order: face 1 = (1 4 3 2) gives (0 3 2), (0 2 1).
    assert_eq!(&mesh.triangles[..2], &[[0, 3, 2], [0, 2, 1]]);
    // The negative-index face is (5 6 7 8).
    assert_eq!(mesh.triangles[2], [4, 5, 6]);
    let outward = mesh.face_normals()[0];
    assert!(outward.z < -0.99, "bottom face points down: {outward:?}");
    // A pentagon splits into 3 triangles.
    let pentagon = load("pentagon.obj", b"v 0 0 0\nv 1 0 0\nv 1.5 1 0\nv 0.5 2 0\nv -0.5 1 0\nf 1 2 3 4 5\n");
    assert_eq!(pentagon.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
}

#[wasm_bindgen_test(unsupported = test)]
fn uv_seams_become_wedges() {
    // Two triangles sharing an edge whose UVs differ across it: 4 vertices, 6 wedges.
    let text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 0.5 0.5\nvt 0.6 0.6\nvt 1 1\n\
        f 1/1 2/2 3/3\nf 2/4 4/6 3/5\n";
    let mesh = load("seam.obj", text);
    assert_eq!(mesh.vertex_count(), 4);
    assert_eq!(mesh.uvs.len(), 6);
    assert_eq!(mesh.uv_vertex[mesh.triangle_uvs[1][0] as usize], 1);
    // OBJ's v is flipped into glTF's convention.
    assert_eq!(mesh.uvs[mesh.triangle_uvs[0][2] as usize].y, 0.0);
    assert_eq!(mesh.uvs[mesh.triangle_uvs[0][0] as usize].y, 1.0);
}

#[wasm_bindgen_test(unsupported = test)]
fn welding_is_relative_to_the_bounding_box() {
    // The same split-vertex square at millimetre and kilometre scale welds the same way.
    for scale in [1e-3, 1.0, 1e3] {
        let s = |x: f64| x * scale;
        let text = format!("v 0 0 0\nv {a} 0 0\nv 0 {a} 0\nv {a} 0 0\nv {a} {a} 0\nv 0 {a} 0\nf 1 2 3\nf 4 5 6\n", a = s(1.0));
        let mesh = load("square.obj", text.as_bytes());
        assert_eq!(mesh.vertex_count(), 4, "scale {scale}");
        assert_eq!(Topology::new(&mesh).edges.len(), 5);
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn bad_files_get_clear_errors() {
    let message = load_error("broken.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    assert!(message.contains("broken.obj, line 4") && message.contains("vertex 9"), "{message}");
    let message = load_error("nan.obj", b"v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    assert!(message.contains("line 1") && message.contains("not finite"), "{message}");
    let message = load_error("text.obj", b"hello world, I am not a mesh\n");
    assert!(message.contains("no faces"), "{message}");
    let message = load_error("empty.glb", b"");
    assert!(message.contains("empty"), "{message}");
    let message = load_error("truncated.glb", &FOX[..FOX.len() / 2]);
    assert!(message.contains("truncated.glb"), "{message}");
    let message = load_error("bad.gltf", b"{ \"asset\": { \"version\": \"2.0\" }, \"meshes\": [ }");
    assert!(message.contains("bad.gltf") && message.contains("JSON"), "{message}");
    let message = load_error("mesh.stl", b"solid");
    assert!(message.contains("unknown mesh format"), "{message}");
    let message = load_error("line.obj", b"v 0 0 0\nv 1 0 0\nf 1 2\n");
    assert!(message.contains("at least 3 corners"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn gltf_with_a_missing_external_buffer_names_it() {
    let json = br#"{"asset":{"version":"2.0"},"buffers":[{"uri":"body.bin","byteLength":36}],
        "bufferViews":[{"buffer":0,"byteLength":36}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0}"#;
    let message = load_error("body.gltf", json);
    assert!(message.contains("body.bin") && message.contains("missing"), "{message}");
    // With the buffer supplied, the non-indexed triangle loads, node transform applied.
    let mut bin = Vec::new();
    for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    let moved = String::from_utf8_lossy(json).replace(r#"{"mesh":0}"#, r#"{"mesh":0,"translation":[0,0,5]}"#);
    let mesh = read_mesh("body.gltf", moved.as_bytes(), &|name| (name == "body.bin").then(|| bin.clone()));
    let mesh = mesh.unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(mesh.triangle_count(), 1);
    assert!(mesh.positions.iter().all(|p| p.z == 5.0));
    // Draco-compressed files are refused with a hint.
    let draco =
        String::from_utf8_lossy(json).replace(r#""asset""#, r#""extensionsUsed":["KHR_draco_mesh_compression"],"extensionsRequired":["KHR_draco_mesh_compression"],"asset""#);
    let message = load_error("draco.gltf", draco.as_bytes());
    assert!(message.contains("Draco"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn closest_points_match_brute_force() {
    let mesh = load("spot.obj", COW);
    let bvh = Bvh::new(&mesh);
    let (lo, hi) = mesh.bounding_box();
    let mut seed = 12345u64;
    let mut random = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..200 {
        let q = lo - (hi - lo) * 0.2 + (hi - lo) * 1.4 * DVec3::new(random(), random(), random());
        let hit = bvh.closest_point(q).expect("non-empty mesh");
        let brute = (0..mesh.triangle_count())
            .map(|f| {
                let [a, b, c] = mesh.triangle_positions(f);
                closest_point_on_triangle(q, a, b, c).0.distance(q)
            })
            .fold(f64::INFINITY, f64::min);
        assert!((hit.distance - brute).abs() <= 1e-12 * (1.0 + brute), "{} vs {brute}", hit.distance);
        assert!((hit.point.position(&mesh) - hit.position).length() < 1e-9);
        let sum: f64 = hit.point.barycentric.iter().sum();
        assert!((sum - 1.0).abs() < 1e-12 && hit.point.barycentric.iter().all(|&w| w >= -1e-12));
    }
    // A filter restricts the candidates: only upward-facing triangles.
    let normals = mesh.face_normals();
    let q = DVec3::new(0.0, lo.y - 1.0, 0.0);
    let up = bvh.closest_point_filtered(q, f64::INFINITY, &|f| normals[f as usize].y > 0.5).expect("some face points up");
    assert!(normals[up.point.face as usize].y > 0.5);
}

#[wasm_bindgen_test(unsupported = test)]
fn export_then_import_gives_back_the_same_mesh() {
    for (name, bytes) in [("shirt.obj", SHIRT), ("Fox.glb", FOX)] {
        let mesh = load(name, bytes);
        let item = ExportItem { name: mesh.name.clone(), buffers: mesh.render_buffers(), texture: mesh.texture.clone(), material_name: mesh.material_name.clone() };
        let glb = write_glb(&[item]).unwrap_or_else(|e| panic!("{e}"));
        let back = load("back.glb", &glb);
        assert_eq!(back.triangles, mesh.triangles, "{name}: indices");
        assert_eq!(back.vertex_count(), mesh.vertex_count());
        for (p, q) in back.positions.iter().zip(&mesh.positions) {
            assert_eq!(*p, q.as_vec3().as_dvec3(), "{name}: positions survive exactly (as f32)");
        }
        assert_eq!(back.triangle_uvs, mesh.triangle_uvs, "{name}: wedges");
        for (u, v) in back.uvs.iter().zip(&mesh.uvs) {
            assert_eq!(*u, v.as_vec2().as_dvec2(), "{name}: UVs survive exactly (as f32)");
        }
        assert_eq!(back.texture, mesh.texture);
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn export_refuses_non_finite_values() {
    let mesh = load("shirt.obj", SHIRT);
    let mut buffers = mesh.render_buffers();
    buffers.positions[30] = f32::NAN;
    let item = ExportItem { name: "shirt".into(), buffers, texture: None, material_name: None };
    let message = write_glb(&[item]).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(message.contains("render vertex 10"), "{message}");
}
