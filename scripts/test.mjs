#!/usr/bin/env node
// scripts/test.mjs: run every test suite in order, streaming its output; stop at the first
// failing suite with a non-zero exit. The last line printed is always "N passed, N failed"
// (suites counted). `npm test` runs `node scripts/setup.mjs --test` first (the shipped wasm builds and
// the test builds with the features bench + debug-faults: solver-wasm/pkg-test, pkg-node-test).
//
//   node scripts/test.mjs                 all suites (what `npm test` and CI run)
//   node scripts/test.mjs --only a,unit   a subset, by letter or name (while developing)
//   node scripts/test.mjs --list          list the suites
//
// A suite whose directory or input is missing FAILS: a suite must never pass by running nothing,
// and there is no silent skip (a plan that answers { skip } fails too); leave suites out with --only.
// Before any suite, scripts/lint-timing.mjs reads the test files and refuses a wall-clock bound (a
// measured time compared with a constant, file:line): how long things take is npm run bench's.

import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { lintRepository } from './lint-timing.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
process.chdir(ROOT);

// cargo-installed tools (wasm-pack, wasm-bindgen-test-runner) must be on PATH for the suites.
const CARGO_BIN = path.join(process.env.CARGO_HOME || path.join(os.homedir(), '.cargo'), 'bin');
process.env.PATH = [CARGO_BIN, ...(process.env.PATH || '').split(path.delimiter)
  .filter((p) => p && path.resolve(p) !== path.resolve(CARGO_BIN))].join(path.delimiter);

const exists = (p) => fs.existsSync(path.join(ROOT, p));

/** Test files under dir, by the naming rules of `node --test <dir>` (Node 20). */
function nodeTestFiles(dir) {
  const isTest = (rel) => {
    const base = path.basename(rel);
    if (!/\.(c|m)?js$/.test(base)) return false;
    const stem = base.replace(/\.(c|m)?js$/, '');
    return stem === 'test' || stem.startsWith('test-') || /[.\-_]test$/.test(stem)
      || rel.split(path.sep).slice(0, -1).includes('test');
  };
  const out = [];
  const walk = (rel) => {
    for (const e of fs.readdirSync(path.join(ROOT, rel), { withFileTypes: true })) {
      if (e.name === 'node_modules' || e.name.startsWith('.')) continue;
      const r = path.join(rel, e.name);
      if (e.isDirectory()) walk(r);
      else if (isTest(path.relative(dir, r))) out.push(r);
    }
  };
  walk(dir);
  return out.sort();
}

/** `node --test` over a directory; files are listed explicitly so that an empty directory fails. */
function nodeTestSuite(dir) {
  return () => {
    if (!exists(dir)) return { fail: `${dir}/ does not exist` };
    const files = nodeTestFiles(dir);
    if (!files.length) return { fail: `no test files (*.test.mjs, ...) under ${dir}/` };
    return { cmd: process.execPath, args: ['--test', ...files], show: `node --test ${dir}/ (${files.length} files)` };
  };
}

function needs(paths, cmd) {
  return () => {
    const missing = paths.filter((p) => !exists(p));
    return missing.length ? { fail: `missing ${missing.join(', ')}` } : cmd;
  };
}

/** `plan`, once the wasm packages `dirs` (under solver-wasm/) are built. */
function testPackages(dirs, plan) {
  return () => {
    const missing = dirs.filter((d) => !exists(`solver-wasm/${d}/package.json`));
    return missing.length ? { fail: `missing ${missing.map((d) => `solver-wasm/${d}/`).join(', ')}: run node scripts/setup.mjs --test` } : plan();
  };
}

// ==== THE TEST SUITES, run in this order ======================================================
// To add a suite, add an entry: id (letter for --only), name (also accepted by --only), title,
// and plan: a function returning { cmd, args, cwd?, env? } to run or { fail: why }. (A { skip: why }
// is counted as a failure: a suite that cannot run says why and fails.)
// The native suites build with the profile test-fast (solver-wasm/Cargo.toml: release without LTO, so
// that linking each test binary is quick) and every Rust suite with the feature bench (its modules
// have tests, and tests/gpu.rs builds its systems with them).
const NATIVE_PROFILE = ['--profile', 'test-fast'];
const SUITES = [
  // ---- lint (issue 19): the crate formatted as rustfmt.toml says, and clippy without a warning
  {
    id: 'f', name: 'rustfmt', title: 'Rust formatting (cargo fmt --check)',
    plan: needs(['solver-wasm/Cargo.toml', 'solver-wasm/rustfmt.toml'], { cmd: 'cargo', args: ['fmt', '--check'], cwd: 'solver-wasm' }),
  },
  {
    id: 'g', name: 'clippy', title: 'Rust lints (cargo clippy -D warnings)',
    plan: needs(['solver-wasm/Cargo.toml'], { cmd: 'cargo', args: ['clippy', ...NATIVE_PROFILE, '--all-targets', '--features', 'gpu,bench,debug-faults', '--', '-D', 'warnings'], cwd: 'solver-wasm' }),
  },
  {
    id: 'a', name: 'rust', title: 'native Rust tests',
    plan: needs(['solver-wasm/Cargo.toml'], { cmd: 'cargo', args: ['test', ...NATIVE_PROFILE, '--features', 'bench'], cwd: 'solver-wasm' }),
  },
  {
    id: 'b', name: 'wasm', title: 'Rust tests under wasm (Node)',
    plan: needs(['solver-wasm/Cargo.toml'], { cmd: 'wasm-pack', args: ['test', '--node', '--release', 'solver-wasm', '--features', 'bench'] }),
  },
  // ---- GPU suites (issue 7): the gpu feature on a software GPU (lavapipe natively, SwiftShader
  // WebGPU in headless Chromium), so they run on every machine and in CI.
  {
    id: 'a2', name: 'rust-gpu', title: 'native Rust GPU tests (Vulkan; lavapipe where no GPU)',
    plan: () => {
      const icds = ['/usr/share/vulkan/icd.d', '/etc/vulkan/icd.d'].flatMap((d) => (fs.existsSync(d) ? fs.readdirSync(d) : []));
      if (!icds.length) return { fail: 'no Vulkan driver (no ICD in /usr/share/vulkan/icd.d); run node scripts/setup.mjs --test (installs lavapipe, mesa-vulkan-drivers)' };
      return needs(['solver-wasm/Cargo.toml'], { cmd: 'cargo', args: ['test', ...NATIVE_PROFILE, '--features', 'gpu,bench', '--test', 'gpu'], cwd: 'solver-wasm' })();
    },
  },
  {
    id: 'b2', name: 'wasm-gpu', title: 'Rust GPU tests in headless Chromium (WebGPU on SwiftShader)',
    plan: () => {
      const onPath = (bin) => (process.env.PATH || '').split(path.delimiter).map((d) => path.join(d, bin)).find((f) => fs.existsSync(f));
      const driver = onPath('chromedriver');
      if (!driver || !onPath('chromium')) return { fail: 'chromium or chromedriver missing; run node scripts/setup.mjs --test' };
      // cargo runs the wasm test through wasm-bindgen-test-runner, which drives Chromium through
      // chromedriver; solver-wasm/webdriver.json gives Chromium its WebGPU-on-SwiftShader flags.
      // (Not wasm-pack test: it builds every test target, this suite needs only tests/gpu.rs.)
      // The runner gives the whole page, every test in it, 20 s by default; on a loaded 2-core CI
      // machine SwiftShader took longer and the run was killed mid-test (stop 27). The limit here is
      // only a hang guard, never a speed check: a stuck page still fails, after 15 minutes.
      return needs(['solver-wasm/Cargo.toml', 'solver-wasm/webdriver.json'], { cmd: 'cargo', cwd: 'solver-wasm',
        args: ['test', '--target', 'wasm32-unknown-unknown', '--release', '--features', 'gpu,bench', '--test', 'gpu'],
        env: { CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER: 'wasm-bindgen-test-runner', CHROMEDRIVER: driver,
          WASM_BINDGEN_TEST_TIMEOUT: process.env.WASM_BINDGEN_TEST_TIMEOUT || '900' } })();
    },
  },
  // ---- the app's TypeScript checked as web/tsconfig.json says (strict; vitest and Vite only strip types)
  {
    id: 'h', name: 'types', title: 'TypeScript type check (tsc --noEmit)',
    plan: () => {
      if (!exists('node_modules/typescript/bin/tsc')) return { fail: 'node_modules/typescript missing (run node scripts/setup.mjs)' };
      return needs(['web/tsconfig.json'], { cmd: process.execPath, args: ['node_modules/typescript/bin/tsc', '-p', 'web/tsconfig.json'],
        show: 'node node_modules/typescript/bin/tsc -p web/tsconfig.json' })();
    },
  },
  {
    id: 'c', name: 'unit', title: 'TypeScript unit tests (vitest)',
    plan: () => {
      const names = ['vitest.config.ts', 'vitest.config.mts', 'vitest.config.js', 'vitest.config.mjs'];
      const config = ['web', '.'].flatMap((d) => names.map((n) => path.join(d, n))).find(exists);
      if (!config) return { fail: 'no web/vitest.config.ts or vitest.config.ts' };
      if (!exists('node_modules/vitest/vitest.mjs')) return { fail: 'node_modules/vitest missing (run node scripts/setup.mjs)' };
      return { cmd: process.execPath, args: ['node_modules/vitest/vitest.mjs', 'run', '--config', config],
        show: `node node_modules/vitest/vitest.mjs run --config ${config}` };
    },
  },
  // The fault hook's tests load the test packages (node: pkg-node-test, e2e: a site built on pkg-test).
  { id: 'd', name: 'node', title: 'Node tests of the wasm package and CLI', plan: testPackages(['pkg-node', 'pkg-node-test'], nodeTestSuite('tests/node')) },
  { id: 'e', name: 'e2e', title: 'browser end-to-end tests', plan: testPackages(['pkg', 'pkg-test'], nodeTestSuite('tests/e2e')) },
];
// ==============================================================================================

const USAGE = 'usage: node scripts/test.mjs [--only a,b,...] [--list]';
const argv = process.argv.slice(2);
let selected = SUITES;
for (let i = 0; i < argv.length; i++) {
  const a = argv[i];
  if (a === '--list') {
    for (const s of SUITES) console.log(`${s.id}  ${s.name.padEnd(8)} ${s.title}`);
    process.exit(0);
  } else if (a === '--only' || a.startsWith('--only=')) {
    const list = a === '--only' ? argv[++i] : a.slice('--only='.length);
    const wanted = (list || '').split(',').map((w) => w.trim()).filter(Boolean);
    const unknown = wanted.filter((w) => !SUITES.some((s) => s.id === w || s.name === w));
    if (!wanted.length || unknown.length) {
      console.error(`test: unknown suite ${unknown.join(',') || '(none given)'}; choose from ${SUITES.map((s) => `${s.id}/${s.name}`).join(', ')}`);
      process.exit(2);
    }
    selected = SUITES.filter((s) => wanted.includes(s.id) || wanted.includes(s.name));
  } else if (a === '--help' || a === '-h') {
    console.log(USAGE);
    process.exit(0);
  } else {
    console.error(`test: unknown argument ${a}\n${USAGE}`);
    process.exit(2);
  }
}

let passed = 0;
let failed = 0;
const start = Date.now();
const secs = (since) => `${((Date.now() - since) / 1000).toFixed(1)}s`;

// The timing lint (issue 24): no suite runs while a test file bounds a measured time.
const lint = lintRepository(ROOT);
if (lint.problems.length) {
  console.log(`\n== timing lint (scripts/lint-timing.mjs, ${lint.files} test files): FAILED`);
  for (const problem of lint.problems) console.log(`${problem.file}:${problem.line}: ${problem.message}`);
  console.log(`no suite run: a test asserts behaviour, not speed; move the figure to npm run bench (scripts/bench.mjs)`);
  console.log(`\n0 passed, 1 failed`);
  process.exit(1);
}
console.log(`timing lint: ${lint.files} test files, no wall-clock bound`);

for (const [i, suite] of selected.entries()) {
  const tag = `[${suite.id}] ${suite.title}`;
  const planned = suite.plan();
  // a suite never passes, nor drops out of the count, by running nothing
  const p = planned.skip ? { fail: `it would be skipped (${planned.skip}); a suite never passes by running nothing: leave it out with --only` } : planned;
  if (p.fail) {
    console.log(`\n== ${tag}: FAILED (${p.fail})`);
    failed++;
  } else {
    console.log(`\n== ${tag}: ${p.show || `${p.cmd} ${p.args.join(' ')}`}${p.cwd ? `  (in ${p.cwd}/)` : ''}`);
    const since = Date.now();
    const r = spawnSync(p.cmd, p.args, { cwd: path.join(ROOT, p.cwd || '.'), stdio: 'inherit', env: p.env ? { ...process.env, ...p.env } : process.env });
    const ok = !r.error && r.status === 0;
    const why = r.error ? (r.error.code === 'ENOENT' ? `${p.cmd} not found; run node scripts/setup.mjs --test` : r.error.message)
      : r.status !== 0 ? `exit ${r.status ?? r.signal}` : '';
    console.log(`-- ${tag}: ${ok ? 'passed' : `FAILED (${why})`} in ${secs(since)}`);
    if (ok) passed++; else failed++;
  }
  if (failed) {
    const rest = selected.slice(i + 1).map((s) => s.id);
    if (rest.length) console.log(`stopping at the first failure; not run: ${rest.join(', ')}`);
    break;
  }
}

console.log(`\ntests took ${secs(start)}`);
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
