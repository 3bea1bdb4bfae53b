// `garment-transfer transfer` on the shipped human-to-cow preset, and its refusals of bad input.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import validator from 'gltf-validator';
import { ROOT, cli } from './helpers.mjs';

const PRESET = path.join(ROOT, 'public', 'presets', 'shirt-human-to-cow.job.json');
const preset = JSON.parse(fs.readFileSync(PRESET, 'utf8'));
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'gt-transfer-'));

/** A job written next to the preset so its relative URIs still resolve. */
function writeJob(name, job) {
  const file = path.join(path.dirname(PRESET), `.test-${process.pid}-${name}.job.json`);
  fs.writeFileSync(file, typeof job === 'string' ? job : JSON.stringify(job));
  return file;
}

function allFinite(value) {
  if (typeof value === 'number') return Number.isFinite(value);
  if (Array.isArray(value)) return value.every(allFinite);
  if (value && typeof value === 'object') return Object.values(value).every(allFinite);
  return true;
}

test('the shirt moves onto the cow: a valid .glb, a complete finite report, nothing inside the cow', async () => {
  const out = path.join(work, 'shirt-on-cow.glb');
  const report = path.join(work, 'report.json');
  const body = path.join(work, 'body.glb');
  const run = cli('transfer', PRESET, '--out', out, '--report', report, '--deformed-body', body, '--with-body');
  assert.equal(run.status, 0, run.stderr);
  assert.match(run.stderr, /correspondence/, 'progress goes to standard error');
  for (const file of [out, body]) {
    const result = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)));
    assert.equal(result.issues.numErrors, 0, JSON.stringify(result.issues.messages.slice(0, 5)));
  }
  const r = JSON.parse(fs.readFileSync(report, 'utf8'));
  assert.ok(allFinite(r), 'every figure is finite');
  for (const key of ['timings_ms', 'solver', 'loops', 'scale', 'correspondence', 'metrics']) assert.ok(key in r, key);
  // SPEC section 4: reading the job and its meshes is timed too (it was always 0), and the total holds it
  assert.ok(r.timings_ms.load > 0, `timings_ms.load is ${r.timings_ms.load}`);
  const stages = ['load', 'scale', 'correspondence', 'shape_transfer', 'fitting', 'texture'].reduce((sum, k) => sum + r.timings_ms[k], 0);
  assert.ok(r.timings_ms.total - stages >= -1e-6, `the total ${r.timings_ms.total} holds its stages ${stages}`);
  assert.equal(r.loops.length, preset.loops.length);
  for (const l of r.loops) assert.ok(l.ratio > 0 && l.source_length > 0 && l.target_length > 0);
  assert.ok(r.scale.min >= Math.min(...r.loops.map((l) => l.ratio)) * 0.98);
  assert.ok(r.scale.max <= Math.max(...r.loops.map((l) => l.ratio)) * 1.02);
  const m = r.metrics[0];
  assert.equal(m.garment, 'shirt');
  assert.ok(m.penetration_rate <= 0.005, `penetration_rate ${m.penetration_rate}`);
  assert.ok(m.max_penetration <= 0.002, `max_penetration ${m.max_penetration}`);
  assert.equal(m.hem_planarity.length, 4, 'four openings');
  assert.ok(r.correspondence.marker_residual_max < 1e-6);
  assert.ok(r.correspondence.distance_mean < 0.02, `distance_mean ${r.correspondence.distance_mean}`);
  // One node per garment named after its file, then the body.
  const glb = fs.readFileSync(out);
  const json = JSON.parse(glb.subarray(20, 20 + glb.readUInt32LE(12)).toString());
  assert.deepEqual(json.nodes.map((n) => n.name), ['shirt', 'target_body']);
});

test('bad jobs get one clear line, exit 1, and nothing at --out', () => {
  const cases = [
    ['unknown key', { ...preset, colour: 'red' }, /unknown field `colour`/],
    ['too few markers', { ...preset, markers: preset.markers.slice(0, 2) }, /at least 3 marker pairs, got 2/],
    ['marker off its mesh', { ...preset, markers: [{ source: [0, 100, 0], target: preset.markers[0].target }, ...preset.markers.slice(1)] }, /marker 0: the source point .* off its surface/],
    ['missing file', { ...preset, target_body: { uri: 'nowhere/horse.obj' } }, /target body file 'nowhere\/horse\.obj' is missing/],
    ['two markers on one vertex', { ...preset, markers: [preset.markers[0], preset.markers[0], ...preset.markers.slice(2)] }, /markers 0 and 1 snap to the same source vertex/],
    ['not JSON', '{ "version": 1,', /not valid JSON/],
  ];
  for (const [name, job, pattern] of cases) {
    const file = writeJob(name.replaceAll(' ', '-'), job);
    const out = path.join(work, `${name}.glb`);
    try {
      const run = cli('transfer', file, '--out', out);
      assert.equal(run.status, 1, `${name}: ${run.stderr}`);
      assert.match(run.stderr, pattern, name);
      assert.equal(run.stderr.trim().split('\n').filter((l) => !l.startsWith('[')).length, 1, `${name}: one line`);
      assert.equal(fs.existsSync(out), false, `${name}: nothing written`);
    } finally {
      fs.rmSync(file, { force: true });
    }
  }
  const missing = cli('transfer', path.join(work, 'no-such.job.json'), '--out', path.join(work, 'x.glb'));
  assert.equal(missing.status, 1);
  assert.match(missing.stderr, /no-such\.job\.json: cannot read the job file \(no such file\)/);
  assert.equal(cli('transfer', PRESET).status, 2, '--out is required');
});

test('a garment far from the source body is refused, saying how far', () => {
  const far = path.join(work, 'far-shirt.obj');
  const text = fs.readFileSync(path.join(ROOT, 'public', 'assets', 'garments', 'shirt.obj'), 'utf8');
  fs.writeFileSync(far, text.replace(/^v (\S+) (\S+) (\S+)$/gm, (_, x, y, z) => `v ${Number(x) + 30} ${y} ${z}`));
  const file = writeJob('far', { ...preset, garments: [{ uri: far }] });
  try {
    const out = path.join(work, 'far.glb');
    const run = cli('transfer', file, '--out', out);
    assert.equal(run.status, 1, run.stderr);
    assert.match(run.stderr, /far-shirt: the garment does not sit on the source body: a vertex is [\d.]+ from it \(\d+% of the body's size/);
    assert.equal(fs.existsSync(out), false);
  } finally {
    fs.rmSync(file, { force: true });
  }
});
