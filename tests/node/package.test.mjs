// Issue 20: `npm pack` gives a package with the built wasm and nothing a user does not need, and it
// works installed into an empty prefix, offline, with no Rust on the PATH: --version, inspect,
// transfer of a preset and batch, from the installed binary.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { ROOT, asset } from './helpers.mjs';

const pkg = JSON.parse(fs.readFileSync(path.join(ROOT, 'package.json'), 'utf8'));
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'gt-package-'));
// the cow preset: the fastest whole preset here (5.1 s on 2 shared cores; the fox 10 s with its rigging)
const PRESET = path.join(ROOT, 'public', 'presets', 'shirt-human-to-cow.job.json');
// node and the system's tools, nothing from ~/.cargo: the installed package must not need Rust
const PATH = [path.dirname(process.execPath), '/usr/bin', '/bin'].join(path.delimiter);

function run(command, args, options = {}) {
  const result = spawnSync(command, args, { encoding: 'utf8', timeout: 5 * 60 * 1000, ...options });
  return { status: result.status, stdout: result.stdout ?? '', stderr: `${result.stderr ?? ''}${result.error ? `\n${result.error.message}` : ''}` };
}

/** The .glb's JSON chunk (a whole file: its header's length is the file's). */
function glbJson(file) {
  const bytes = fs.readFileSync(file);
  assert.equal(bytes.toString('latin1', 0, 4), 'glTF', `${file}: glTF magic`);
  assert.equal(bytes.readUInt32LE(8), bytes.length, `${file}: the header's length is the file's`);
  return JSON.parse(bytes.toString('utf8', 20, 20 + bytes.readUInt32LE(12)));
}

test('the package: packed with both wasm builds, installed offline into an empty prefix, runs there', () => {
  for (const build of ['pkg-node', 'pkg']) {
    assert.ok(fs.existsSync(path.join(ROOT, 'solver-wasm', build, 'garment_solver_bg.wasm')), `solver-wasm/${build} is built (node scripts/setup.mjs --all)`);
  }
  // an offline install can fetch nothing: every runtime dependency would have to be bundled
  const unbundled = Object.keys(pkg.dependencies ?? {}).filter((d) => !(pkg.bundleDependencies ?? pkg.bundledDependencies ?? []).includes(d));
  assert.deepEqual(unbundled, [], 'no runtime dependency outside the package');

  const npm = process.platform === 'win32' ? 'npm.cmd' : 'npm';
  const packed = run(npm, ['pack', '--json', '--pack-destination', work], { cwd: ROOT });
  assert.equal(packed.status, 0, packed.stderr);
  const [info] = JSON.parse(packed.stdout.slice(packed.stdout.indexOf('[')));
  const files = info.files.map((f) => f.path);
  for (const needed of ['bin/garment-transfer.mjs', 'bin/batch.mjs', 'package.json', 'solver-wasm/pkg-node/garment_solver.js', 'solver-wasm/pkg-node/garment_solver_bg.wasm', 'solver-wasm/pkg/garment_solver.js', 'solver-wasm/pkg/garment_solver_bg.wasm']) {
    assert.ok(files.includes(needed), `${needed} is in the package (${files.join(', ')})`);
  }
  const extra = files.filter((f) => /^(tests|docs|web|scripts|public|blender)\/|^solver-wasm\/(src|tests|examples|target)\/|\.setup-stamp$/.test(f));
  assert.deepEqual(extra, [], 'no tests, docs, sources or build stamps');
  console.log(`package: ${info.filename}, ${(info.size / 1e6).toFixed(2)} MB packed, ${(info.unpackedSize / 1e6).toFixed(2)} MB unpacked, ${info.entryCount} files`);

  const prefix = path.join(work, 'prefix');
  fs.mkdirSync(prefix);
  const installed = run(npm, ['install', '--prefix', prefix, path.join(work, info.filename), '--offline', '--no-audit', '--no-fund'], { cwd: work });
  assert.equal(installed.status, 0, installed.stderr);
  const bin = path.join(prefix, 'node_modules', '.bin', 'garment-transfer');
  const cli = (...args) => run(bin, args, { cwd: work, env: { ...process.env, PATH } });

  const version = cli('--version');
  assert.equal(version.status, 0, version.stderr);
  assert.equal(version.stdout.trim(), pkg.version);

  const inspect = cli('inspect', asset('garments/shirt.obj'), '--json');
  assert.equal(inspect.status, 0, inspect.stderr);
  assert.equal(JSON.parse(inspect.stdout).boundary_loops, 4);

  const out = path.join(work, 'shirt-on-cow.glb');
  const report = path.join(work, 'shirt-on-cow.report.json');
  const transfer = cli('transfer', PRESET, '--out', out, '--report', report);
  assert.equal(transfer.status, 0, transfer.stderr);
  assert.deepEqual(glbJson(out).meshes.map((m) => m.name), ['shirt']);
  assert.ok(JSON.parse(fs.readFileSync(report, 'utf8')).metrics.length === 1, 'the report parses, one garment');

  const batch = cli('batch', PRESET, '--out-dir', path.join(work, 'batch'), '--summary', '-');
  assert.equal(batch.status, 0, batch.stderr);
  const summary = JSON.parse(batch.stdout);
  assert.equal(summary.totals.ok, 1);
  glbJson(summary.jobs[0].out);
});
