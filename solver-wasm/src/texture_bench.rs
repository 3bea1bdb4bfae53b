//! Timing of the texture stage (`npm run bench`): on a transferred garment, the whole stage
//! (weights, prepare, solve) and the re-solve after one more brush dab as the app's `TextureEditor`
//! runs it (new weights refactored on the kept symbolic analysis, then the solve warm-started from
//! the previous UVs), medians of `runs`.

use glam::DVec3;
use serde_json::{json, Value};

use crate::error::{Error, Result};
use crate::job::{Job, WeightDab};
use crate::mesh::Mesh;
use crate::texture::{vertex_weights, TextureSolver};

/// Runs the job once for the fitted garment 0, then times its texture stage.
///
/// # Errors
/// As `run_transfer` and the texture stage.
pub fn texture_benchmark(job: &Job, source: &Mesh, target: &Mesh, garments: &[Mesh], runs: usize, now_ms: &dyn Fn() -> f64) -> Result<Value> {
    let result = crate::transfer::run_transfer(job, source, target, garments, now_ms, &mut |_| {})?;
    let garment = garments.first().ok_or_else(|| Error::input("texture benchmark: the job has no garment"))?;
    let positions = &result.garments[0];
    let dabs: Vec<(usize, &WeightDab)> = job.texture_weights.iter().enumerate().filter(|(_, d)| d.garment == 0).collect();
    // the extra dab: on the garment vertex nearest its centroid, a tenth of its size
    let centroid = garment.positions.iter().copied().sum::<DVec3>() / garment.positions.len().max(1) as f64;
    let nearest = garment.positions.iter().copied().min_by(|a, b| a.distance(centroid).total_cmp(&b.distance(centroid))).unwrap_or(centroid);
    let extra = WeightDab { garment: 0, center: nearest.to_array(), radius: 0.1 * garment.diagonal(), weight: 5.0 };
    let mut more = dabs.clone();
    more.push((job.texture_weights.len(), &extra));
    let (mut stage, mut resolve, mut iterations, mut resolve_iterations) = (Vec::new(), Vec::new(), 0, 0);
    let (mut converged, mut resolve_converged) = (false, false);
    for _ in 0..runs.max(1) {
        let start = now_ms();
        let weights = vertex_weights(&garment.positions, &garment.name, &dabs)?;
        let mut solver = TextureSolver::new(garment, positions, &weights, &job.options.texture)?;
        let first = solver.solve(None)?;
        stage.push(now_ms() - start);
        iterations = first.iterations;
        converged = first.converged;
        let start = now_ms();
        let weights = vertex_weights(&garment.positions, &garment.name, &more)?;
        solver.set_weights(&weights)?;
        let again = solver.solve(Some(&first.uvs))?;
        resolve.push(now_ms() - start);
        resolve_iterations = again.iterations;
        resolve_converged = again.converged;
    }
    Ok(json!({
        "garment": garment.name,
        "triangles": garment.triangle_count(),
        "wedges": garment.uvs.len(),
        "runs": stage.len(),
        "stage_ms": median(&mut stage),
        "stage_iterations": iterations,
        "stage_converged": converged,
        "resolve_ms": median(&mut resolve),
        "resolve_iterations": resolve_iterations,
        "resolve_converged": resolve_converged,
        "resolve_start": "warm",
    }))
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values.get(values.len() / 2).copied().unwrap_or(0.0)
}
