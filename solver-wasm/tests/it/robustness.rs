//! Robustness (issue 8): every bad input the importers, the job parser and the pipeline can meet gets
//! a clear error naming the file or element (or is handled, with a warning where something was
//! changed), and every input the fuzzers kept replays here without a panic. Each case is one row of
//! `docs/robustness.md`; `cargo test --release --test robustness -- --nocapture` prints the messages
//! the table quotes (lines starting `case |`).

#[cfg(not(target_arch = "wasm32"))]
use std::path::Path;

use garment_solver::error::Error;
use garment_solver::import::{check_file_size, check_triangle_count, limits_text, read_mesh, MAX_FILE_BYTES, MAX_TRIANGLES};
use garment_solver::inspect::mesh_figures;
use garment_solver::job::Job;
use garment_solver::mesh::Mesh;
use garment_solver::pcg::{PcgOptions, SpdSolver};
use garment_solver::preconditioner::PreconditionerKind;
use garment_solver::sparse::Triplets;
use garment_solver::topology::Topology;
use garment_solver::transfer::run_transfer;
use glam::DVec3;
use wasm_bindgen_test::wasm_bindgen_test;

use crate::support::meshes;
use meshes::sphere_obj;

const FOX: &[u8] = include_bytes!("../../../public/assets/quadrupeds/fox/Fox.glb");
const SHIRT: &[u8] = include_bytes!("../../../public/assets/garments/shirt.obj");
const PRESETS: [(&str, &str); 5] = [
    ("shirt-human-to-cow", include_str!("../../../public/presets/shirt-human-to-cow.job.json")),
    ("shirt-human-to-fox", include_str!("../../../public/presets/shirt-human-to-fox.job.json")),
    ("pants-human-to-cow", include_str!("../../../public/presets/pants-human-to-cow.job.json")),
    ("shirt-and-pants-human-to-cow", include_str!("../../../public/presets/shirt-and-pants-human-to-cow.job.json")),
    ("shirt-and-pants-human-to-female", include_str!("../../../public/presets/shirt-and-pants-human-to-female.job.json")),
];
const TETRA_GLB: &[u8] = include_bytes!("../../fuzz/seeds/gltf/tetra.glb");
const TETRA_GLTF: &str = include_str!("../../fuzz/seeds/gltf/tetra-data-uri.gltf");

/// Prints a case's message for the docs table.
fn note(case: &str, message: &str) {
    println!("case | {case} | {message}");
}

fn refused(case: &str, name: &str, bytes: &[u8]) -> String {
    refused_with(case, name, bytes, &|_| None)
}

fn refused_with(case: &str, name: &str, bytes: &[u8], resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> String {
    match read_mesh(name, bytes, resolve) {
        Ok(_) => panic!("{case}: {name} should have been refused"),
        Err(e) => {
            assert!(e.is_input(), "{case}: expected an input error, got {e}");
            let message = e.to_string();
            assert!(message.starts_with(name), "{case}: the message must name the file first: {message}");
            assert!(!message.contains('\n'), "{case}: one line: {message}");
            note(case, &message);
            message
        }
    }
}

fn loaded(case: &str, name: &str, bytes: &[u8]) -> Mesh {
    match read_mesh(name, bytes, &|_| None) {
        Ok(mesh) => {
            note(case, &format!("loads; warnings: {}", if mesh.warnings.is_empty() { "none".into() } else { mesh.warnings.join(" / ") }));
            mesh
        }
        Err(e) => panic!("{case}: {name} should load: {e}"),
    }
}

fn warned<'a>(case: &str, mesh: &'a Mesh, needle: &str) -> &'a str {
    mesh.warnings.iter().find(|w| w.contains(needle)).unwrap_or_else(|| panic!("{case}: no warning with '{needle}' in {:?}", mesh.warnings))
}

/// An OBJ of the given vertices and one-based faces.
fn obj(positions: &[[f64; 3]], faces: &[[usize; 3]]) -> String {
    let mut text = String::new();
    for p in positions {
        text.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    for f in faces {
        text.push_str(&format!("f {} {} {}\n", f[0], f[1], f[2]));
    }
    text
}

/// The tetra seed's JSON with `from` replaced by `to`.
fn gltf_with(from: &str, to: &str) -> String {
    assert!(TETRA_GLTF.contains(from), "the tetra seed has no {from}");
    TETRA_GLTF.replacen(from, to, 1)
}

// ---- files ------------------------------------------------------------------------------------

#[wasm_bindgen_test(unsupported = test)]
fn empty_files_say_so() {
    for name in ["empty.obj", "empty.glb", "empty.gltf"] {
        let message = refused(&format!("empty file ({name})"), name, b"");
        assert!(message.contains("empty"), "{message}");
    }
    let message = refused("only whitespace (.obj)", "blank.obj", b"\n\n   \n");
    assert!(message.contains("no faces"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn truncated_and_corrupt_glb_are_refused() {
    let message = refused("truncated .glb (half of the Fox)", "fox.glb", &FOX[..FOX.len() / 2]);
    // In words, with the two sizes, not the parser's debug text ("Length { length: ..., length_read: ... }").
    let half = FOX.len() / 2;
    assert!(message.contains(&format!("the file is truncated: its .glb header says {} bytes, but it has {half}", FOX.len())), "{message}");
    assert!(!message.contains('{') && !message.contains("length_read"), "{message}");
    let message = refused("truncated .glb (12-byte header only)", "head.glb", &FOX[..12]);
    assert!(message.contains("head.glb"), "{message}");
    let mut corrupt = TETRA_GLB.to_vec();
    corrupt[12..20].copy_from_slice(b"\xff\xff\xff\x7fJUNK");
    let message = refused("corrupt .glb (chunk header)", "corrupt.glb", &corrupt);
    assert!(message.contains("corrupt"), "{message}");
    let mut flipped = TETRA_GLB.to_vec();
    let json_start = 20;
    flipped[json_start + 3] = b'#';
    let message = refused("corrupt .glb (JSON chunk)", "bits.glb", &flipped);
    assert!(message.contains("JSON") || message.contains("glTF"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn bad_gltf_json_names_the_place() {
    let message = refused("bad JSON in .gltf", "bad.gltf", b"{ \"asset\": { \"version\": \"2.0\" }, \"meshes\": [ }");
    assert!(message.contains("JSON") && message.contains("line 1"), "{message}");
    let message = refused("text that is not a mesh (.gltf)", "notes.gltf", b"shopping list: milk, eggs");
    assert!(message.contains("not a glTF file"), "{message}");
    let message = refused("glTF JSON of a wrong type", "typed.gltf", gltf_with("\"count\":4", "\"count\":\"four\"").as_bytes());
    assert!(message.contains("typed.gltf"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn missing_side_files_are_named() {
    let external = include_str!("../../fuzz/seeds/gltf/tetra-external.gltf");
    let message = refused("missing .bin buffer", "tetra.gltf", external.as_bytes());
    assert!(message.contains("tetra.bin") && message.contains("missing"), "{message}");
    let short = |name: &str| (name == "tetra.bin").then(|| vec![0u8; 10]);
    let message = refused_with("truncated .bin buffer", "tetra.gltf", external.as_bytes(), &short);
    assert!(message.contains("truncated") && message.contains("10 bytes"), "{message}");
    // A texture that is not there: the mesh loads untextured and the warning names the image.
    let textured = gltf_with(
        "\"buffers\"",
        "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}],\"textures\":[{\"source\":0}],\"images\":[{\"uri\":\"cloth.png\"}],\"buffers\"",
    )
    .replacen("\"mode\":4", "\"mode\":4,\"material\":0", 1);
    let mesh = loaded("missing texture image", "textured.gltf", textured.as_bytes());
    assert!(mesh.texture.is_none());
    let warning = warned("missing texture image", &mesh, "cloth.png");
    assert!(warning.contains("missing") && warning.contains("untextured"), "{warning}");
    let obj = "mtllib cloth.mtl\nusemtl cloth\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n";
    let mtl = b"newmtl cloth\nmap_Kd cloth.png\n".to_vec();
    let mesh = read_mesh("shirt.obj", obj.as_bytes(), &|name| (name == "cloth.mtl").then(|| mtl.clone())).unwrap_or_else(|e| panic!("{e}"));
    let warning = warned("missing OBJ texture", &mesh, "cloth.png");
    note("OBJ whose .mtl names a missing image", warning);
    // the .mtl itself missing: said too, not passed over in silence (issue 19)
    let mesh = read_mesh("shirt.obj", obj.as_bytes(), &|_| None).unwrap_or_else(|e| panic!("{e}"));
    assert!(mesh.texture.is_none());
    let warning = warned("missing OBJ material library", &mesh, "cloth.mtl");
    assert!(warning.contains("not provided") && warning.contains("untextured"), "{warning}");
    note("OBJ whose .mtl is missing", warning);
}

#[wasm_bindgen_test(unsupported = test)]
fn out_of_range_indices_are_refused() {
    // The tetra's 12 u16 indices sit at byte 80 of its buffer: make the first one 9 (of 4 vertices).
    let document: serde_json::Value = serde_json::from_str(TETRA_GLTF).unwrap_or_else(|e| panic!("{e}"));
    let uri = document["buffers"][0]["uri"].as_str().unwrap_or_default();
    let payload = uri.split_once(',').map(|(_, p)| p).unwrap_or_default();
    use base64::Engine;
    let mut bin = base64::engine::general_purpose::STANDARD.decode(payload).unwrap_or_else(|e| panic!("{e}"));
    bin[80] = 9;
    let patched = TETRA_GLTF.replacen(payload, &base64::engine::general_purpose::STANDARD.encode(&bin), 1);
    let message = refused("glTF index out of range", "indices.gltf", patched.as_bytes());
    assert!(message.contains("index 9") && message.contains("4 vertices"), "{message}");
    let message = refused("OBJ face index out of range", "broken.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    assert!(message.contains("line 4") && message.contains("vertex 9"), "{message}");
    let message = refused("OBJ face index zero", "zero.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
    assert!(message.contains("line 4") && message.contains("vertex 0"), "{message}");
    let message = refused("OBJ UV index out of range", "uv.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n");
    assert!(message.contains("line 5") && message.contains("texture coordinate 2"), "{message}");
    let message = refused("OBJ index not a number", "word.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 three\n");
    assert!(message.contains("line 4") && message.contains("not a number"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_dangling_accessor_is_refused_not_a_panic() {
    // Found by the glTF fuzzer: the gltf crate's validation panicked on a POSITION accessor that the
    // file does not have (fuzz/regressions/gltf/crash-84ce...).
    let text = gltf_with("\"accessors\":[", "\"accessors\":[],\"unused\":[");
    let message = refused("attribute naming an accessor the file lacks", "dangling.gltf", text.as_bytes());
    assert!(message.contains("mesh 0, primitive 0") && message.contains("accessor 0, but the file has 0 accessors"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn accessors_of_a_type_the_reader_cannot_read_are_refused() {
    // Found by the glTF fuzzer: float indices made the gltf crate's reader hit `unreachable!()`
    // (fuzz/regressions/gltf/crash-3135...).
    let message = refused("float indices", "float.gltf", gltf_with("\"componentType\":5123", "\"componentType\":5126").as_bytes());
    assert!(message.contains("the indices (accessor 2) is Scalar F32") && message.contains("unsigned"), "{message}");
    let message = refused(
        "signed texture coordinates",
        "signed.gltf",
        gltf_with("\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"", "\"componentType\":5122,\"count\":4,\"type\":\"VEC2\"").as_bytes(),
    );
    assert!(message.contains("TEXCOORD_0"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn primitive_modes_other_than_triangles() {
    let message = refused("glTF with only LINES", "lines.gltf", gltf_with("\"mode\":4", "\"mode\":1").as_bytes());
    assert!(message.contains("Lines") && message.contains("export the mesh as triangles"), "{message}");
    let message = refused("glTF with only POINTS", "points.gltf", gltf_with("\"mode\":4", "\"mode\":0").as_bytes());
    assert!(message.contains("Points"), "{message}");
    // Strips and fans are unrolled into triangles.
    let strip = loaded("glTF TRIANGLE_STRIP", "strip.gltf", include_bytes!("../../fuzz/seeds/gltf/tetra-strip.gltf"));
    assert_eq!(strip.triangle_count(), 10);
    let fan = loaded("glTF TRIANGLE_FAN", "fan.gltf", gltf_with("\"mode\":4", "\"mode\":6").as_bytes());
    assert_eq!(fan.triangle_count(), 10);
}

#[wasm_bindgen_test(unsupported = test)]
fn compressed_gltf_says_how_to_export() {
    for (extension, word) in [("KHR_draco_mesh_compression", "Draco"), ("EXT_meshopt_compression", "meshopt")] {
        let text = gltf_with("\"asset\"", &format!("\"extensionsUsed\":[\"{extension}\"],\"extensionsRequired\":[\"{extension}\"],\"asset\""));
        let message = refused(&format!("{word}-compressed glTF"), "compressed.gltf", text.as_bytes());
        assert!(message.contains(extension) && message.contains(word) && message.contains("without"), "{message}");
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn text_that_is_not_a_mesh() {
    let message = refused("text that is not a mesh (.obj)", "readme.obj", b"Hello, this is a README, not a mesh.\n");
    assert!(message.contains("no faces") || message.contains("unknown"), "{message}");
    let message = refused("binary data named .obj", "photo.obj", &[0xff, 0xd8, 0xff, 0xe0, 0, 16, b'J', b'F']);
    assert!(message.contains("not a text file"), "{message}");
    let message = refused("a .glb named .obj", "fox.obj", FOX);
    assert!(message.contains("rename it to .glb"), "{message}");
    let message = refused("text named .glb", "notes.glb", b"just words");
    assert!(message.contains("notes.glb"), "{message}");
    let message = refused("unknown extension", "mesh.stl", b"solid cube");
    assert!(message.contains("unknown mesh format") && message.contains(".obj, .glb or .gltf"), "{message}");
}

// ---- geometry ---------------------------------------------------------------------------------

#[wasm_bindgen_test(unsupported = test)]
fn non_finite_positions_name_the_vertex() {
    let message = refused("NaN coordinate (OBJ)", "nan.obj", b"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
    assert!(message.contains("line 2") && message.contains("not finite"), "{message}");
    let message = refused("infinite coordinate (OBJ)", "inf.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 inf\nf 1 2 3\n");
    assert!(message.contains("line 3") && message.contains("not finite"), "{message}");
    let huge = "v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n";
    let message = refused("overflowing coordinate (OBJ)", "huge.obj", huge.as_bytes());
    assert!(message.contains("line 2"), "{message}");
    // glTF: a NaN float in the POSITION buffer.
    let document: serde_json::Value = serde_json::from_str(TETRA_GLTF).unwrap_or_else(|e| panic!("{e}"));
    let uri = document["buffers"][0]["uri"].as_str().unwrap_or_default();
    let payload = uri.split_once(',').map(|(_, p)| p).unwrap_or_default();
    use base64::Engine;
    let mut bin = base64::engine::general_purpose::STANDARD.decode(payload).unwrap_or_else(|e| panic!("{e}"));
    bin[12..16].copy_from_slice(&f32::NAN.to_le_bytes());
    let patched = TETRA_GLTF.replacen(payload, &base64::engine::general_purpose::STANDARD.encode(&bin), 1);
    let message = refused("NaN position (glTF buffer)", "nan.gltf", patched.as_bytes());
    assert!(message.contains("vertex 1") && message.contains("non-finite"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn degenerate_and_duplicate_faces_are_kept_and_reported() {
    let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [2.0, 0.0, 0.0]];
    let text = obj(&points, &[[1, 2, 3], [1, 2, 4], [1, 1, 3], [2, 3, 1]]);
    let mesh = loaded("zero-area and duplicate faces", "flat.obj", text.as_bytes());
    assert_eq!(mesh.triangle_count(), 4, "the file's triangles are kept, in order");
    warned("zero-area triangle", &mesh, "1 triangles have zero area");
    warned("triangle with a repeated corner", &mesh, "1 triangles have two corners at the same place");
    warned("duplicate face", &mesh, "1 triangles repeat the corners");
}

#[wasm_bindgen_test(unsupported = test)]
fn non_manifold_and_flipped_faces_are_reported() {
    // Three triangles on one edge (a fin).
    let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1.0, 0.0], [0.5, -1.0, 0.0], [0.5, 0.0, 1.0]];
    let mesh = loaded("non-manifold edge", "fin.obj", obj(&points, &[[1, 2, 3], [2, 1, 4], [1, 2, 5]]).as_bytes());
    warned("non-manifold edge", &mesh, "1 edges are shared by more than two triangles");
    assert_eq!(Topology::new(&mesh).non_manifold_edges.len(), 1);
    // Two fans meeting at one vertex (a bow tie).
    let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [-1.0, -1.0, 0.0]];
    let mesh = loaded("non-manifold vertex", "bowtie.obj", obj(&points, &[[1, 2, 3], [1, 4, 5]]).as_bytes());
    warned("non-manifold vertex", &mesh, "1 vertices join parts");
    // Two neighbours wound opposite ways.
    let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
    let mesh = loaded("flipped face", "flipped.obj", obj(&points, &[[1, 2, 3], [2, 3, 4]]).as_bytes());
    warned("flipped face", &mesh, "face opposite ways");
    let fine = read_mesh("square.obj", obj(&points, &[[1, 2, 3], [3, 2, 4]]).as_bytes(), &|_| None).unwrap_or_else(|e| panic!("{e}"));
    assert!(fine.warnings.is_empty(), "a clean square has no warnings: {:?}", fine.warnings);
}

#[wasm_bindgen_test(unsupported = test)]
fn several_parts_holes_and_open_bodies_load_with_their_figures() {
    let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [5.0, 0.0, 0.0], [6.0, 0.0, 0.0], [5.0, 1.0, 0.0]];
    let mesh = loaded("several parts", "two.obj", obj(&points, &[[1, 2, 3], [4, 5, 6]]).as_bytes());
    let figures = mesh_figures(&mesh, &Topology::new(&mesh));
    assert_eq!((figures.components, figures.boundary_loops, figures.closed), (2, 2, false));
    // The shirt is open (4 openings); loading reports them, nothing is refused.
    let shirt = loaded("open mesh with holes (the shirt)", "shirt.obj", SHIRT);
    let figures = mesh_figures(&shirt, &Topology::new(&shirt));
    assert_eq!((figures.boundary_loops, figures.closed), (4, false));
}

#[wasm_bindgen_test(unsupported = test)]
fn units_and_placement_do_not_change_the_topology() {
    let base = read_mesh("shirt.obj", SHIRT, &|_| None).unwrap_or_else(|e| panic!("{e}"));
    let base_figures = mesh_figures(&base, &Topology::new(&base));
    let text = std::str::from_utf8(SHIRT).unwrap_or_default();
    for (case, scale, offset) in [("millimetres (x1000)", 1000.0, 0.0), ("kilometres (x0.001)", 0.001, 0.0), ("far from the origin (+1e7)", 1.0, 1e7)] {
        let moved: String = text
            .lines()
            .map(|line| match line.strip_prefix("v ") {
                Some(rest) => {
                    let c: Vec<f64> = rest.split_whitespace().filter_map(|t| t.parse().ok()).collect();
                    format!("v {} {} {}\n", c[0] * scale + offset, c[1] * scale + offset, c[2] * scale)
                }
                None => format!("{line}\n"),
            })
            .collect();
        let mesh = read_mesh("shirt.obj", moved.as_bytes(), &|_| None).unwrap_or_else(|e| panic!("{case}: {e}"));
        let figures = mesh_figures(&mesh, &Topology::new(&mesh));
        assert_eq!((figures.vertices, figures.triangles, figures.boundary_loops), (base_figures.vertices, base_figures.triangles, base_figures.boundary_loops), "{case}");
        if offset > 0.0 {
            note(case, warned(case, &mesh, "from the origin"));
        } else {
            assert!(mesh.warnings.iter().all(|w| !w.contains("origin")), "{case}: {:?}", mesh.warnings);
            note(case, "loads with the same welded vertices, triangles and openings (welding is relative to the size)");
        }
    }
}

// ---- jobs -------------------------------------------------------------------------------------

const MINIMAL: &str = r#"{"version":1,"source_body":{"uri":"a.obj"},"garments":[{"uri":"g.obj"}],"target_body":{"uri":"b.obj"}"#;

fn job_refused(case: &str, text: &str) -> String {
    match Job::parse(text, "job.json") {
        Ok(_) => panic!("{case}: should be refused: {text}"),
        Err(e) => {
            assert!(e.is_input(), "{case}: {e}");
            let message = e.to_string();
            assert!(message.starts_with("job.json: "), "{case}: {message}");
            note(case, &message);
            message
        }
    }
}

fn with_loop(source: &str, target: &str) -> String {
    format!(r#"{MINIMAL},"loops":[{{"name":"waist","source":{source},"target":{target}}}]}}"#)
}

const SQUARE: &str = "[[1,0,0],[0,0,1],[-1,0,0],[0,0,-1]]";

#[wasm_bindgen_test(unsupported = test)]
fn jobs_with_unknown_keys_and_wrong_types() {
    let message = job_refused("unknown key", &format!("{MINIMAL},\"colour\":\"red\"}}"));
    assert!(message.contains("unknown field `colour`") && message.contains("line 1"), "{message}");
    let message = job_refused("unknown option key", &format!("{MINIMAL},\"options\":{{\"scale_enrgy\":\"paper\"}}}}"));
    assert!(message.contains("unknown field `scale_enrgy`"), "{message}");
    let message = job_refused("wrong type (version as text)", &MINIMAL.replace("\"version\":1", "\"version\":\"one\"").replace("}}", "}}}"));
    assert!(message.contains("\"version\"") && message.contains("invalid type"), "{message}");
    let pretty = "{\n  \"version\": 1,\n  \"source_body\": {\"uri\": \"a.obj\"},\n  \"garments\": [{\"uri\": \"g.obj\"}],\n  \"target_body\": {\"uri\": \"b.obj\"},\n  \"markers\": [{\"source\": [0, \"up\", 0], \"target\": [0, 0, 0]}]\n}";
    let message = job_refused("wrong type (a coordinate as text)", pretty);
    assert!(message.contains("\"source\"") && message.contains("line 6"), "{message}");
    let message = job_refused("missing key", r#"{"version":1,"garments":[{"uri":"g.obj"}],"target_body":{"uri":"b.obj"}}"#);
    assert!(message.contains("missing field `source_body`"), "{message}");
    let message = job_refused("not JSON", "{ version: 1 ");
    assert!(message.contains("not valid JSON"), "{message}");
    let message = job_refused("empty job file", "");
    assert!(message.contains("not valid JSON"), "{message}");
    let message = job_refused("no garments", r#"{"version":1,"source_body":{"uri":"a.obj"},"garments":[],"target_body":{"uri":"b.obj"}}"#);
    assert!(message.contains("at least one garment"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn jobs_with_bad_loops() {
    // a left-out target is suggested (issue 17); a loop without source points is refused
    let message = job_refused("loop with its source side missing", &with_loop("[]", SQUARE));
    assert!(message.contains("'waist'") && message.contains("no source points"), "{message}");
    let message = job_refused("loop with too few points", &with_loop(SQUARE, "[[0,0,0]]"));
    assert!(message.contains("'waist'") && message.contains("1 target point(s)") && message.contains("at least 2"), "{message}");
    let crossing = "[[1,0,0],[-1,0,0],[0,0,1],[0,0,-1]]";
    let job = Job::parse(&with_loop(crossing, SQUARE), "job.json").unwrap_or_else(|e| panic!("{e}"));
    let warnings = job.loop_warnings();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].contains("'waist'") && warnings[0].contains("crosses itself on the source body") && warnings[0].contains("from point 0 and from point 2"), "{warnings:?}");
    note("loop that crosses itself (a progress warning)", &warnings[0]);
    let message = job_refused("loop with a non-finite point", &with_loop(SQUARE, "[[0,0,0],[1,0,1e999]]"));
    assert!(message.contains("non-finite target point") || message.contains("not valid JSON") || message.contains("number"), "{message}");
    assert!(Job::parse(&with_loop(SQUARE, SQUARE), "job.json").is_ok());
    // Every shipped preset's loops go round without crossing (the human chest loop's back point was
    // once on the front, which this check found).
    for (file, text) in PRESETS {
        let preset = Job::parse(text, file).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(preset.loop_warnings(), Vec::<String>::new(), "{file}");
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn jobs_with_bad_markers_and_weights() {
    let message = job_refused("marker with a non-finite coordinate", &format!("{MINIMAL},\"markers\":[{{\"source\":[0,0,0],\"target\":[0,1e999,0]}}]}}"));
    assert!(message.contains("marker 0") || message.contains("number"), "{message}");
    let dab = |radius: &str, weight: &str| format!("{MINIMAL},\"texture_weights\":[{{\"garment\":0,\"center\":[0,0,0],\"radius\":{radius},\"weight\":{weight}}}]}}");
    let message = job_refused("weight below 0", &dab("1", "-2"));
    assert!(message.contains("texture weight 0") && message.contains("weight -2"), "{message}");
    let message = job_refused("radius 0", &dab("0", "2"));
    assert!(message.contains("positive radius"), "{message}");
    let message = job_refused("weight for a garment the job lacks", &format!("{MINIMAL},\"texture_weights\":[{{\"garment\":4,\"center\":[0,0,0],\"radius\":1,\"weight\":2}}]}}"));
    assert!(message.contains("garment 4"), "{message}");
}

// ---- a whole job on small meshes --------------------------------------------------------------

struct Scene {
    source: Mesh,
    target: Mesh,
    garment: Mesh,
}

fn scene(garment_offset: DVec3, garment_uvs: bool, unit: f64) -> Scene {
    let load = |name: &str, text: String| read_mesh(name, text.as_bytes(), &|_| None).unwrap_or_else(|e| panic!("{name}: {e}"));
    Scene {
        source: load("source.obj", sphere_obj(&|d| d * unit, 10, 16, (0.0, 1.0), false)),
        target: load("target.obj", sphere_obj(&|d| d * DVec3::new(1.3, 0.9, 1.1) * unit, 10, 16, (0.0, 1.0), false)),
        garment: load("band.obj", sphere_obj(&|d| (d * 1.04 + garment_offset) * unit, 4, 16, (0.35, 0.65), garment_uvs)),
    }
}

fn job_for(unit: f64, extra: &str) -> Job {
    let p = |v: [f64; 3]| format!("[{},{},{}]", v[0] * unit, v[1] * unit, v[2] * unit);
    let t = |v: [f64; 3]| p([v[0] * 1.3, v[1] * 0.9, v[2] * 1.1]);
    let axes = [[0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
    let markers: Vec<String> = axes.iter().map(|&a| format!("{{\"source\":{},\"target\":{}}}", p(a), t(a))).collect();
    let ring: Vec<[f64; 3]> = (0..6)
        .map(|k| {
            let phi = std::f64::consts::TAU * k as f64 / 6.0;
            [phi.cos(), 0.0, phi.sin()]
        })
        .collect();
    let source: Vec<String> = ring.iter().map(|&v| p(v)).collect();
    let target: Vec<String> = ring.iter().map(|&v| t(v)).collect();
    let text = format!(
        r#"{{"version":1,"source_body":{{"uri":"source.obj"}},"garments":[{{"uri":"band.obj"{extra}}}],"target_body":{{"uri":"target.obj"}},
        "markers":[{}],"loops":[{{"name":"equator","source":[{}],"target":[{}]}}]}}"#,
        markers.join(","),
        source.join(","),
        target.join(",")
    );
    Job::parse(&text, "small.job.json").unwrap_or_else(|e| panic!("{e}"))
}

fn run(job: &Job, scene: &Scene) -> Result<garment_solver::transfer::TransferResult, Error> {
    run_transfer(job, &scene.source, &scene.target, std::slice::from_ref(&scene.garment), &|| 0.0, &mut |_| {})
}

fn transfer_refused(case: &str, job: &Job, scene: &Scene) -> String {
    match run(job, scene) {
        Ok(_) => panic!("{case}: the transfer should have been refused"),
        Err(e) => {
            assert!(e.is_input(), "{case}: {e}");
            let message = e.to_string();
            note(case, &message);
            message
        }
    }
}

fn assert_finite(case: &str, result: &garment_solver::transfer::TransferResult) {
    assert!(result.garments.iter().flatten().all(|p| p.is_finite()), "{case}: a garment vertex is not finite");
    assert!(result.deformed_body.iter().all(|p| p.is_finite()), "{case}: a body vertex is not finite");
    assert!(result.garment_uvs.iter().flatten().all(|uv| uv.is_finite()), "{case}: a UV is not finite");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_small_job_runs_in_any_unit() {
    for (case, unit) in [("whole job in metres", 1.0), ("whole job in millimetres", 1000.0), ("whole job in kilometres", 0.001)] {
        let s = scene(DVec3::ZERO, true, unit);
        let result = run(&job_for(unit, ""), &s).unwrap_or_else(|e| panic!("{case}: {e}"));
        assert_finite(case, &result);
        // The band grows with the body (the target is 1.1-1.3 times wider): its extent in x follows.
        let extent = |points: &[DVec3]| points.iter().map(|p| p.x).fold(f64::MIN, f64::max) - points.iter().map(|p| p.x).fold(f64::MAX, f64::min);
        let growth = extent(&result.garments[0]) / extent(&s.garment.positions);
        assert!((1.1..1.5).contains(&growth), "{case}: the band's width grew {growth}");
        note(case, &format!("runs; the band's width grows {growth:.3} times"));
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn a_garment_away_from_the_body_says_how_far() {
    let s = scene(DVec3::new(3.0, 0.0, 0.0), false, 1.0);
    let message = transfer_refused("garment not near the body", &job_for(1.0, ""), &s);
    assert!(message.starts_with("band:") && message.contains("does not sit on the source body") && message.contains("% of the body's size"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_garment_without_uvs() {
    let s = scene(DVec3::ZERO, false, 1.0);
    let result = run(&job_for(1.0, ""), &s).unwrap_or_else(|e| panic!("{e}"));
    assert!(result.garment_uvs[0].is_empty(), "no UVs in, no UVs out");
    note("garment without UVs, no texture asked", "runs; the texture stage is skipped");
    let message = transfer_refused("garment without UVs given a texture", &job_for(1.0, ",\"texture\":\"checker\""), &s);
    assert!(message.contains("no texture coordinates (UVs)") && message.contains("unwrap"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn markers_too_few_off_the_body_or_on_one_vertex() {
    let s = scene(DVec3::ZERO, false, 1.0);
    let mut job = job_for(1.0, "");
    job.markers.truncate(2);
    let message = transfer_refused("too few markers", &job, &s);
    assert!(message.contains("at least 3 marker pairs, got 2"), "{message}");
    let mut job = job_for(1.0, "");
    job.markers[1].source = job.markers[0].source;
    let message = transfer_refused("two markers collapsing onto one vertex", &job, &s);
    assert!(message.contains("markers 0 and 1 snap to the same source vertex"), "{message}");
    let mut job = job_for(1.0, "");
    job.markers[2].source = [0.0, 5.0, 0.0];
    let message = transfer_refused("marker off the body", &job, &s);
    assert!(message.contains("marker 2") && message.contains("off its surface"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_loop_off_the_body_is_named() {
    let s = scene(DVec3::ZERO, false, 1.0);
    let mut job = job_for(1.0, "");
    job.loops[0].target[2] = [0.0, 0.0, 9.0];
    let message = transfer_refused("loop point off the body", &job, &s);
    assert!(message.contains("equator") && message.contains("point 2"), "{message}");
    // In words: the point as plain numbers, the side, what to do; not the loop named twice or glam's debug text.
    assert!(message.contains("point 2 at (0.0000, 0.0000, 9.0000) is not on") && message.contains("(the loop's target side)"), "{message}");
    assert!(!message.contains("DVec3") && !message.contains("loop 'loop"), "{message}");
}

// ---- sizes and faults -------------------------------------------------------------------------

#[wasm_bindgen_test(unsupported = test)]
fn size_limits_are_stated_and_enforced() {
    let text = limits_text();
    assert!(text.contains(&format!("{} MB", MAX_FILE_BYTES / (1024 * 1024))) && text.contains("2,000,000 triangles"), "{text}");
    note("limits stated", &text);
    assert!(check_file_size("big.obj", MAX_FILE_BYTES).is_ok());
    let message = check_file_size("big.obj", MAX_FILE_BYTES + 1).map(|_| String::new()).unwrap_or_else(|e| e.to_string());
    assert!(message.starts_with("big.obj: the file is 512 MB; the limit is 512 MB"), "{message}");
    note("file over the size limit", &message);
    assert!(check_triangle_count("dense.obj", MAX_TRIANGLES).is_ok());
    let message = check_triangle_count("dense.obj", MAX_TRIANGLES + 1).map(|_| String::new()).unwrap_or_else(|e| e.to_string());
    assert!(message.contains("2000001 triangles") && message.contains("decimate"), "{message}");
    note("mesh over the triangle limit", &message);
}

#[wasm_bindgen_test(unsupported = test)]
fn a_solve_that_does_not_converge_reports_its_residual() {
    let n = 40;
    let mut triplets = Triplets::new(n, n);
    for i in 0..n {
        triplets.push(i, i, 2.0 + 1e-3);
        if i + 1 < n {
            triplets.push(i, i + 1, -1.0);
            triplets.push(i + 1, i, -1.0);
        }
    }
    let matrix = triplets.to_csr("chain").unwrap_or_else(|e| panic!("{e}"));
    let solver =
        SpdSolver::new(matrix, PreconditionerKind::Jacobi).unwrap_or_else(|e| panic!("{e}")).with_options(PcgOptions { tolerance: 1e-12, max_iterations: 3 }).named("scale field");
    let error = solver.solve(&vec![1.0; n], None).map(|_| ()).unwrap_err();
    let message = error.to_string();
    assert!(matches!(error, Error::NotConverged { iterations: 3, .. }), "{message}");
    assert!(message.starts_with("scale field: the solver did not converge: relative residual") && message.contains("try"), "{message}");
    note("solve that does not converge", &message);
}

#[wasm_bindgen_test(unsupported = test)]
fn non_finite_values_are_caught_with_stage_and_element() {
    let points = [DVec3::ZERO, DVec3::new(1.0, f64::NAN, 0.0)];
    let error = garment_solver::error::check_finite_points("fitting", "shirt vertex", &points).unwrap_err();
    let message = error.to_string();
    assert!(matches!(error, Error::NonFinite { .. }) && message.contains("fitting") && message.contains("shirt vertex 1"), "{message}");
    note("NaN in a stage's result", &message);
    assert!(garment_solver::error::check_finite_points("fitting", "shirt vertex", &points[..1]).is_ok());
}

// ---- the fuzzers' inputs, replayed ------------------------------------------------------------

#[cfg(not(target_arch = "wasm32"))]
include!("../../fuzz/bodies.rs");

/// Every file under `fuzz/{seeds,corpus,regressions}/<target>`.
#[cfg(not(target_arch = "wasm32"))]
fn fuzz_inputs(target: &str) -> Vec<(String, Vec<u8>)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut out = Vec::new();
    for kind in ["seeds", "corpus", "regressions"] {
        let Ok(entries) = std::fs::read_dir(root.join(kind).join(target)) else { continue };
        for entry in entries.flatten() {
            if let Ok(bytes) = std::fs::read(entry.path()) {
                out.push((format!("{kind}/{target}/{}", entry.file_name().to_string_lossy()), bytes));
            }
        }
    }
    out
}

// Native only: wasm has no file system to read the corpus from (the same code runs there through
// the other tests).
#[cfg(not(target_arch = "wasm32"))]
#[test]
fn fuzz_corpus_and_regressions_replay_without_panics() {
    for target in ["gltf", "obj", "job"] {
        let inputs = fuzz_inputs(target);
        assert!(inputs.len() >= 2, "fuzz/seeds/{target} is missing");
        for (name, bytes) in &inputs {
            let outcome = std::panic::catch_unwind(|| match target {
                "gltf" => fuzz_gltf(bytes),
                "obj" => fuzz_obj(bytes),
                _ => fuzz_job(bytes),
            });
            assert!(outcome.is_ok(), "{name} panicked");
        }
    }
}
