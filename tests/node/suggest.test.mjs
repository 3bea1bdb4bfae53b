// `garment-transfer suggest` (issue 17): a preset with its marker and loop targets removed gets them
// suggested; the completed job transfers, and `transfer` on the stripped job suggests them itself.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { cli, readBytes, ROOT, solver } from './helpers.mjs';

/** The cow preset with every target removed, its mesh paths made absolute, in a fresh folder. */
function strippedCowJob() {
  const presets = path.join(ROOT, 'public/presets');
  const job = JSON.parse(fs.readFileSync(path.join(presets, 'shirt-human-to-cow.job.json'), 'utf8'));
  for (const ref of [job.source_body, job.target_body, ...job.garments]) ref.uri = path.resolve(presets, ref.uri);
  for (const m of job.markers) delete m.target;
  for (const l of job.loops) delete l.target;
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'gt-suggest-'));
  const file = path.join(dir, 'stripped.job.json');
  fs.writeFileSync(file, JSON.stringify(job));
  return { dir, file, job };
}

test('suggest completes a job with no targets, and the completed job transfers', () => {
  const { dir, file, job } = strippedCowJob();
  const out = path.join(dir, 'sub', 'complete.job.json');
  fs.mkdirSync(path.dirname(out));
  const suggested = cli('suggest', file, '--out', out, '--report', path.join(dir, 'suggested.json'));
  assert.equal(suggested.status, 0, suggested.stderr);
  assert.match(suggested.stderr, /28 marker\(s\) and 4 loop\(s\) had no target/);
  const complete = JSON.parse(fs.readFileSync(out, 'utf8'));
  assert.equal(complete.markers.length, job.markers.length);
  for (const m of complete.markers) assert.equal(m.target.length, 3, `marker '${m.name}' has a target`);
  for (const l of complete.loops) assert.equal(l.target.length, l.source.length, `loop '${l.name}' has its points`);
  const report = JSON.parse(fs.readFileSync(path.join(dir, 'suggested.json'), 'utf8'));
  assert.equal(report.body_plan, 'quadruped');
  for (const m of report.markers_suggested) assert.ok(m.confidence >= 0 && m.confidence <= 1, m.name);
  const run = cli('transfer', out, '--out', path.join(dir, 'out.glb'), '--report', path.join(dir, 'report.json'));
  assert.equal(run.status, 0, run.stderr);
});

test('transfer on a job with missing targets suggests them, says so, and lists them in the report', () => {
  const { dir, file } = strippedCowJob();
  const run = cli('transfer', file, '--out', path.join(dir, 'out.glb'), '--report', path.join(dir, 'report.json'));
  assert.equal(run.status, 0, run.stderr);
  assert.match(run.stderr, /suggest: 28 marker\(s\) and 4 loop\(s\)/);
  const report = JSON.parse(fs.readFileSync(path.join(dir, 'report.json'), 'utf8'));
  assert.equal(report.markers_suggested.length, 28);
  assert.equal(report.loops_suggested.length, 4);
});

test('suggest refuses a job without --out and names the verb', () => {
  const { file } = strippedCowJob();
  const run = cli('suggest', file);
  assert.equal(run.status, 2);
  assert.match(run.stderr, /suggest: --out COMPLETE\.job\.json is required/);
});

test("body_frames gives both bodies' symmetry planes (the app's mirror), and names a body without one", () => {
  const { body_frames } = solver();
  const presets = path.join(ROOT, 'public/presets');
  const job = JSON.parse(fs.readFileSync(path.join(presets, 'shirt-human-to-cow.job.json'), 'utf8'));
  const read = (uri) => readBytes(path.resolve(presets, uri));
  const frames = JSON.parse(body_frames(JSON.stringify(job), 'cow.job.json', read));
  for (const side of ['source', 'target']) {
    const frame = frames[side];
    assert.ok(!frame.error, `${side}: ${frame.error}`);
    for (const axis of ['left', 'up', 'forward']) assert.ok(Math.abs(Math.hypot(...frame[axis]) - 1) < 1e-9, `${side} ${axis} is not a unit vector`);
    assert.ok(Math.abs(frame.left.reduce((s, x, k) => s + x * frame.up[k], 0)) < 1e-9, `${side}: left and up are not orthogonal`);
    assert.ok(frame.origin.every(Number.isFinite) && frame.symmetry_error >= 0 && frame.symmetry_error < 0.05, `${side}: ${JSON.stringify(frame)}`);
  }
  // the demo human stands along +y, its left along x: the plane's normal is the x axis
  assert.ok(Math.abs(frames.source.left[0]) > 0.99, `the human's plane normal is ${frames.source.left}`);
  assert.equal(frames.source.plan, 'biped');
  assert.equal(frames.target.plan, 'quadruped');
  // a target in two equal pieces has no frame: said by name, the source's plane still comes
  const pieces = 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 3 0 0\nv 4 0 0\nv 3 1 0\nv 3 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\nf 5 7 6\nf 5 6 8\nf 5 8 7\nf 6 7 8\n';
  const split = JSON.parse(body_frames(JSON.stringify({ ...job, target_body: { uri: 'pieces.obj' } }), 'split.job.json', (uri) => (uri === 'pieces.obj' ? new TextEncoder().encode(pieces) : read(uri))));
  assert.match(split.target.error, /target body is in 2 pieces/);
  assert.ok(!split.source.error);
});
