//! Stage benchmarks for `npm run bench`, run natively (examples/bench.rs) and in wasm (api.rs):
//! the scale stage on makehuman_base with the preset's loops (loop computation, precompute, solve,
//! and the re-solve after one loop point moves, as while a user drags it), medians of `runs`.

use serde::Serialize;

use crate::bvh::Bvh;
use crate::error::{Error, Result};
use crate::geodesic::{snap_points, LoopPath};
use crate::geodesic_path::GeodesicSolver;
use crate::import::read_mesh;
use crate::job::{point, Job};
use crate::mesh::SurfacePoint;
use crate::scale_field::{LoopConstraint, ScaleEnergy, ScaleFieldSolver};
use crate::topology::Topology;

/// Medians in milliseconds.
#[derive(Debug, Clone, Serialize)]
pub struct ScaleStageTimings {
    pub body_triangles: usize,
    pub loops: usize,
    /// Geodesic solver set-up for the body (once per body).
    pub geodesic_setup_ms: f64,
    /// Measuring every source loop.
    pub loops_ms: f64,
    /// The field's matrix and factorization (once per body).
    pub precompute_ms: f64,
    pub solve_ms: f64,
    /// One loop point moved: its two segments re-solved, then the field re-solved.
    pub move_point_ms: f64,
    pub resolve_ms: f64,
    pub runs: usize,
}

/// Times the scale stage on `body_obj` with the source loops of `preset_json`.
///
/// # Errors
/// `Error::Input` when the body or the preset cannot be read or a loop is bad.
pub fn scale_stage_benchmark(body_obj: &[u8], preset_json: &str, runs: usize, now_ms: &dyn Fn() -> f64) -> Result<ScaleStageTimings> {
    let body = read_mesh("makehuman_base.obj", body_obj, &|_| None)?;
    let job = Job::parse(preset_json, "preset")?;
    let topology = Topology::new(&body);
    let bvh = Bvh::new(&body);
    let points: Vec<Vec<SurfacePoint>> = job.loops.iter().map(|l| snap_points(&body, &bvh, &l.source.iter().map(point).collect::<Vec<_>>(), &l.name)).collect::<Result<_>>()?;
    if points.is_empty() {
        return Err(Error::input("scale benchmark: the preset has no loops"));
    }
    let runs = runs.max(1);
    let mut samples: [Vec<f64>; 6] = Default::default();
    let mut time = |k: usize, t0: f64| samples[k].push(now_ms() - t0);
    for _ in 0..runs {
        let t = now_ms();
        let geodesic = GeodesicSolver::new(&body, &topology);
        time(0, t);
        let t = now_ms();
        let mut paths: Vec<LoopPath> = points.iter().zip(&job.loops).map(|(p, l)| LoopPath::new(&geodesic, &l.name, p)).collect::<Result<_>>()?;
        time(1, t);
        let constraints = |paths: &[LoopPath]| -> Vec<LoopConstraint> {
            paths.iter().map(|p| LoopConstraint::from_crossings(&body.triangles, &p.to_surface_loop().crossed_faces(), 1.0 + 0.1 * p.length())).collect()
        };
        let t = now_ms();
        let mut solver = ScaleFieldSolver::new(body.vertex_count(), &body.triangles, ScaleEnergy::Harmonic)?;
        time(2, t);
        let t = now_ms();
        solver.solve(&constraints(&paths), 1.0)?;
        time(3, t);
        // Drag the first loop's first point a little along the surface (to a neighbouring face's centre).
        let start = paths[0].points[0];
        let moved_face = topology.triangle_edges[start.face as usize]
            .iter()
            .filter(|&&e| e != u32::MAX)
            .flat_map(|&e| topology.edge_faces[e as usize].iter().copied())
            .find(|&f| f != start.face)
            .unwrap_or(start.face);
        let t = now_ms();
        paths[0].move_point(&geodesic, 0, SurfacePoint { face: moved_face, barycentric: [1.0 / 3.0; 3] })?;
        time(4, t);
        let t = now_ms();
        solver.solve(&constraints(&paths), 1.0)?;
        time(5, t);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    Ok(ScaleStageTimings {
        body_triangles: body.triangle_count(),
        loops: points.len(),
        geodesic_setup_ms: median(&mut samples[0]),
        loops_ms: median(&mut samples[1]),
        precompute_ms: median(&mut samples[2]),
        solve_ms: median(&mut samples[3]),
        move_point_ms: median(&mut samples[4]),
        resolve_ms: median(&mut samples[5]),
        runs,
    })
}
