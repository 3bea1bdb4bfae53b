#!/usr/bin/env node
// scripts/bench.mjs: `npm run bench`. Prints benchmark figures; never asserts on time.
//
// Sections:
//   1. sparse solvers: the foundation issue's six systems built from the shipped meshes, each solved
//      by PCG with Jacobi, IC(0) and Cholesky preconditioners and by a direct sparse Cholesky (faer)
//      as the baseline measured in the same run, natively (cargo, release) and in Node (wasm).
//
//   node scripts/bench.mjs [--runs N] [--only native|wasm]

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

if (only !== 'wasm') {
  console.log('-- native (cargo run --release --example bench) --');
  const native = spawnSync('cargo', ['run', '--quiet', '--release', '--example', 'bench', '--', '--runs', String(runs)], {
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
  const entry = path.join(ROOT, 'solver-wasm', 'pkg-node', 'garment_solver.js');
  if (!fs.existsSync(entry)) {
    console.error('bench: the Node build of the solver is missing: run `node scripts/setup.mjs --all`');
    process.exit(1);
  }
  const solver = createRequire(import.meta.url)(entry);
  const read = (p) => new Uint8Array(fs.readFileSync(path.join(ROOT, 'public', 'assets', p)));
  const report = JSON.parse(solver.run_solver_benchmark(read('human/makehuman_base.obj'), read('garments/shirt.obj'), JSON.stringify({ runs })));
  table(report, 'sparse solvers, Node (wasm)');
}

process.exitCode = failed ? 1 : 0;
