//! A body's own texture (issue 23): `target_body.texture` in the job is exported on the body of a
//! `--with-body` result, byte for byte; a bad reference is refused before the run, naming it.

use garment_solver::job::Job;
use garment_solver::pipeline::run_job_file;
use garment_solver::transfer::TransferSession;
use serde_json::Value;
use wasm_bindgen_test::wasm_bindgen_test;

const PRESET: &str = include_str!("../../../public/presets/shirt-human-to-cow.job.json");
const BODY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_base.obj");
const SHIRT: &[u8] = include_bytes!("../../../public/assets/garments/shirt.obj");
const COW: &[u8] = include_bytes!("../../../public/assets/quadrupeds/spot/spot.obj");
const SPOT_PNG: &[u8] = include_bytes!("../../../public/assets/quadrupeds/spot/spot.png");

/// The preset's files, by the job-relative paths it names (and the cow's texture).
fn fetch(uri: &str) -> Result<Option<Vec<u8>>, String> {
    Ok(match uri {
        "../assets/human/makehuman_base.obj" => Some(BODY.to_vec()),
        "../assets/garments/shirt.obj" => Some(SHIRT.to_vec()),
        "../assets/quadrupeds/spot/spot.obj" => Some(COW.to_vec()),
        "../assets/quadrupeds/spot/spot.png" => Some(SPOT_PNG.to_vec()),
        _ => None,
    })
}

/// The cow preset with `texture` as the target body's texture.
fn preset_with_body_texture(texture: &str) -> String {
    let mut job: Value = serde_json::from_str(PRESET).expect("preset");
    job["target_body"]["texture"] = Value::from(texture);
    job.to_string()
}

/// The bytes of the image on the base colour of node `name`'s mesh in `glb`, if any.
fn node_image(glb: &[u8], name: &str) -> Option<Vec<u8>> {
    let word = |at: usize| u32::from_le_bytes(glb[at..at + 4].try_into().expect("4 bytes")) as usize;
    let json_len = word(12);
    let doc: Value = serde_json::from_slice(&glb[20..20 + json_len]).expect("glb json");
    let bin = &glb[20 + json_len + 8..];
    let node = doc["nodes"].as_array()?.iter().find(|n| n["name"] == name)?;
    let mesh = &doc["meshes"][node["mesh"].as_u64()? as usize];
    let material = &doc["materials"][mesh["primitives"][0]["material"].as_u64()? as usize];
    let texture = &doc["textures"][material["pbrMetallicRoughness"]["baseColorTexture"]["index"].as_u64()? as usize];
    let view = &doc["bufferViews"][doc["images"][texture["source"].as_u64()? as usize]["bufferView"].as_u64()? as usize];
    let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize;
    Some(bin[offset..offset + view["byteLength"].as_u64()? as usize].to_vec())
}

#[wasm_bindgen_test(unsupported = test)]
fn a_body_texture_is_parsed_and_a_bad_key_named() {
    let job = Job::parse(&preset_with_body_texture("../assets/quadrupeds/spot/spot.png"), "cow.job.json").expect("parses");
    assert_eq!(job.target_body.texture.as_deref(), Some("../assets/quadrupeds/spot/spot.png"));
    assert_eq!(job.source_body.texture, None);
    let mut bad: Value = serde_json::from_str(PRESET).expect("preset");
    bad["target_body"]["textur"] = Value::from("spot.png");
    let message = Job::parse(&bad.to_string(), "bad.job.json").expect_err("refused").to_string();
    assert!(message.contains("bad.job.json") && message.contains("unknown field `textur`"), "{message}");
}

#[wasm_bindgen_test(unsupported = test)]
fn the_target_body_keeps_its_texture_in_the_with_body_export() {
    let mut session = TransferSession::new();
    let text = preset_with_body_texture("../assets/quadrupeds/spot/spot.png");
    let output = run_job_file(&mut session, &text, "cow.job.json", &fetch, true, &|| 0.0, &mut |_| {}).expect("runs");
    assert_eq!(node_image(&output.glb, "target_body").as_deref(), Some(SPOT_PNG), "the body's image is spot.png, byte for byte");
    // the garment keeps its own print, not the body's
    let shirt = node_image(&output.glb, "shirt").expect("the shirt has a print");
    assert_ne!(shirt.as_slice(), SPOT_PNG);
    // without the job's texture the body (an OBJ with no .mtl) has none, as before
    let plain = run_job_file(&mut session, PRESET, "cow.job.json", &fetch, true, &|| 0.0, &mut |_| {}).expect("runs");
    assert_eq!(node_image(&plain.glb, "target_body"), None);
}

#[wasm_bindgen_test(unsupported = test)]
fn a_missing_body_texture_is_refused_before_the_run_naming_it() {
    let mut session = TransferSession::new();
    let mut lines = Vec::new();
    let text = preset_with_body_texture("../assets/quadrupeds/spot/spots.png");
    let Err(error) = run_job_file(&mut session, &text, "cow.job.json", &fetch, true, &|| 0.0, &mut |line| lines.push(line.to_owned())) else {
        panic!("a missing body texture should be refused");
    };
    assert!(error.is_input(), "{error}");
    assert!(error.to_string().contains("spots.png"), "{error}");
    assert!(lines.is_empty(), "no stage ran: {lines:?}");
}
