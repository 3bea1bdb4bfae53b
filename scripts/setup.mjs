#!/usr/bin/env node
// scripts/setup.mjs: one idempotent set-up step, run before `npm start`, `npm run build`,
// `npm test` and `npm run bench`. It runs before the npm packages exist, so it uses only
// Node built-ins. Each step checks first and skips what is already done (one line either way).
//
//   node scripts/setup.mjs [--web]   npm packages, Rust wasm target, wasm-bindgen-cli, then the
//                                    wasm package for the browser (solver-wasm/pkg)
//   node scripts/setup.mjs --all     all of --web, plus Chromium + chromedriver + lavapipe (apt,
//                                    when root) and the Node build of the wasm (solver-wasm/pkg-node)
//   node scripts/setup.mjs --test    all of --all, plus wasm-pack (suite b runs `wasm-pack test`),
//                                    Blender (apt, when root; the add-on's test) and the test builds
//                                    (`npm test`): the crate's features bench + debug-faults (the
//                                    fault hook debug_panic), for the web (solver-wasm/pkg-test) and
//                                    Node (solver-wasm/pkg-node-test)
//   node scripts/setup.mjs --bench   all of --all, plus the Node build with the benchmark exports
//                                    (feature bench, solver-wasm/pkg-bench) that `npm run bench` runs
//   --verbose                        show the full output of cargo / wasm-pack / apt
//
// Exits non-zero with one line "setup: FAILED at <step>: ..." when a step fails.
//
// First run on a bare machine (issue 20): the wasm packages are built as wasm-pack builds them,
// without wasm-pack: `cargo build --lib --release --target wasm32-unknown-unknown` and then
// `wasm-bindgen --target T --typescript`, the package.json and .gitignore written as wasm-pack 0.15.1
// writes them (Cargo.toml sets wasm-opt = false for wasm-pack, so it ran no wasm-opt either): the
// same files, byte for byte. wasm-pack is installed only for the tests. npm ci, the cargo install of
// wasm-bindgen-cli and the crate's wasm build run at the same time; wasm-bindgen runs on each build
// once the CLI is there. The CLI is installed without its default feature (rustls: its test runner
// talks plain http to a local webdriver) and with a cheaper release profile (CLI_PROFILE below).
// Measured in README.md's set-up paragraph (2 shared cores, empty CARGO_HOME and npm cache).

import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
process.chdir(ROOT);

// ---- versions and names (keep in step with solver-wasm/Cargo.toml) -------------------------
// The wasm-bindgen CLI must equal the wasm-bindgen crate version in solver-wasm/Cargo.lock;
// when that file exists its version wins over this default.
const DEFAULT_WASM_BINDGEN_VERSION = '0.2.130';
const WASM_PACK_VERSION = '0.15.1';
const WASM_TARGET = 'wasm32-unknown-unknown';
const CRATE_DIR = 'solver-wasm';
const BROWSER_APT_PACKAGES = ['chromium', 'chromium-driver', 'mesa-vulkan-drivers'];
// For --test: headless Blender runs the add-on's test (tests/node/blender.test.mjs); its glTF
// add-on imports numpy, which Debian's blender package does not pull in.
const TEST_APT_PACKAGES = ['blender', 'python3-numpy'];
// The cargo profile the wasm tools are installed with (env overrides of their release profile):
// they run for seconds on our one crate, so their own optimisation is not worth minutes of build.
const CLI_PROFILE = {
  CARGO_PROFILE_RELEASE_OPT_LEVEL: '1',
  CARGO_PROFILE_RELEASE_CODEGEN_UNITS: '256',
  CARGO_PROFILE_RELEASE_LTO: 'false',
  CARGO_PROFILE_RELEASE_DEBUG: 'false',
  CARGO_PROFILE_RELEASE_INCREMENTAL: 'false',
};
// pkg and pkg-node are shipped (the app, the command line): default features only. The others carry
// what is not product code (issue 19) and are never shipped: the test builds have both features (the
// fault hook for the robustness tests; the benchmark exports so that the test of the shipped
// packages' exports sees the names it looks for), pkg-bench the benchmarks alone.
const TEST_FEATURES = ['bench', 'debug-faults'];
const WASM_BUILDS = {
  web: { target: 'web', outDir: 'pkg' },
  node: { target: 'nodejs', outDir: 'pkg-node' },
  'web-test': { target: 'web', outDir: 'pkg-test', features: TEST_FEATURES },
  'node-test': { target: 'nodejs', outDir: 'pkg-node-test', features: TEST_FEATURES },
  'node-bench': { target: 'nodejs', outDir: 'pkg-bench', features: ['bench'] },
};
const STAMP_NAME = '.setup-stamp';

// ---- arguments ------------------------------------------------------------------------------
const USAGE = 'usage: node scripts/setup.mjs [--web | --all | --test | --bench] [--verbose]';
const args = process.argv.slice(2);
let mode = 'web';
const extraBuilds = []; // --test, --bench: builds beyond --all's, in this order
let verbose = process.env.SETUP_VERBOSE === '1';
for (const a of args) {
  if (a === '--web') mode = mode === 'all' ? 'all' : 'web';
  else if (a === '--all') mode = 'all';
  else if (a === '--test' || a === '--bench') {
    mode = 'all';
    for (const kind of a === '--test' ? ['web-test', 'node-test'] : ['node-bench']) if (!extraBuilds.includes(kind)) extraBuilds.push(kind);
  }
  else if (a === '--verbose' || a === '-v') verbose = true;
  else if (a === '--help' || a === '-h') { console.log(USAGE); process.exit(0); }
  else { console.error(`setup: unknown argument ${a}\n${USAGE}`); process.exit(2); }
}

// ---- environment: cargo-installed tools must be found by every child process -----------------
const CARGO_HOME = process.env.CARGO_HOME || path.join(os.homedir(), '.cargo');
const CARGO_BIN = path.join(CARGO_HOME, 'bin');
process.env.PATH = [CARGO_BIN, ...(process.env.PATH || '').split(path.delimiter)
  .filter((p) => p && path.resolve(p) !== path.resolve(CARGO_BIN))].join(path.delimiter);
process.env.DEBIAN_FRONTEND = 'noninteractive';
const IS_ROOT = typeof process.getuid === 'function' && process.getuid() === 0;

// ---- helpers --------------------------------------------------------------------------------
const t0 = Date.now();
const secs = (since) => `${((Date.now() - since) / 1000).toFixed(1)}s`;
const say = (msg) => console.log(`setup: ${msg}`);

/** Children started by runAsync and still running: a failed step stops them before setup exits. */
const running = new Set();

function fail(step, msg) {
  console.error(`setup: FAILED at ${step}: ${msg}`);
  for (const child of running) child.kill('SIGTERM');
  process.exit(1);
}

/** Run a command and return its stdout, or null if it is missing or exits non-zero. */
function probe(cmd, cmdArgs, opts = {}) {
  const r = spawnSync(cmd, cmdArgs, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'], ...opts });
  return r.error || r.status !== 0 ? null : r.stdout;
}
/** Whether a command runs and exits 0. */
const works = (cmd, cmdArgs, opts) => probe(cmd, cmdArgs, opts) !== null;

/**
 * Run a command for a step. quiet: capture the output and show its tail only on failure
 * (unless --verbose); otherwise stream it. Fails the step on a non-zero exit.
 */
function run(step, cmd, cmdArgs, { quiet = false, cwd = ROOT } = {}) {
  const capture = quiet && !verbose;
  const r = spawnSync(cmd, cmdArgs, {
    cwd,
    encoding: 'utf8',
    stdio: capture ? ['ignore', 'pipe', 'pipe'] : 'inherit',
    maxBuffer: 256 * 1024 * 1024,
  });
  const line = `${cmd} ${cmdArgs.join(' ')}`;
  if (r.error) fail(step, `could not run \`${line}\` (${r.error.code === 'ENOENT' ? `${cmd} not found` : r.error.message})`);
  if (r.status !== 0) {
    if (capture) {
      const tail = `${r.stdout || ''}${r.stderr || ''}`.trimEnd().split('\n').slice(-40).join('\n');
      if (tail) console.error(tail);
    }
    fail(step, `\`${line}\` exited with ${r.status ?? r.signal}`);
  }
}

/**
 * Run a command for a step beside others: its output is kept (its last 40 lines shown if it fails)
 * unless --verbose, where it streams. Resolves when it exits 0; fails the step (and setup) otherwise.
 */
function runAsync(step, cmd, cmdArgs, { cwd = ROOT, env = {} } = {}) {
  return new Promise((resolve) => {
    const line = `${cmd} ${cmdArgs.join(' ')}`;
    const child = spawn(cmd, cmdArgs, { cwd, env: { ...process.env, ...env }, stdio: verbose ? 'inherit' : ['ignore', 'pipe', 'pipe'] });
    running.add(child);
    let output = '';
    const keep = (chunk) => { output = (output + chunk).slice(-256 * 1024); };
    child.stdout?.on('data', keep);
    child.stderr?.on('data', keep);
    child.on('error', (e) => fail(step, `could not run \`${line}\` (${e.code === 'ENOENT' ? `${cmd} not found` : e.message})`));
    child.on('close', (code, signal) => {
      running.delete(child);
      if (code === 0) return resolve();
      const tail = output.trimEnd().split('\n').slice(-40).join('\n');
      if (tail) console.error(tail);
      fail(step, `\`${line}\` exited with ${code ?? signal}`);
    });
  });
}

const exists = (p) => fs.existsSync(p);
const mtime = (p) => { try { return fs.statSync(p).mtimeMs; } catch { return 0; } };
const versionOf = (out) => (out && /(\d+\.\d+\.\d+\S*)/.exec(out)?.[1]) || null;

/** Newest modification time among files under a directory (recursive). */
function newestUnder(dir) {
  let newest = 0;
  let entries;
  try { entries = fs.readdirSync(dir, { withFileTypes: true }); } catch { return 0; }
  for (const e of entries) {
    const p = path.join(dir, e.name);
    newest = Math.max(newest, e.isDirectory() ? newestUnder(p) : mtime(p));
  }
  return newest;
}

// ---- steps ----------------------------------------------------------------------------------

async function stepNpm() {
  const step = 'npm packages';
  const lock = 'package-lock.json';
  const hidden = path.join('node_modules', '.package-lock.json');
  const hasLock = exists(lock);
  // A package removed by hand (or an install cut short) leaves the hidden lock newer than the lock.
  const manifest = JSON.parse(fs.readFileSync('package.json', 'utf8'));
  const absent = Object.keys({ ...manifest.dependencies, ...manifest.devDependencies }).find((name) => !exists(path.join('node_modules', name, 'package.json')));
  const reason = !exists('node_modules') ? 'node_modules missing'
    : !exists(hidden) ? 'node_modules/.package-lock.json missing'
    : mtime(hasLock ? lock : 'package.json') > mtime(hidden) ? `${hasLock ? lock : 'package.json'} changed`
    : absent ? `node_modules/${absent} missing`
    : null;
  if (!reason) return say('npm packages up to date, skipped');
  const sub = hasLock ? 'ci' : 'install';
  const since = Date.now();
  say(`npm ${sub} (${reason}), beside the cargo steps`);
  await runAsync(step, 'npm', [sub, '--no-audit', '--no-fund', '--loglevel=error']);
  say(`npm ${sub} done (${secs(since)})`);
  // npm may rewrite package-lock.json after node_modules/.package-lock.json; make the
  // hidden lock the newer one so the next run skips.
  if (exists(hidden)) { const now = new Date(); fs.utimesSync(hidden, now, now); }
}

/** dpkg status of Debian packages: returns the list of those not installed, or null without dpkg. */
function missingDebs(pkgs) {
  if (!works('dpkg-query', ['--version'])) return null;
  return pkgs.filter((p) => !(probe('dpkg-query', ['-W', '-f=${db:Status-Abbrev}', p]) || '').startsWith('ii'));
}

let aptUpdated = false;
/** Install Debian packages when root with apt; returns false (after one line of advice) otherwise. */
function aptInstall(step, pkgs, why) {
  if (!IS_ROOT || !works('apt-get', ['--version'])) {
    say(`missing for ${why}: ${pkgs.join(' ')}; install with \`sudo apt-get install -y ${pkgs.join(' ')}\`, skipped`);
    return false;
  }
  const since = Date.now();
  say(`apt-get install ${pkgs.join(' ')} (${why})`);
  if (!aptUpdated) { run(step, 'apt-get', ['update', '-q'], { quiet: true }); aptUpdated = true; }
  run(step, 'apt-get', ['install', '-y', '-q', ...pkgs], { quiet: true });
  say(`installed ${pkgs.join(' ')} (${secs(since)})`);
  return true;
}

function stepSystemPackages() {
  // A C linker is needed to build host code (build scripts, proc macros, cargo install).
  const wantCc = !works('cc', ['--version']);
  if (mode !== 'all') {
    if (wantCc && !aptInstall('C toolchain', ['build-essential'], 'the Rust build (no `cc` found)')) {
      fail('C toolchain', 'no C compiler/linker `cc` found; install build-essential (Debian) or gcc');
    }
    return;
  }
  const forTests = extraBuilds.includes('node-test');
  const wanted = [...BROWSER_APT_PACKAGES, ...(forTests ? TEST_APT_PACKAGES : [])];
  const step = `${forTests ? 'browser and Blender' : 'browser'} packages (apt)`;
  let missing = missingDebs(wanted);
  if (missing === null) {
    // Not a Debian system: look for the binaries the tests use.
    const have = ['chromium', 'chromedriver'].every((b) => works(b, ['--version']));
    missing = have ? [] : BROWSER_APT_PACKAGES;
    if (forTests && !works('blender', ['--version'])) missing.push(...TEST_APT_PACKAGES);
  }
  if (!missing.length && !wantCc) {
    return say(`${wanted.join(', ')} present, skipped`);
  }
  const pkgs = [...(wantCc ? ['build-essential'] : []), ...missing];
  const why = [wantCc && 'the Rust build', 'browser tests', forTests && 'the Blender add-on test'].filter(Boolean).join(', ');
  if (!aptInstall(step, pkgs, why) && wantCc) {
    fail('C toolchain', 'no C compiler/linker `cc` found; install build-essential (Debian) or gcc');
  }
}

function stepRustTarget() {
  const step = 'Rust wasm target';
  // Run inside the crate (when there) so that a rust-toolchain file in it is honoured.
  const cwd = exists(CRATE_DIR) ? path.join(ROOT, CRATE_DIR) : ROOT;
  if (!works('cargo', ['--version'], { cwd })) fail('Rust', 'cargo not found; install Rust with rustup (https://rustup.rs)');
  const sysroot = (probe('rustc', ['--print', 'sysroot'], { cwd }) || '').trim();
  if (sysroot && exists(path.join(sysroot, 'lib', 'rustlib', WASM_TARGET))) {
    return say(`${WASM_TARGET} target present, skipped`);
  }
  if (!works('rustup', ['--version'], { cwd })) {
    fail(step, `the ${WASM_TARGET} target is missing and rustup was not found to add it`);
  }
  say(`rustup target add ${WASM_TARGET}`);
  run(step, 'rustup', ['target', 'add', WASM_TARGET], { quiet: true, cwd });
}

/** For the tests (--test): rustfmt and clippy, which the lint suites run (rustup's default profile has them). */
function stepRustLintTools() {
  const cwd = exists(CRATE_DIR) ? path.join(ROOT, CRATE_DIR) : ROOT;
  const missing = [['rustfmt', ['fmt', '--version']], ['clippy', ['clippy', '--version']]].filter(([, probeArgs]) => !works('cargo', probeArgs, { cwd })).map(([c]) => c);
  if (!missing.length) return say('rustfmt and clippy present, skipped');
  if (!works('rustup', ['--version'], { cwd })) fail('Rust lint tools', `${missing.join(' and ')} missing and rustup was not found to add them`);
  say(`rustup component add ${missing.join(' ')}`);
  run('Rust lint tools', 'rustup', ['component', 'add', ...missing], { quiet: true, cwd });
}

function wasmBindgenVersion() {
  // The CLI must match the crate's wasm-bindgen exactly; Cargo.lock is authoritative.
  try {
    const lock = fs.readFileSync(path.join(CRATE_DIR, 'Cargo.lock'), 'utf8');
    const m = /\[\[package\]\]\s*name = "wasm-bindgen"\s*version = "([^"]+)"/.exec(lock);
    if (m) return m[1];
  } catch { /* no lock yet */ }
  try {
    const toml = fs.readFileSync(path.join(CRATE_DIR, 'Cargo.toml'), 'utf8');
    const m = /^\s*wasm-bindgen\s*=\s*(?:\{[^}\n]*version\s*=\s*)?"=(\d+\.\d+\.\d+)"/m.exec(toml);
    if (m) return m[1];
  } catch { /* fall through */ }
  return DEFAULT_WASM_BINDGEN_VERSION;
}

/**
 * cargo install a tool (if `bin --version` does not report `version`), with the cheap profile
 * CLI_PROFILE and `extraArgs` (e.g. --no-default-features); runs beside the other steps.
 */
async function stepCargoTool(crate, bin, version, extraArgs = []) {
  const step = `${crate} ${version}`;
  const have = versionOf(probe(bin, ['--version']));
  if (have === version) return say(`${crate} ${version} present, skipped`);
  const since = Date.now();
  say(`cargo install ${crate} --version ${version}${extraArgs.map((a) => ` ${a}`).join('')}${have ? ` (found ${have})` : ''}; takes a few minutes`);
  await runAsync(step, 'cargo', ['install', crate, '--version', version, '--root', CARGO_HOME, '--force',
    ...extraArgs, ...(verbose ? [] : ['--quiet'])], { env: CLI_PROFILE });
  const now = versionOf(probe(bin, ['--version']));
  if (now !== version) fail(step, `after cargo install, \`${bin} --version\` reports ${now || 'nothing'}`);
  say(`${crate} ${version} installed into ${CARGO_BIN} (${secs(since)})`);
}

/** The [package] fields of the crate's Cargo.toml that wasm-pack puts in package.json. */
function crateManifest() {
  const toml = fs.readFileSync(path.join(CRATE_DIR, 'Cargo.toml'), 'utf8');
  const section = /^\[package\]\s*$([\s\S]*?)(?=^\[|(?![\s\S]))/m.exec(toml)?.[1] || '';
  const field = (key) => new RegExp(`^${key}\\s*=\\s*"([^"]*)"`, 'm').exec(section)?.[1];
  const name = field('name');
  if (!name || !field('version')) fail('wasm build', `no [package] name and version in ${path.join(CRATE_DIR, 'Cargo.toml')}`);
  return { name, version: field('version'), description: field('description'), license: field('license'), repository: field('repository') };
}

/**
 * The package.json wasm-pack 0.15.1 writes for `--target web` (ES module) or `nodejs` (CommonJS):
 * same keys in the same order, pretty-printed with a final newline.
 */
function packageJson(target, outDir) {
  const m = crateManifest();
  const stem = m.name.replace(/-/g, '_');
  const files = [`${stem}_bg.wasm`, `${stem}.js`, `${stem}.d.ts`];
  if (exists(path.join(outDir, 'snippets'))) files.push('snippets');
  const json = {
    name: m.name,
    ...(target === 'web' ? { type: 'module' } : {}),
    description: m.description,
    version: m.version,
    license: m.license,
    repository: m.repository ? { type: 'git', url: m.repository } : undefined,
    files,
    main: `${stem}.js`,
    types: `${stem}.d.ts`,
    ...(target === 'web' ? { sideEffects: ['./snippets/*'] } : {}),
  };
  return `${JSON.stringify(json, null, 2)}\n`;
}

/** Whether the wasm package of `kind` is up to date (its stamp matches and is newer than the crate). */
function wasmBuildState(kind) {
  const { target, outDir, features = [] } = WASM_BUILDS[kind];
  const out = path.join(CRATE_DIR, outDir);
  const stamp = path.join(out, STAMP_NAME);
  const crate = (f) => path.join(CRATE_DIR, f);
  const stampText = `wasm-bindgen ${wasmBindgenVersion()} cargo build --lib --release --target ${WASM_TARGET}${features.length ? ` --features ${features.join(',')}` : ''}; wasm-bindgen --target ${target}\n`;
  const newestInput = Math.max(newestUnder(crate('src')), mtime(crate('Cargo.toml')), mtime(crate('Cargo.lock')), mtime(crate('build.rs')));
  // A package wasm-pack 0.15.1 built (the stamp before issue 20) with the same wasm-bindgen, target
  // and features holds the same files as this build, so it stays up to date.
  const wasmPackStamp = `wasm-pack 0.15.1 wasm-bindgen ${wasmBindgenVersion()} --release --target ${target}${features.length ? ` -- --features ${features.join(',')}` : ''}\n`;
  let stampOk = false;
  try { stampOk = [stampText, wasmPackStamp].includes(fs.readFileSync(stamp, 'utf8')); } catch { /* none */ }
  const upToDate = stampOk && exists(path.join(out, 'package.json')) && mtime(stamp) >= newestInput;
  return { target, outDir, features, out, stamp, stampText, upToDate };
}

/**
 * Compile the crate to wasm for `kind` (what `wasm-pack build --release` runs) and keep the .wasm
 * under target/setup-wasm/<outDir>/ so that the next build may overwrite cargo's output before
 * wasm-bindgen has read this one. Returns what bindWasm needs.
 */
async function compileWasm(kind) {
  const state = wasmBuildState(kind);
  const { features, out } = state;
  const step = `wasm build (${out}${features.length ? `, features ${features.join(',')}` : ''})`;
  if (!exists(path.join(CRATE_DIR, 'Cargo.toml'))) fail(step, `${path.join(CRATE_DIR, 'Cargo.toml')} not found`);
  const since = Date.now();
  const lockBefore = mtime(path.join(CRATE_DIR, 'Cargo.lock'));
  const featureArgs = features.length ? ['--features', features.join(',')] : [];
  say(`cargo build --lib --release --target ${WASM_TARGET}${featureArgs.map((a) => ` ${a}`).join('')} (for ${out})`);
  await runAsync(step, 'cargo', ['build', '--lib', '--release', '--target', WASM_TARGET, ...featureArgs,
    ...(verbose ? [] : ['--quiet'])], { cwd: path.join(ROOT, CRATE_DIR) });
  const targetDir = process.env.CARGO_TARGET_DIR ? path.resolve(CRATE_DIR, process.env.CARGO_TARGET_DIR) : path.join(CRATE_DIR, 'target');
  const stem = crateManifest().name.replace(/-/g, '_');
  const built = path.join(targetDir, WASM_TARGET, 'release', `${stem}.wasm`);
  if (!exists(built)) fail(step, `cargo build wrote no ${built}`);
  const kept = path.join(targetDir, 'setup-wasm', state.outDir, `${stem}.wasm`);
  fs.mkdirSync(path.dirname(kept), { recursive: true });
  fs.copyFileSync(built, kept);
  // The stamp takes the build's start time, so a source edit made during the build triggers a
  // rebuild next time; a Cargo.lock written by this build itself does not.
  const lockAfter = mtime(path.join(CRATE_DIR, 'Cargo.lock'));
  say(`compiled ${kept} (${secs(since)})`);
  return { ...state, step, wasm: kept, stampTime: Math.max(since, lockAfter !== lockBefore ? lockAfter : 0) / 1000 };
}

/** wasm-bindgen on a compiled build, then package.json, .gitignore and the stamp, as wasm-pack does. */
async function bindWasm({ step, target, out, wasm, stamp, stampText, stampTime }) {
  const since = Date.now();
  fs.mkdirSync(out, { recursive: true });
  fs.writeFileSync(path.join(out, '.gitignore'), '*');
  await runAsync(step, 'wasm-bindgen', [wasm, '--out-dir', out, '--typescript', '--target', target]);
  fs.writeFileSync(path.join(out, 'package.json'), packageJson(target, out));
  fs.writeFileSync(stamp, stampText);
  fs.utimesSync(stamp, stampTime, stampTime);
  say(`built ${out} (--target ${target}; wasm-bindgen ${secs(since)})`);
}

// ---- main -----------------------------------------------------------------------------------
// apt and rustup first (the cargo steps need cc and the target); then npm, the wasm tools' install
// and the crate's wasm builds side by side; each build is bound as soon as it and the CLI are ready.
stepSystemPackages();
stepRustTarget();
if (extraBuilds.includes('node-test')) stepRustLintTools();
const npmDone = stepNpm();
const bindgenDone = stepCargoTool('wasm-bindgen-cli', 'wasm-bindgen', wasmBindgenVersion(), ['--no-default-features']);
// wasm-pack only for the tests (`wasm-pack test`, suite b); after wasm-bindgen-cli, not beside it, on 2 cores.
const wasmPackDone = extraBuilds.includes('node-test') ? bindgenDone.then(() => stepCargoTool('wasm-pack', 'wasm-pack', WASM_PACK_VERSION)) : null;
const kinds = ['web', ...(mode === 'all' ? ['node'] : []), ...extraBuilds];
const bound = [];
for (const kind of kinds) {
  const state = wasmBuildState(kind);
  if (state.upToDate) { say(`${state.out} (${state.target}) up to date, skipped`); continue; }
  const compiled = await compileWasm(kind);
  bound.push(bindgenDone.then(() => bindWasm(compiled)));
}
await Promise.all([npmDone, bindgenDone, wasmPackDone, ...bound]);
const modeFlags = [...new Set(args.filter((a) => a === '--test' || a === '--bench'))];
say(`${modeFlags.length ? modeFlags.join(' ') : `--${mode}`} done in ${secs(t0)}`);
