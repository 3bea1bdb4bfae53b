//! The whole transfer commutes with a change of the target's frame and units (rotate, scale by 100,
//! move: the result rotates, scales and moves the same way) and does not depend on the order of the
//! garment's vertices and faces. Run on the shipped shirt-to-cow preset.

use garment_solver::import::read_mesh;
use garment_solver::job::Job;
use garment_solver::mesh::Mesh;
use garment_solver::transfer::run_transfer;
use glam::{DMat3, DVec3};
use wasm_bindgen_test::wasm_bindgen_test;

const PRESET: &str = include_str!("../../../public/presets/shirt-human-to-cow.job.json");
const BODY: &[u8] = include_bytes!("../../../public/assets/human/makehuman_base.obj");
const SHIRT: &[u8] = include_bytes!("../../../public/assets/garments/shirt.obj");
const COW: &[u8] = include_bytes!("../../../public/assets/quadrupeds/spot/spot.obj");

fn load(name: &str, bytes: &[u8]) -> Mesh {
    read_mesh(name, bytes, &|_| None).unwrap_or_else(|e| panic!("{e}"))
}

fn transfer(job: &Job, source: &Mesh, target: &Mesh, garment: &Mesh) -> Vec<DVec3> {
    let result = run_transfer(job, source, target, std::slice::from_ref(garment), &|| 0.0, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    result.garments.into_iter().next().unwrap_or_default()
}

#[wasm_bindgen_test(unsupported = test)]
fn rotating_scaling_and_moving_the_target_moves_the_result_alike() {
    let job = Job::parse(PRESET, "preset").unwrap_or_else(|e| panic!("{e}"));
    let (source, target, garment) = (load("makehuman_base.obj", BODY), load("spot.obj", COW), load("shirt.obj", SHIRT));
    let reference = transfer(&job, &source, &target, &garment);

    let rotation = DMat3::from_axis_angle(DVec3::new(1.0, 2.0, -0.5).normalize(), 1.1);
    let (scale, offset) = (100.0, DVec3::new(250.0, -40.0, 1000.0));
    let map = |p: DVec3| scale * (rotation * p) + offset;
    let moved_target = Mesh { positions: target.positions.iter().map(|&p| map(p)).collect(), ..target.clone() };
    let mut moved_job = job.clone();
    for m in &mut moved_job.markers {
        m.target = m.target.map(|t| map(DVec3::from_array(t)).to_array());
    }
    for l in &mut moved_job.loops {
        for p in &mut l.target {
            *p = map(DVec3::from_array(*p)).to_array();
        }
    }
    let moved = transfer(&moved_job, &source, &moved_target, &garment);
    let diagonal = moved_target.diagonal();
    let worst = reference.iter().zip(&moved).map(|(a, b)| map(*a).distance(*b)).fold(0.0, f64::max) / diagonal;
    println!("frame change: largest difference {worst:.2e} D");
    assert!(worst < 1e-4, "the result moved differently from the target: {worst:.2e} D");
}

#[wasm_bindgen_test(unsupported = test)]
fn reordering_the_garment_gives_the_same_result() {
    let job = Job::parse(PRESET, "preset").unwrap_or_else(|e| panic!("{e}"));
    let (source, target, garment) = (load("makehuman_base.obj", BODY), load("spot.obj", COW), load("shirt.obj", SHIRT));
    let reference = transfer(&job, &source, &target, &garment);
    // New vertex k is old vertex order[k] (a fixed shuffle), faces reversed in order and rotated.
    let n = garment.vertex_count();
    let order: Vec<usize> = (0..n).map(|k| (k * 389 + 17) % n).collect();
    assert_eq!(order.iter().collect::<std::collections::HashSet<_>>().len(), n, "a permutation");
    let mut new_index = vec![0u32; n];
    for (k, &old) in order.iter().enumerate() {
        new_index[old] = k as u32;
    }
    let reordered = Mesh {
        positions: order.iter().map(|&old| garment.positions[old]).collect(),
        triangles: garment.triangles.iter().rev().map(|t| [new_index[t[1] as usize], new_index[t[2] as usize], new_index[t[0] as usize]]).collect(),
        uv_vertex: garment.uv_vertex.iter().map(|&v| new_index[v as usize]).collect(),
        triangle_uvs: garment.triangle_uvs.iter().rev().map(|w| [w[1], w[2], w[0]]).collect(),
        ..garment.clone()
    };
    let result = transfer(&job, &source, &target, &reordered);
    let worst = order.iter().enumerate().map(|(k, &old)| result[k].distance(reference[old])).fold(0.0, f64::max) / target.diagonal();
    println!("reordered garment: largest difference {worst:.2e} D");
    assert!(worst < 1e-4, "{worst:.2e} D");
}
