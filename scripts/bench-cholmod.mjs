#!/usr/bin/env node
// scripts/bench-cholmod.mjs: the calibration C of `npm run bench` (issue 18, section 0). Every stage
// time the bench prints also reads as a ratio to C, measured in the same run, so figures from two
// machines compare: C = CHOLMOD (scikit-sparse 0.4.16, supernodal, one thread) factoring and solving
// bench_systems' SP04 correspondence system of the demo body at w_C = 1000 (section 1's
// "SP04 correspondence w_c=1000", 40k unknowns, three right-hand sides).
//
// calibrate({ runs }) sets up what it needs, once, then measures:
//   1. a venv with scikit-sparse under $XDG_CACHE_HOME/garment-transfer/cholmod-venv (or
//      ~/.cache/...): CHOLMOD's headers from apt (libsuitesparse-dev, as root; otherwise it says what
//      to install), with OpenBLAS, since apt alone would pick the reference BLAS for CHOLMOD's dense
//      supernodal blocks; python3-venv / python3-dev / gcc from apt where missing; then pip install
//      numpy scipy cython wheel setuptools, and scikit-sparse==0.4.16 built against them;
//   2. solver-wasm/examples/export_system.rs writes the system to Matrix Market files in a temporary
//      folder and times faer's LLT on it (the side-by-side figure);
//   3. scripts/bench-cholmod.py factors and solves it with CHOLMOD, OpenBLAS and OpenMP limited to
//      one thread, medians of `runs`.
// It never throws: a failure comes back as { error: 'a sentence' } so the rest of the bench runs.
// Set-up steps and their times go to stderr.
//
//   node scripts/bench-cholmod.mjs [--runs N]      prints the C line (CHOLMOD_BENCH=0 in bench.mjs skips it)

import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const SCIKIT_SPARSE = '0.4.16';
const CHOLMOD_HEADER = '/usr/include/suitesparse/cholmod.h';
const ONE_THREAD = { OMP_THREAD_LIMIT: '1', OMP_NUM_THREADS: '1', OPENBLAS_NUM_THREADS: '1', MKL_NUM_THREADS: '1' };

/** Where the venv lives: $XDG_CACHE_HOME/garment-transfer/cholmod-venv, else under ~/.cache. */
export function venvDir() {
  const cache = process.env.XDG_CACHE_HOME || path.join(os.homedir(), '.cache');
  return path.join(cache, 'garment-transfer', 'cholmod-venv');
}

const log = (message) => console.error(`cholmod: ${message}`);
const seconds = (since) => `${((performance.now() - since) / 1000).toFixed(1)} s`;

/** Runs a command, output captured; throws a sentence with the last lines of its output on failure. */
function sh(what, command, commandArgs, options = {}) {
  const result = spawnSync(command, commandArgs, { encoding: 'utf8', maxBuffer: 256 * 1024 * 1024, stdio: ['ignore', 'pipe', 'pipe'], ...options });
  if (result.error || result.status !== 0) {
    const tail = `${result.stderr ?? ''}${result.stdout ?? ''}`.trim().split('\n').slice(-4).join(' | ');
    throw new Error(`${what} failed (${command} ${commandArgs.join(' ')}: ${result.error?.message ?? `exit ${result.status}`}${tail ? `; ${tail}` : ''})`);
  }
  return result.stdout;
}
const succeeds = (command, commandArgs) => {
  const result = spawnSync(command, commandArgs, { stdio: 'ignore' });
  return !result.error && result.status === 0;
};

/** A set-up step, logged with its time. */
function step(what, body) {
  const since = performance.now();
  log(`${what} ...`);
  const out = body();
  log(`${what}: done in ${seconds(since)}`);
  return out;
}

let aptUpdated = false;
/** apt-get install as root; otherwise throws a sentence naming the packages to install. */
function aptInstall(packages, why) {
  const isRoot = typeof process.getuid === 'function' && process.getuid() === 0;
  if (!isRoot || !succeeds('apt-get', ['--version'])) {
    throw new Error(`${why}: install ${packages.join(' ')} (sudo apt-get install -y ${packages.join(' ')}) and rerun`);
  }
  step(`apt-get install ${packages.join(' ')} (${why})`, () => {
    const env = { ...process.env, DEBIAN_FRONTEND: 'noninteractive' };
    if (!aptUpdated) sh('apt-get update', 'apt-get', ['update', '-q'], { env });
    aptUpdated = true;
    sh(`installing ${packages.join(' ')}`, 'apt-get', ['install', '-y', '-q', ...packages], { env });
  });
}

const pythonOf = (venv) => path.join(venv, 'bin', 'python3');
const hasScikitSparse = (python) =>
  fs.existsSync(python) && succeeds(python, ['-c', `import sksparse.cholmod, importlib.metadata as m; assert m.version('scikit-sparse') == '${SCIKIT_SPARSE}'`]);

/** The venv's python with scikit-sparse importable, set up first where it is not. */
export function ensureCholmod() {
  const venv = venvDir();
  const python = pythonOf(venv);
  if (hasScikitSparse(python)) return python;
  const since = performance.now();
  log(`setting up scikit-sparse ${SCIKIT_SPARSE} in ${venv} (once)`);
  if (!fs.existsSync(CHOLMOD_HEADER)) aptInstall(['libsuitesparse-dev', 'libopenblas0-pthread'], `CHOLMOD's headers are missing (${CHOLMOD_HEADER})`);
  if (!succeeds('cc', ['--version'])) aptInstall(['gcc'], 'no C compiler (cc) to build scikit-sparse');
  const system = 'python3';
  if (!succeeds(system, ['--version'])) aptInstall(['python3'], 'no python3');
  const headers = sh('asking python3 for its headers', system, ['-c', "import sysconfig; print(sysconfig.get_paths()['include'])"]).trim();
  if (!fs.existsSync(path.join(headers, 'Python.h'))) aptInstall(['python3-dev'], `python3's headers are missing (${headers}/Python.h)`);
  if (!fs.existsSync(python)) {
    step(`python3 -m venv ${venv}`, () => {
      fs.rmSync(venv, { recursive: true, force: true });
      if (!succeeds(system, ['-m', 'venv', '--help']) || !succeeds(system, ['-c', 'import ensurepip'])) aptInstall(['python3-venv'], 'python3 has no venv module');
      sh('creating the venv', system, ['-m', 'venv', venv]);
    });
  }
  const pip = (what, packages) => step(`pip install ${packages.join(' ')}`, () => sh(what, python, ['-m', 'pip', 'install', '-q', '--disable-pip-version-check', ...packages]));
  pip('installing the build requirements', ['numpy', 'scipy', 'cython', 'wheel', 'setuptools']);
  pip(`building scikit-sparse ${SCIKIT_SPARSE}`, ['--no-build-isolation', `scikit-sparse==${SCIKIT_SPARSE}`]);
  if (!hasScikitSparse(python)) throw new Error(`scikit-sparse ${SCIKIT_SPARSE} was installed in ${venv} but does not import`);
  log(`set-up done in ${seconds(since)}`);
  return python;
}

/** faer's LLT (from export_system) and CHOLMOD on the calibration system, medians of `runs`. */
function measure(python, runs) {
  const folder = fs.mkdtempSync(path.join(os.tmpdir(), 'garment-cholmod-'));
  try {
    const cargo = path.join(process.env.CARGO_HOME || path.join(os.homedir(), '.cargo'), 'bin', 'cargo');
    const exportArgs = ['run', '--quiet', '--release', '--features', 'bench', '--example', 'export_system', '--', folder, '--runs', String(runs)];
    const exported = step('export_system (built first where needed): the system to Matrix Market, faer LLT on it', () =>
      JSON.parse(sh('exporting the system', fs.existsSync(cargo) ? cargo : 'cargo', exportArgs, { cwd: path.join(ROOT, 'solver-wasm') })));
    const env = { ...process.env, ...ONE_THREAD };
    const cholmod = step('bench-cholmod.py: CHOLMOD on it', () =>
      JSON.parse(sh('CHOLMOD', python, [path.join(ROOT, 'scripts', 'bench-cholmod.py'), exported.matrix, exported.rhs, '--runs', String(runs)], { env })));
    return { system: exported.system, ...cholmod, faer: exported.faer };
  } finally {
    fs.rmSync(folder, { recursive: true, force: true });
  }
}

/**
 * The calibration: { system, unknowns, nnz, columns, factor_ms, solve_ms, total_ms,
 * relative_residual, runs, factor_nnz, scikit_sparse, faer: { factor_ms, solve_ms, ... } },
 * or { error } with a sentence when anything failed.
 */
export function calibrate({ runs = 5 } = {}) {
  try {
    return measure(ensureCholmod(), runs);
  } catch (error) {
    return { error: `the calibration C was not measured: ${error.message}` };
  }
}

/** The C line of the bench. */
export function formatC(c) {
  if (c.error) return `C = - (${c.error})`;
  const fmt = (x) => (x < 100 ? x.toFixed(1) : x.toFixed(0));
  const faer = c.faer.factor_ms + c.faer.solve_ms;
  return `C = CHOLMOD supernodal, one thread: factor ${fmt(c.factor_ms)} ms + solve ${fmt(c.solve_ms)} ms = ${fmt(c.total_ms)} ms on ${c.unknowns.toLocaleString('en-US')} unknowns`
    + ` (${c.nnz.toLocaleString('en-US')} nonzeros, ${c.columns} right-hand sides, residual ${c.relative_residual.toExponential(1)}, median of ${c.runs};`
    + ` faer LLT on the same system: ${fmt(faer)} ms, ${(faer / c.total_ms).toFixed(2)} C)`;
}

if (import.meta.url === pathToFileURL(process.argv[1] ?? '').href) {
  const args = process.argv.slice(2);
  const at = args.indexOf('--runs');
  const runs = at >= 0 ? Number(args[at + 1]) : 5;
  if (!Number.isInteger(runs) || runs < 1) {
    console.error('bench-cholmod: --runs needs a positive whole number');
    process.exit(2);
  }
  const c = calibrate({ runs });
  console.log(formatC(c));
  process.exitCode = c.error ? 1 : 0;
}
