#!/usr/bin/env node
// scripts/bench.mjs: `npm run bench`. Prints benchmark figures; never asserts on time.
//
// Sections:
//   0. the calibration C (scripts/bench-cholmod.mjs; issue 18): CHOLMOD (scikit-sparse 0.4.16,
//      supernodal, one thread) factoring and solving section 1's SP04 correspondence system at
//      w_c = 1000, with faer's LLT on the same system beside it; sections 3 and 4b print each stage
//      time also as a ratio to C, so machines compare. Sets up its venv the first time (apt, pip);
//      CHOLMOD_BENCH=0 skips it (the ratios then read '- C').
//   1. sparse solvers: the foundation issue's six systems built from the shipped meshes, each solved
//      by PCG with Jacobi, IC(0) and Cholesky preconditioners and by a direct sparse Cholesky (faer)
//      as the baseline measured in the same run, natively (cargo, release) and in Node (wasm).
//   2. scale stage on makehuman_base with the cow preset's 3 loops: loops, precompute, solve, and the
//      re-solve after one loop point moves (natively and in Node); the paper's figure is 10 s.
//   3. the whole transfer of the shirt onto the cow in Node (wasm) and natively, stage medians from the
//      reports, the correspondence's phases, iterations and residuals; the paper's figure for
//      transformation is 0.441 s.
//   4. texture stage on the shirt on the cow, Node (wasm); 4b. a marker dragged over it: the previews
//      against the whole transfer at the drag's end.
//   5. startup of the browser app (scripts/bench-startup.mjs): navigation -> interactive demo on
//      localhost in headless Chromium, and the wasm, JS and CSS sizes gzipped; then the main
//      thread's long tasks during a transfer in the app (scripts/bench-transfer-browser.mjs).
//
//   node scripts/bench.mjs [--runs N] [--only native|wasm]
//
// The benchmarks are not in the shipped builds (issue 19): natively the examples need the crate's
// feature `bench` (cargo run --release --features bench ...); in Node they run on solver-wasm/pkg-bench,
// the Node package with that feature, which this script builds first when it is missing or older than
// the crate (`node scripts/setup.mjs --bench`, which also sets up the browser for section 5).

import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const args = process.argv.slice(2);
const runsAt = args.indexOf('--runs');
const runs = runsAt >= 0 ? Number(args[runsAt + 1]) : 5;
const onlyAt = args.indexOf('--only');
const only = onlyAt >= 0 ? args[onlyAt + 1] : null;
if (!Number.isInteger(runs) || runs < 1) {
  console.error('bench: --runs needs a positive whole number');
  process.exit(2);
}
const CARGO_BIN = path.join(process.env.CARGO_HOME || path.join(os.homedir(), '.cargo'), 'bin');
process.env.PATH = `${CARGO_BIN}${path.delimiter}${process.env.PATH ?? ''}`;

const machine = `${os.cpus()[0]?.model ?? 'unknown CPU'} x${os.cpus().length}, ${Math.round(os.totalmem() / 2 ** 30)} GiB, Node ${process.version}`;
console.log(`garment-transfer benchmarks on ${machine}`);
console.log('Medians of several runs; each ratio compares two figures measured in this same run.\n');

const ms = (x) => (x == null ? '-' : x < 10 ? x.toFixed(2) : x.toFixed(0));
const pad = (s, n) => String(s).padEnd(n);
const padStart = (s, n) => String(s).padStart(n);

function table(report, title) {
  console.log(`== ${title} (relative residual ${report.tolerance}) ==`);
  console.log(`${pad('system', 34)}${padStart('unknowns', 9)}  ${pad('preconditioner', 20)}${padStart('iters', 7)}${padStart('setup ms', 10)}${padStart('solve ms', 10)}${padStart('total ms', 10)}`);
  for (const s of report.systems) {
    for (const p of s.pcg) {
      const iters = p.error ? 'FAILED' : p.iterations;
      console.log(`${pad(s.system, 34)}${padStart(s.unknowns.toLocaleString('en-US'), 9)}  ${pad(p.preconditioner, 20)}${padStart(iters, 7)}${padStart(ms(p.setup_ms), 10)}${padStart(ms(p.solve_ms), 10)}${padStart(ms(p.total_ms), 10)}`);
    }
    if (s.direct) {
      console.log(`${pad('', 43)}${pad('direct (faer LLT)', 20)}${padStart('', 7)}${padStart(ms(s.direct.factor_ms), 10)}${padStart(ms(s.direct.solve_ms), 10)}${padStart(ms(s.direct.factor_ms + s.direct.solve_ms), 10)}`);
    }
    const ratio = s.best_over_direct == null ? '-' : `${s.best_over_direct.toFixed(2)}x`;
    const solveRatio = s.best_solve_over_direct_solve == null ? '-' : `${s.best_solve_over_direct_solve.toFixed(2)}x`;
    console.log(`${pad('', 43)}best: ${s.best_preconditioner ?? '-'}, ${ratio} the direct solve (setup reused: ${solveRatio})\n`);
  }
}

let failed = false;

// ==== 0. the calibration C (issue 18): every stage time below also reads as a ratio to it =========
/** C's total (factor + solve) in ms, or null when it was skipped or failed. */
let C_ms = null;
if (process.env.CHOLMOD_BENCH !== '0') {
  const { calibrate, formatC } = await import('./bench-cholmod.mjs');
  const c = calibrate({ runs });
  console.log(`${formatC(c)}\n`);
  if (c.error) failed = true;
  else C_ms = c.total_ms;
}
const inC = (x) => (C_ms ? `${(x / C_ms).toFixed(2)} C` : '- C');

// Every native example runs with the same features, so they share one build of the crate.
const NATIVE = ['run', '--quiet', '--release', '--features', 'bench', '--example'];
/** The Node package with the benchmark exports (built just below, before any figure). */
let solver = null;
if (only !== 'native') {
  const setup = spawnSync(process.execPath, [path.join(ROOT, 'scripts', 'setup.mjs'), '--bench'], { cwd: ROOT, stdio: 'inherit' });
  if (setup.status !== 0) {
    console.error('bench: `node scripts/setup.mjs --bench` failed: no Node build with the benchmarks (solver-wasm/pkg-bench)');
    process.exit(1);
  }
  solver = createRequire(import.meta.url)(path.join(ROOT, 'solver-wasm', 'pkg-bench', 'garment_solver.js'));
}

if (only !== 'wasm') {
  console.log('-- native (cargo run --release --features bench --example bench) --');
  const native = spawnSync('cargo', [...NATIVE, 'bench', '--', '--runs', String(runs)], {
    cwd: path.join(ROOT, 'solver-wasm'),
    encoding: 'utf8',
    maxBuffer: 64 * 1024 * 1024,
    stdio: ['ignore', 'pipe', 'inherit'],
  });
  if (native.status !== 0) {
    console.error('bench: the native benchmark failed');
    failed = true;
  } else {
    const jsonStart = native.stdout.indexOf('\n{');
    try {
      table(JSON.parse(native.stdout.slice(jsonStart + 1)), 'sparse solvers, native');
    } catch {
      console.log(native.stdout);
    }
  }
}

if (only !== 'native') {
  const read = (p) => new Uint8Array(fs.readFileSync(path.join(ROOT, 'public', 'assets', p)));
  const report = JSON.parse(solver.run_solver_benchmark(read('human/makehuman_base.obj'), read('garments/shirt.obj'), JSON.stringify({ runs })));
  table(report, 'sparse solvers, Node (wasm)');
}

const median = (values) => [...values].sort((a, b) => a - b)[Math.floor(values.length / 2)];

function scaleTable(t, title) {
  console.log(`== scale stage, ${title}: makehuman_base (${t.body_triangles.toLocaleString('en-US')} triangles), ${t.loops} loops, median of ${t.runs} ==`);
  console.log(`  geodesic set-up ${ms(t.geodesic_setup_ms)} ms, loops ${ms(t.loops_ms)} ms, precompute ${ms(t.precompute_ms)} ms, solve ${ms(t.solve_ms)} ms`);
  const first = t.geodesic_setup_ms + t.loops_ms + t.precompute_ms + t.solve_ms;
  console.log(`  whole stage ${ms(first)} ms (paper: 10,000 ms, ${(10000 / first).toFixed(0)}x); one point moved: ${ms(t.move_point_ms)} ms + re-solve ${ms(t.resolve_ms)} ms\n`);
}

const presetFile = path.join(ROOT, 'public', 'presets', 'shirt-human-to-cow.job.json');
if (only !== 'wasm') {
  const native = spawnSync('cargo', [...NATIVE, 'bench_stages', '--', '--runs', String(runs)], {
    cwd: path.join(ROOT, 'solver-wasm'), encoding: 'utf8', stdio: ['ignore', 'pipe', 'inherit'],
  });
  if (native.status === 0) scaleTable(JSON.parse(native.stdout), 'native');
  else { console.error('bench: the native stage benchmark failed'); failed = true; }
}
if (only !== 'native') {
  const body = new Uint8Array(fs.readFileSync(path.join(ROOT, 'public', 'assets', 'human', 'makehuman_base.obj')));
  scaleTable(JSON.parse(solver.run_scale_benchmark(body, fs.readFileSync(presetFile, 'utf8'), runs)), 'Node (wasm)');

  const folder = path.dirname(presetFile);
  const resolve = (uri) => { try { return new Uint8Array(fs.readFileSync(path.resolve(folder, uri))); } catch { return undefined; } };
  const reports = [];
  const transferer = new solver.Transferer();
  for (let r = 0; r < runs; r++) {
    // every run solves the correspondence: the cache would answer the repeats in 1 ms
    transferer.forget_correspondence();
    const out = transferer.transfer(fs.readFileSync(presetFile, 'utf8'), 'shirt-human-to-cow.job.json', resolve, undefined, false);
    reports.push(JSON.parse(out.report()));
    out.free();
  }
  transferTable(reports, 'Node (wasm)');
}
if (only !== 'wasm') {
  const native = spawnSync('cargo', [...NATIVE, 'bench_transfer', '--', '--runs', String(runs)], {
    cwd: path.join(ROOT, 'solver-wasm'), encoding: 'utf8', stdio: ['ignore', 'pipe', 'inherit'],
  });
  if (native.status === 0) transferTable(JSON.parse(native.stdout), 'native');
  else { console.error('bench: the native transfer benchmark failed'); failed = true; }
}

/** Stage medians of the shirt-to-cow transfer reports, the correspondence's phases, iterations and residuals. */
function transferTable(reports, title) {
  const med = (get) => median(reports.map(get));
  const stage = (k) => med((rep) => rep.timings_ms[k]);
  console.log(`== transfer, shirt human to cow, ${title}, median of ${reports.length} (correspondence solved every run) ==`);
  for (const k of ['scale', 'correspondence', 'shape_transfer', 'fitting', 'texture', 'total']) console.log(`  ${k.padEnd(16)}${padStart(ms(stage(k)), 8)} ms${padStart(inC(stage(k)), 10)}`);
  const phases = reports[0].solver.correspondence_phases_ms;
  console.log(`  correspondence phases: ${Object.keys(phases).map((k) => `${k.replace('_', ' ')} ${ms(med((rep) => rep.solver.correspondence_phases_ms[k]))}`).join(', ')} ms`);
  const corr = stage('correspondence');
  console.log(`  correspondence ${ms(corr)} ms, ${inC(corr)} (goal: below 3,000 ms; the issue measured a public SP04 implementation at 16,000 ms on another machine)`);
  const transformation = stage('shape_transfer') + stage('fitting');
  console.log(`  shape transfer + fitting ${ms(transformation)} ms, ${inC(transformation)} (goal: below 150 ms; paper's transformation: 441 ms, ${(441 / transformation).toFixed(1)}x)`);
  const { iterations, residuals, correspondence_steps: steps } = reports[0].solver;
  const worst = (v) => (Array.isArray(v) ? Math.max(...v) : v);
  console.log(`  correspondence: ${steps.length} rounds (a factorization per weight step, its repeat rounds preconditioned by it), PCG iterations ${steps.map((s) => s.pcg_iterations).join('/')}, largest relative residual ${worst(residuals.correspondence).toExponential(1)}`);
  console.log(`  shape transfer: PCG iterations ${iterations.shape_transfer_0.join('/')}, residual ${worst(residuals.shape_transfer_0).toExponential(1)}; fitting: ${iterations.fitting_0.length} solves, iterations ${iterations.fitting_0.join('/')}, largest residual ${worst(residuals.fitting_0).toExponential(1)}`);
  const c = reports[0].correspondence;
  console.log(`  correspondence figures: distance mean ${c.distance_mean.toExponential(2)} D, p95 ${c.distance_p95.toExponential(2)} D, flipped ${(100 * c.flipped_triangles).toFixed(1)}%, under garments ${(100 * c.flipped_under_garments).toFixed(1)}%, area ratio ${c.area_ratio.toFixed(2)}\n`);
}

process.exitCode = failed ? 1 : 0;

// 4. texture stage (eq. 4) on the shirt moved onto the cow, Node (wasm): the whole stage and the
//    re-solve after one more brush dab (warm start); the paper's figure is 248 ms.
if (only !== 'native') {
  const folder = path.dirname(presetFile);
  const resolve = (uri) => { try { return new Uint8Array(fs.readFileSync(path.resolve(folder, uri))); } catch { return undefined; } };
  if (solver.run_texture_benchmark) {
    const t = JSON.parse(solver.run_texture_benchmark(fs.readFileSync(presetFile, 'utf8'), 'shirt-human-to-cow.job.json', resolve, runs));
    console.log(`== texture stage, ${t.garment} on the cow (${t.triangles.toLocaleString('en-US')} triangles, ${t.wedges} UV wedges), Node (wasm), median of ${t.runs} ==`);
    const state = (c) => (c === undefined ? '' : c ? ', converged' : ', not converged');
    console.log(`  whole stage ${ms(t.stage_ms)} ms (${t.stage_iterations} iterations${state(t.stage_converged)}; paper: 248 ms, ${(248 / t.stage_ms).toFixed(1)}x); one more dab: re-solve ${ms(t.resolve_ms)} ms (${t.resolve_iterations} iterations${state(t.resolve_converged)}, ${t.resolve_start ?? 'warm'} start)\n`);
  } else {
    console.error('bench: the Node build has no run_texture_benchmark: rebuild it with `node scripts/setup.mjs --bench`');
    failed = true;
  }
  process.exitCode = failed ? 1 : 0;
}

// 4b. a marker dragged over the shirt on the cow, Node (wasm; issue 18): the previews from the kept
//    stages (the drag's first factors its region's system, the next ones reuse it) against the
//    whole transfer the drag's end runs, in the same run. The marker moved is the one nearest the
//    centroid of the markers' targets (a rule, not a choice), dragged in 10 steps of 0.4% of the
//    cow's diagonal along its x axis (each step snapped to its surface by the preview).
if (only !== 'native') {
  const folder = path.dirname(presetFile);
  const resolve = (uri) => { try { return new Uint8Array(fs.readFileSync(path.resolve(folder, uri))); } catch { return undefined; } };
  const jobText = fs.readFileSync(presetFile, 'utf8');
  const job = JSON.parse(jobText);
  const targetText = fs.readFileSync(path.resolve(folder, job.target_body.uri), 'utf8');
  const vertices = targetText.split('\n').filter((l) => l.startsWith('v ')).map((l) => l.trim().split(/\s+/).slice(1, 4).map(Number));
  const lo = [0, 1, 2].map((a) => Math.min(...vertices.map((v) => v[a])));
  const hi = [0, 1, 2].map((a) => Math.max(...vertices.map((v) => v[a])));
  const diagonal = Math.hypot(...hi.map((h, a) => h - lo[a]));
  const targets = job.markers.map((m) => m.target);
  const centroid = [0, 1, 2].map((a) => targets.reduce((sum, t) => sum + t[a], 0) / targets.length);
  const index = targets.map((t, k) => [Math.hypot(...t.map((x, a) => x - centroid[a])), k]).sort((a, b) => a[0] - b[0])[0][1];
  const dragged = (step) => JSON.stringify({ ...job, markers: job.markers.map((m, k) => (k === index ? { ...m, target: [m.target[0] + 0.004 * step * diagonal, m.target[1], m.target[2]] } : m)) });
  const firsts = [];
  const nexts = [];
  const finals = [];
  const corrs = [];
  let last = null;
  for (let r = 0; r < runs; r++) {
    const transferer = new solver.Transferer();
    transferer.keep_for_marker_edits();
    transferer.transfer(jobText, 'shirt-human-to-cow.job.json', resolve, undefined, false).free();
    for (let step = 1; step <= 10; step++) {
      const t0 = performance.now();
      const preview = transferer.preview(dragged(step), 'shirt-human-to-cow.job.json');
      (step === 1 ? firsts : nexts).push(performance.now() - t0);
      last = JSON.parse(preview.report());
      preview.free();
    }
    const t0 = performance.now();
    const out = transferer.transfer(dragged(10), 'shirt-human-to-cow.job.json', resolve, undefined, false);
    finals.push(performance.now() - t0);
    corrs.push(JSON.parse(out.report()).timings_ms.correspondence);
    out.free();
    transferer.free();
  }
  const first = median(firsts);
  const next = median(nexts);
  const final = median(finals);
  console.log(`== a marker dragged over the shirt on the cow, Node (wasm), medians of ${runs} drags of 10 steps (issue 18) ==`);
  console.log(`  marker ${index} ('${job.markers[index].name ?? ''}'), its region ${last.body.region_vertices.toLocaleString('en-US')} free vertices, ${last.body.displaced} displaced at the last step`);
  console.log(`  preview: the drag's first ${ms(first)} ms, ${inC(first)} (region factored), the next ones ${ms(next)} ms, ${inC(next)} (body ${ms(last.timings_ms.body)} ms, garments ${ms(last.timings_ms.garments)} ms at the last)`);
  console.log(`  the whole transfer at the drag's end ${ms(final)} ms, ${inC(final)} (its correspondence ${ms(median(corrs))} ms): a preview is ${(final / next).toFixed(1)}x sooner (the first ${(final / first).toFixed(1)}x)\n`);
}

// ==== 5. startup of the browser app (APP helper; issue 6) ==========================================
// Navigation -> interactive demo for the built site on localhost, cold profile each run, and the
// gzip sizes; `node scripts/bench-startup.mjs` runs this section alone.
if (only !== 'native') {
  const { benchStartup, printStartup } = await import('./bench-startup.mjs');
  try {
    printStartup(await benchStartup(Math.min(runs, 3)));
  } catch (error) {
    console.error(`bench: the startup benchmark failed: ${error.message}`);
    process.exitCode = 1;
  }
}
// ==== end startup =================================================================================

// ==== 5b. the main thread during a transfer in the browser app (issue 24) =========================
// scripts/bench-transfer-browser.mjs: the cow preset's transfer on the Vite dev server in headless
// Chromium; the main thread's long tasks between the click and the result (count, longest, sum),
// as figures: no test bounds them. BROWSER_TRANSFER_BENCH=0 skips it.
if (only !== 'native' && process.env.BROWSER_TRANSFER_BENCH !== '0') {
  const { benchTransferBrowser, printTransferBrowser } = await import('./bench-transfer-browser.mjs');
  try {
    printTransferBrowser(await benchTransferBrowser(Math.min(runs, 3)));
  } catch (error) {
    console.error(`bench: the browser transfer benchmark failed: ${error.message}`);
    process.exitCode = 1;
  }
}
// ==== end browser transfer ========================================================================

// ==== 5. GPU (issue 7): CPU PCG vs GPU PCG vs the direct Cholesky, natively ==================
// solver-wasm/examples/bench_gpu.rs on the demo body midpoint-subdivided to ~27k, 107k, 428k and
// 1.7M triangles (built in memory), plus batched closest points vs the CPU BVH. On a software
// adapter (lavapipe here and in CI) the GPU figures are a CPU emulating a GPU and show correctness
// only; the example says so. GPU_BENCH_MAX_TRIANGLES=500000 skips the 1.7M body (the largest
// takes a few minutes on 2 cores); GPU_BENCH=0 skips the section. `scripts/gpu-bench.sh` runs the
// same on a machine with a real GPU.
if (only !== 'wasm' && process.env.GPU_BENCH !== '0') {
  console.log('-- GPU (cargo run --release --features gpu,bench --example bench_gpu) --');
  const gpuArgs = ['run', '--quiet', '--release', '--features', 'gpu,bench', '--example', 'bench_gpu', '--', '--runs', String(Math.min(runs, 3))];
  const gpu = spawnSync('cargo', gpuArgs, { cwd: path.join(ROOT, 'solver-wasm'), stdio: ['ignore', 'inherit', 'inherit'] });
  if (gpu.status !== 0) {
    console.error('bench: the GPU benchmark failed (no Vulkan driver? node scripts/setup.mjs --bench installs lavapipe)');
    failed = true;
  }
  process.exitCode = failed ? 1 : 0;
}

// ==== 6. large meshes (issue 7): the whole transfer onto a 1M-triangle target, memory per stage ====
// scripts/bench-large.mjs: makehuman_base Loop-subdivided to 1.71M triangles (made here, never
// stored), the female preset's shirt and trousers, in Node (wasm), with the heap peak, the heap held
// and the wasm linear memory after each stage. LARGE_BENCH=0 skips it (about a minute on 2 cores).
if (only !== 'native' && process.env.LARGE_BENCH !== '0') {
  const { makeLargeTarget, runLarge, printLarge } = await import('./bench-large.mjs');
  try {
    const made = makeLargeTarget('base', 1_000_000);
    printLarge('base', made, runLarge('base', made));
  } catch (error) {
    console.error(`bench: the large-mesh benchmark failed: ${error.message}`);
    process.exitCode = 1;
  }
}
// ==== end large meshes ============================================================================
