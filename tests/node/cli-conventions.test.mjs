// Issue 20's command line conventions: --version, --help on every verb, '-' for standard output
// where one file is written, progress on standard error so standard output stays clean.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { ROOT, asset, cli } from './helpers.mjs';

const work = fs.mkdtempSync(path.join(os.tmpdir(), 'gt-conventions-'));
const BIN = path.join(ROOT, 'bin', 'garment-transfer.mjs');

/** Standard output as bytes (a .glb is not text). */
const cliBytes = (...args) => spawnSync(process.execPath, [BIN, ...args], { timeout: 5 * 60 * 1000 });

// a quick job: the cow preset's markers and loops on MakeHuman's 730-triangle proxy, onto itself
const preset = JSON.parse(fs.readFileSync(path.join(ROOT, 'public', 'presets', 'shirt-human-to-cow.job.json'), 'utf8'));
const JOB = path.join(work, 'proxy.job.json');
fs.writeFileSync(JOB, JSON.stringify({
  version: 1,
  source_body: { uri: asset('human/makehuman_proxy741.obj') },
  garments: [{ uri: asset('garments/shirt.obj') }],
  target_body: { uri: asset('human/makehuman_proxy741.obj') },
  markers: preset.markers.map((m) => ({ source: m.source, target: m.source })),
  loops: preset.loops.map((l) => ({ name: l.name, source: l.source, target: l.source })),
}));

test('--version prints the package.json version', () => {
  const run = cli('--version');
  assert.equal(run.status, 0, run.stderr);
  assert.equal(run.stdout, `${JSON.parse(fs.readFileSync(path.join(ROOT, 'package.json'), 'utf8')).version}\n`);
});

test('--help on every verb, and help VERB: its usage on standard output, exit 0', () => {
  for (const verb of ['inspect', 'transfer', 'batch', 'pattern']) {
    for (const args of [[verb, '--help'], [verb, '-h'], ['help', verb]]) {
      const run = cli(...args);
      assert.equal(run.status, 0, `${args.join(' ')}: ${run.stderr}`);
      assert.match(run.stdout, new RegExp(`^usage: garment-transfer ${verb} `), args.join(' '));
    }
  }
  assert.match(cli('batch', '--help').stdout, /<stem>-<8 hex digits of the SHA-256/, 'batch --help says how outputs are named');
  const unknown = cli('help', 'sew');
  assert.equal(unknown.status, 2);
  assert.match(unknown.stderr, /no command 'sew'/);
});

test("transfer --out - writes the .glb to standard output; --report - the report; progress stays on standard error", () => {
  const glb = cliBytes('transfer', JOB, '--out', '-', '--report', path.join(work, 'r.json'));
  assert.equal(glb.status, 0, String(glb.stderr));
  assert.equal(glb.stdout.toString('latin1', 0, 4), 'glTF');
  assert.equal(glb.stdout.readUInt32LE(8), glb.stdout.length, 'the whole .glb and nothing else');
  assert.match(String(glb.stderr), /correspondence/);

  const report = cli('transfer', JOB, '--out', path.join(work, 'out.glb'), '--report', '-');
  assert.equal(report.status, 0, report.stderr);
  assert.ok(JSON.parse(report.stdout).correspondence, 'standard output is the report alone');
  assert.ok(fs.statSync(path.join(work, 'out.glb')).size > 1000);

  const both = cli('transfer', JOB, '--out', '-', '--report', '-');
  assert.equal(both.status, 2);
  assert.match(both.stderr, /only one output may be '-'.*--out and --report/);
});

test('inspect and pattern: the same conventions', () => {
  const inspect = cli('inspect', asset('garments/shirt.obj'), '--json');
  assert.equal(JSON.parse(inspect.stdout).boundary_loops, 4);
  const svg = cli('pattern', path.join(work, 'out.glb'), '--svg', '-', '--units', '0.1');
  assert.equal(svg.status, 0, svg.stderr);
  assert.match(svg.stdout, /^<\?xml|^<svg/);
  assert.match(svg.stdout.trimEnd(), /<\/svg>$/);
});
