// What each fuzz target does with one input, shared by the fuzz targets (`include!`d by
// fuzz_targets/*.rs) and the corpus replay in tests/robustness.rs, so both run the same code. An `Err`
// is fine; a panic, a hang or an unbounded allocation is a bug.

/// glTF importer: the bytes as a `.glb` and as a `.gltf`, through welding and the topology. External
/// buffers (`*.bin`) are answered with the input's second half, so the buffer-length checks are reached.
pub fn fuzz_gltf(data: &[u8]) {
    let side = data[data.len() / 2..].to_vec();
    let resolve = move |name: &str| name.ends_with(".bin").then(|| side.clone());
    for name in ["fuzz.glb", "fuzz.gltf"] {
        if let Ok(mesh) = garment_solver::import::read_mesh(name, data, &resolve) {
            let _ = garment_solver::topology::Topology::new(&mesh);
            let _ = mesh.render_buffers();
        }
    }
}

/// OBJ importer: the bytes as an `.obj` (any `.mtl` it names answered by the same bytes), through
/// welding and the topology.
pub fn fuzz_obj(data: &[u8]) {
    let copy = data.to_vec();
    let resolve = move |name: &str| name.ends_with(".mtl").then(|| copy.clone());
    if let Ok(mesh) = garment_solver::import::read_mesh("fuzz.obj", data, &resolve) {
        let _ = garment_solver::topology::Topology::new(&mesh);
        let _ = mesh.render_buffers();
    }
}

/// Job parser: the bytes as a job file's text (and its loop warnings).
pub fn fuzz_job(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(job) = garment_solver::job::Job::parse(text, "fuzz.job.json") {
            let _ = job.loop_warnings();
        }
    }
}
