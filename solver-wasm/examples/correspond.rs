//! Development runner: correspondence between two bodies with markers from a JSON file
//! `[{"source": [x, y, z], "target": [x, y, z]}, ...]`; writes the deformed body as OBJ.
use garment_solver::bvh::Bvh;
use garment_solver::correspondence::{correspondence, snap_to_vertex, CorrespondenceOptions, Marker};
use garment_solver::import::read_mesh;
use glam::DVec3;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 5 {
        eprintln!("usage: correspond SOURCE TARGET MARKERS.json OUT.obj");
        std::process::exit(2);
    }
    let load = |path: &str| {
        let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{path}: {e}"));
        read_mesh(path, &bytes, &|_| None).unwrap_or_else(|e| panic!("{e}"))
    };
    let (source, target) = (load(&args[1]), load(&args[2]));
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&args[3]).expect("markers")).expect("json");
    let bvh = Bvh::new(&source);
    let point = |v: &serde_json::Value| DVec3::new(v[0].as_f64().unwrap_or(0.0), v[1].as_f64().unwrap_or(0.0), v[2].as_f64().unwrap_or(0.0));
    let markers: Vec<Marker> = json
        .as_array()
        .expect("array")
        .iter()
        .map(|m| Marker { source_vertex: snap_to_vertex(&source, &bvh, point(&m["source"])).expect("snap"), target: point(&m["target"]) })
        .collect();
    let options: CorrespondenceOptions = match std::env::var("OPTIONS") {
        Ok(text) => serde_json::from_str(&text).expect("OPTIONS json"),
        Err(_) => CorrespondenceOptions::default(),
    };
    let start = std::time::Instant::now();
    let result = correspondence(&source, &target, &markers, &options).unwrap_or_else(|e| panic!("{e}"));
    eprintln!("correspondence: {:.0} ms", start.elapsed().as_secs_f64() * 1e3);
    for step in &result.steps {
        eprintln!("{step:?}");
    }
    eprintln!("{:?}", result.figures);
    let mut obj = String::new();
    for p in &result.positions {
        obj.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
    }
    for t in &source.triangles {
        obj.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    std::fs::write(&args[4], obj).expect("write");
}
