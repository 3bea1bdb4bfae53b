#!/usr/bin/env node
// scripts/bench-large.mjs: the whole transfer onto a 1M-triangle target in wasm (Node), with the
// memory each stage takes (issue 7). The target is makehuman_base (or --target female: the female
// body) Loop-subdivided until it has --triangles triangles (default 1,000,000: three levels, 1.71M),
// made here and never stored; the job is the female preset's shirt and trousers.
//
// Memory figures come from the solver itself (`memory_stats`, solver-wasm/src/memory_stats.rs): per
// stage the peak of the bytes the wasm heap holds (the allocator's counter, reset at each progress
// line), what is still held when the stage ends, and the linear memory's size then (wasm memory
// only grows, so that is the high-water mark of everything so far; wasm32 stops at 4 GiB).
//
//   node scripts/bench-large.mjs [--triangles N] [--target base|female] [--json FILE]
//   (`npm run bench` runs it as its last section; LARGE_BENCH=0 skips it there)

import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';
import { largeJob, largeTargetSource, LARGE_TARGET_URI, readObj, subdivideTo, writeObj } from './large-mesh.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const MiB = 2 ** 20;

/** Makes the large target's OBJ bytes: {bytes, triangles, vertices, levels, ms}. */
export function makeLargeTarget(target, minTriangles) {
  const started = performance.now();
  const base = readObj(fs.readFileSync(largeTargetSource(ROOT, target), 'utf8'));
  const { mesh, levels } = subdivideTo(base, minTriangles);
  const triangles = mesh.triangles.length / 3;
  const bytes = writeObj(mesh, `${path.basename(largeTargetSource(ROOT, target))} Loop-subdivided ${levels} times (${triangles} triangles), scripts/large-mesh.mjs`);
  return { bytes: new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.length), triangles, vertices: mesh.positions.length / 3, levels, ms: performance.now() - started };
}

/**
 * Runs the large job in the Node build of the solver: per stage {stage, ms, peak_mib, held_mib,
 * linear_mib}, the report, and the totals.
 */
export function runLarge(target, made) {
  const solver = createRequire(import.meta.url)(path.join(ROOT, 'solver-wasm', 'pkg-node', 'garment_solver.js'));
  if (!solver.memory_stats) throw new Error('the Node build has no memory_stats: rebuild it with `node scripts/setup.mjs --all`');
  const job = largeJob(ROOT, target);
  const folder = path.join(ROOT, 'public', 'presets');
  const resolve = (uri) => {
    if (uri === LARGE_TARGET_URI) return made.bytes;
    try { return new Uint8Array(fs.readFileSync(path.resolve(folder, uri))); } catch { return undefined; }
  };
  const stats = (reset) => JSON.parse(solver.memory_stats(reset));
  const before = stats(true);
  const stages = [];
  let stage = 'load (read and weld the meshes)';
  let since = performance.now();
  const started = since;
  const close = () => {
    const s = stats(true);
    const now = performance.now();
    stages.push({ stage, ms: now - since, peak_mib: s.peak_bytes / MiB, held_mib: s.live_bytes / MiB, linear_mib: s.linear_memory_bytes / MiB });
    since = now;
  };
  const out = new solver.Transferer().transfer(JSON.stringify(job), 'large.job.json', resolve, (line) => {
    if (line.startsWith('warning')) return;
    close();
    stage = line;
  }, false);
  stage = 'export (the result glb and the report)';
  close();
  const report = JSON.parse(out.report());
  const glbBytes = out.glb().length;
  out.free();
  const after = stats(false);
  return { stages, report, glb_bytes: glbBytes, total_ms: performance.now() - started, before_mib: before.live_bytes / MiB, after_mib: after.live_bytes / MiB, linear_mib: after.linear_memory_bytes / MiB };
}

/** Prints the per-stage rows ({stage, ms, peak_mib, held_mib, linear_mib}); returns the largest peak. */
export function printStages(stages) {
  console.log(`  ${'stage'.padEnd(58)}${'s'.padStart(7)}${'peak MiB'.padStart(10)}${'held MiB'.padStart(10)}${'linear MiB'.padStart(12)}`);
  for (const s of stages) {
    console.log(`  ${s.stage.slice(0, 57).padEnd(58)}${(s.ms / 1000).toFixed(1).padStart(7)}${s.peak_mib.toFixed(0).padStart(10)}${s.held_mib.toFixed(0).padStart(10)}${s.linear_mib.toFixed(0).padStart(12)}`);
  }
  return Math.max(...stages.map((s) => s.peak_mib));
}

export function printLarge(target, made, run) {
  console.log(`== whole transfer onto a ${made.triangles.toLocaleString('en-US')}-triangle target (${target === 'base' ? 'makehuman_base' : 'makehuman_female'} Loop-subdivided ${made.levels}x, ${made.vertices.toLocaleString('en-US')} vertices, OBJ ${(made.bytes.length / 1e6).toFixed(1)} MB, made in ${(made.ms / 1000).toFixed(1)} s), shirt and trousers, Node (wasm) ==`);
  const peak = printStages(run.stages);
  console.log(`  whole job ${(run.total_ms / 1000).toFixed(1)} s; heap peak ${peak.toFixed(0)} MiB; wasm linear memory ${run.linear_mib.toFixed(0)} MiB of wasm32's 4,096; held after free ${run.after_mib.toFixed(0)} MiB (before ${run.before_mib.toFixed(0)})`);
  const figures = (x) => `${x.garment} penetration ${(100 * x.penetration_rate).toFixed(2)}%, edge stretch ${x.edge_stretch.toFixed(2)}`;
  const c = run.report.correspondence;
  console.log(`  result: glb ${(run.glb_bytes / 1e6).toFixed(1)} MB; ${(run.report.metrics ?? []).map(figures).join('; ')}; correspondence distance mean ${c.distance_mean.toExponential(1)} D, flipped ${(100 * c.flipped_triangles).toFixed(1)}%`);
  console.log('  (peak: the most the wasm heap held during the stage; held: at its end; linear: the wasm memory then, which never shrinks)\n');
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const args = process.argv.slice(2);
  const arg = (name, fallback) => { const k = args.indexOf(name); return k >= 0 ? args[k + 1] : fallback; };
  const triangles = Number(arg('--triangles', '1000000'));
  const target = arg('--target', 'base');
  if (!Number.isFinite(triangles) || triangles < 1) {
    console.error('bench-large: --triangles needs a positive number');
    process.exit(2);
  }
  const made = makeLargeTarget(target, triangles);
  const run = runLarge(target, made);
  printLarge(target, made, run);
  const json = arg('--json');
  if (json) fs.writeFileSync(json, JSON.stringify({ target, triangles: made.triangles, levels: made.levels, ...run, report: undefined, timings_ms: run.report.timings_ms }, null, 2));
}
