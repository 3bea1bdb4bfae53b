//! The shirt moved from makehuman_base onto the cow by the shipped preset, for the texture tests that
//! start from a transferred garment (`#[path]`-included by tests/texture_editor.rs and
//! tests/texture_logo.rs).

use garment_solver::import::read_mesh;
use garment_solver::job::Job;
use garment_solver::mesh::Mesh;
use glam::DVec3;

const SHIRT: &[u8] = include_bytes!("../../../../public/assets/garments/shirt.obj");
const BODY: &[u8] = include_bytes!("../../../../public/assets/human/makehuman_base.obj");
const COW: &[u8] = include_bytes!("../../../../public/assets/quadrupeds/spot/spot.obj");
const PRESET: &str = include_str!("../../../../public/presets/shirt-human-to-cow.job.json");

/// The preset's job, the source shirt and the shirt's positions on the cow.
pub fn shirt_on_the_cow() -> (Job, Mesh, Vec<DVec3>) {
    let job = Job::parse(PRESET, "shirt-human-to-cow.job.json").expect("preset");
    let shirt = read_mesh("shirt.obj", SHIRT, &|_| None).expect("shirt");
    let body = read_mesh("makehuman_base.obj", BODY, &|_| None).expect("body");
    let cow = read_mesh("spot.obj", COW, &|_| None).expect("cow");
    let result = garment_solver::transfer::run_transfer(&job, &body, &cow, std::slice::from_ref(&shirt), &|| 0.0, &mut |_| {}).expect("transfer");
    let positions = result.garments[0].clone();
    (job, shirt, positions)
}
