//! Property tests of the solvers (issue 8): random small bodies, garments, markers, loops and texture
//! dabs, from a seeded generator, never make a stage panic or return a NaN. A run either succeeds with
//! every output finite, or fails with an input error or a non-convergence (both named); never with a
//! non-finite value or an internal error. Kept small (a few hundred vertices) so the whole file runs
//! in about a second natively (`cargo test --release --test properties`).

use crate::support::meshes;

use garment_solver::error::Error;
use garment_solver::import::read_mesh;
use garment_solver::job::Job;
use garment_solver::mesh::Mesh;
use garment_solver::transfer::run_transfer;
use glam::DVec3;
use meshes::sphere_obj;
use wasm_bindgen_test::wasm_bindgen_test;

/// xorshift64*: small, seeded, the same on every platform.
struct Random(u64);

impl Random {
    fn new(seed: u64) -> Self {
        Random(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [lo, hi).
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        self.range(0.0, 1.0) < p
    }
    fn direction(&mut self) -> DVec3 {
        loop {
            let d = DVec3::new(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
            if d.length() > 0.2 && d.length() <= 1.0 {
                return d.normalize();
            }
        }
    }
}

/// A lumpy ellipsoid: axis scales and a few low-frequency bumps (smooth, so the surface stays
/// star-shaped and the generator's points land on it).
struct Blob {
    axes: DVec3,
    bumps: Vec<(DVec3, f64)>,
}

impl Blob {
    fn random(random: &mut Random, size: f64) -> Blob {
        let axes = DVec3::new(random.range(0.6, 1.6), random.range(0.6, 1.6), random.range(0.6, 1.6)) * size;
        let bumps = (0..random.below(4)).map(|_| (random.direction(), random.range(-0.12, 0.12))).collect();
        Blob { axes, bumps }
    }
    /// The surface point in unit direction `d`, pushed out by `offset` (a share of the radius).
    fn at(&self, d: DVec3, offset: f64) -> DVec3 {
        let bump: f64 = self.bumps.iter().map(|(c, h)| h * (-(d.distance_squared(*c)) * 4.0).exp()).sum();
        d * self.axes * (1.0 + bump + offset)
    }
}

fn load(name: &str, text: &str) -> Mesh {
    read_mesh(name, text.as_bytes(), &|_| None).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn point(p: DVec3) -> String {
    format!("[{},{},{}]", p.x, p.y, p.z)
}

/// One random job on random meshes; returns its outcome.
fn random_run(seed: u64) -> (String, Result<garment_solver::transfer::TransferResult, Error>) {
    let mut random = Random::new(seed);
    let size = [1.0, 0.01, 100.0][random.below(3)];
    let source_shape = Blob::random(&mut random, size);
    let target_size = size * random.range(0.5, 2.0);
    let target_shape = Blob::random(&mut random, target_size);
    let rings = 6 + random.below(6);
    let segments = 8 + random.below(10);
    let source = load("source.obj", &sphere_obj(&|d| source_shape.at(d, 0.0), rings, segments, (0.0, 1.0), false));
    let target = load("target.obj", &sphere_obj(&|d| target_shape.at(d, 0.0), rings + random.below(4), segments + random.below(4), (0.0, 1.0), false));
    let top = random.range(0.1, 0.45);
    let bottom = (top + random.range(0.15, 0.45)).min(0.95);
    let uvs = random.chance(0.6);
    let clearance = random.range(0.0, 0.08);
    let mut garment_text = sphere_obj(&|d| source_shape.at(d, clearance), 2 + random.below(4), segments, (top, bottom), uvs);
    if random.chance(0.3) {
        // A duplicate face and a face with a repeated corner: kept by the importer, survived by the solvers.
        garment_text.push_str(if uvs { "f 1/1 2/2 3/3\nf 1/1 1/1 2/2\n" } else { "f 1 2 3\nf 1 1 2\n" });
    }
    let garment = load("garment.obj", &garment_text);

    let marker_count = 3 + random.below(6);
    let markers: Vec<String> = (0..marker_count)
        .map(|_| {
            let d = random.direction();
            format!("{{\"source\":{},\"target\":{}}}", point(source_shape.at(d, 0.0)), point(target_shape.at(d, 0.0)))
        })
        .collect();
    let loops: Vec<String> = (0..random.below(4))
        .map(|k| {
            let latitude = random.range(0.2, 0.8) * std::f64::consts::PI;
            let count = 2 + random.below(7);
            let ring: Vec<DVec3> = (0..count)
                .map(|i| {
                    let phi = std::f64::consts::TAU * (i as f64 + random.range(-0.3, 0.3)) / count as f64;
                    DVec3::new(latitude.sin() * phi.cos(), latitude.cos(), latitude.sin() * phi.sin())
                })
                .collect();
            let side = |shape: &Blob| ring.iter().map(|&d| point(shape.at(d, 0.0))).collect::<Vec<_>>().join(",");
            let measure = if random.chance(0.5) { "geodesic" } else { "tape" };
            format!("{{\"name\":\"loop{k}\",\"source\":[{}],\"target\":[{}],\"measure\":\"{measure}\"}}", side(&source_shape), side(&target_shape))
        })
        .collect();
    let dabs: Vec<String> = if uvs && random.chance(0.5) {
        (0..1 + random.below(3))
            .map(|_| {
                let p = garment.positions[random.below(garment.positions.len())];
                format!("{{\"garment\":0,\"center\":{},\"radius\":{},\"weight\":{}}}", point(p), random.range(0.05, 0.5) * size, random.range(0.0, 20.0))
            })
            .collect()
    } else {
        Vec::new()
    };
    let texture = if uvs && random.chance(0.5) { ",\"texture\":\"checker\"" } else { "" };
    let text = format!(
        r#"{{"version":1,"source_body":{{"uri":"source.obj"}},"garments":[{{"uri":"garment.obj"{texture}}}],"target_body":{{"uri":"target.obj"}},"markers":[{}],"loops":[{}],"texture_weights":[{}]}}"#,
        markers.join(","),
        loops.join(","),
        dabs.join(",")
    );
    let job = match Job::parse(&text, "random.job.json") {
        Ok(job) => job,
        Err(e) => return (text, Err(e)),
    };
    let outcome = run_transfer(&job, &source, &target, std::slice::from_ref(&garment), &|| 0.0, &mut |_| {});
    (text, outcome)
}

/// Report keys that are null by design: no weighted triangles, no GPU adapter.
const OPTIONAL_KEYS: [&str; 2] = ["texture_anisotropy_weighted", "adapter"];

fn null_keys(value: &serde_json::Value, path: &str, out: &mut Vec<String>) {
    match value {
        serde_json::Value::Null => out.push(path.to_owned()),
        serde_json::Value::Array(items) => items.iter().enumerate().for_each(|(i, v)| null_keys(v, &format!("{path}[{i}]"), out)),
        serde_json::Value::Object(map) => map.iter().for_each(|(k, v)| null_keys(v, &format!("{path}.{k}"), out)),
        _ => {}
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn random_jobs_on_random_meshes_never_give_nan() {
    let runs = 40;
    let mut succeeded = 0;
    let mut refused = Vec::new();
    for seed in 0..runs {
        let (job, outcome) = random_run(seed);
        match outcome {
            Ok(result) => {
                succeeded += 1;
                assert!(result.garments.iter().flatten().all(|p| p.is_finite()), "seed {seed}: a garment vertex is not finite\n{job}");
                assert!(result.deformed_body.iter().all(|p| p.is_finite()), "seed {seed}: a body vertex is not finite\n{job}");
                assert!(result.garment_uvs.iter().flatten().all(|uv| uv.is_finite()), "seed {seed}: a UV is not finite\n{job}");
                // serde_json writes a NaN as null: only the keys that are null by design may be.
                let mut nulls = Vec::new();
                null_keys(&result.report, "", &mut nulls);
                nulls.retain(|key| !OPTIONAL_KEYS.iter().any(|k| key.ends_with(k)));
                assert!(nulls.is_empty(), "seed {seed}: null (NaN) in the report at {nulls:?}");
            }
            Err(e @ (Error::Input(_) | Error::NotConverged { .. })) => refused.push(format!("seed {seed}: {e}")),
            Err(e) => panic!("seed {seed}: {e}\n{job}"),
        }
    }
    println!("{succeeded} of {runs} random jobs ran; refused: {refused:#?}");
    // Most random jobs are sensible (markers on the surfaces, a garment on the body): they must run.
    assert!(succeeded * 2 >= runs as usize, "only {succeeded} of {runs} ran: {refused:#?}");
}
