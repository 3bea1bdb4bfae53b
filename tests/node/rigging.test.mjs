// Rigging (issue 9): the shirt moved onto the skinned Fox comes out bound to the fox's skeleton, with
// the fox's three clips; the Khronos validator accepts it and the report says how it follows.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import validator from 'gltf-validator';
import { ROOT, cli } from './helpers.mjs';

const PRESET = path.join(ROOT, 'public', 'presets', 'shirt-human-to-fox.job.json');
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'gt-rigging-'));

const jsonOf = (bytes) => JSON.parse(Buffer.from(bytes.subarray(20, 20 + Buffer.from(bytes).readUInt32LE(12))).toString());

/** Every float of a VEC4 float accessor of `glb`, per vertex. */
function vec4s(glb, json, accessor) {
  const a = json.accessors[accessor];
  const view = json.bufferViews[a.bufferView];
  const binStart = 20 + Buffer.from(glb).readUInt32LE(12) + 8;
  const data = new Float32Array(glb.buffer.slice(glb.byteOffset + binStart + view.byteOffset + (a.byteOffset ?? 0), glb.byteOffset + binStart + view.byteOffset + (a.byteOffset ?? 0) + a.count * 16));
  return Array.from({ length: a.count }, (_, i) => data.slice(4 * i, 4 * i + 4));
}

test('the shirt on the fox: a rigged .glb with the fox and its clips, valid, weights normalised', async () => {
  const out = path.join(work, 'shirt-on-fox.glb');
  const report = path.join(work, 'report.json');
  const run = cli('transfer', PRESET, '--out', out, '--report', report, '--with-body');
  assert.equal(run.status, 0, run.stderr);
  assert.match(run.stderr, /rigging/, 'the rigging stage reports its progress');
  const glb = new Uint8Array(fs.readFileSync(out));
  const result = await validator.validateBytes(glb);
  assert.equal(result.issues.numErrors, 0, JSON.stringify(result.issues.messages.slice(0, 5)));
  const json = jsonOf(glb);
  assert.deepEqual(json.nodes.slice(0, 2).map((n) => [n.name, n.skin]), [['shirt', 0], ['target_body', 0]]);
  assert.equal(json.skins.length, 1);
  assert.equal(json.skins[0].joints.length, 24);
  assert.deepEqual(json.animations.map((a) => a.name), ['Survey', 'Walk', 'Run']);
  for (const mesh of json.meshes) {
    const attributes = mesh.primitives[0].attributes;
    assert.ok('JOINTS_0' in attributes && 'WEIGHTS_0' in attributes, mesh.name);
    for (const w of vec4s(glb, json, attributes.WEIGHTS_0)) {
      assert.ok(w.every((x) => Number.isFinite(x) && x >= 0), `weights ${w}`);
      assert.ok(Math.abs(w.reduce((a, b) => a + b, 0) - 1) < 1e-5, `weights ${w} sum to ${w.reduce((a, b) => a + b, 0)}`);
    }
  }
  const r = JSON.parse(fs.readFileSync(report, 'utf8'));
  assert.equal(r.rigging.joints, 24);
  assert.equal(r.rigging.garments[0].garment, 'shirt');
  assert.ok(r.rigging.garments[0].max_influences <= 4);
  assert.deepEqual(r.rigging.clips.map((c) => c.name), ['Survey', 'Walk', 'Run']);
  // The issue's figures at the report's sampled frames of every clip, on the skinned meshes: at most 2%
  // of the shirt inside the posed fox, no vertex farther than 1.5x the rest pose's farthest.
  assert.ok(r.rigging.rest.penetration_rate[0] <= 0.02, `rest: ${r.rigging.rest.penetration_rate}`);
  for (const clip of r.rigging.clips) {
    assert.ok(clip.frames_sampled >= 9, `${clip.name}: ${clip.frames_sampled} frames`);
    assert.ok(clip.worst_penetration_rate[0] <= 0.02, `${clip.name}: penetration ${clip.worst_penetration_rate}`);
    assert.ok(clip.worst_max_distance[0] <= 1.5 * r.rigging.rest.max_distance[0], `${clip.name}: ${clip.worst_max_distance}`);
  }
  // The warnings the validator has about the rigged file (errors fail above) are none.
  assert.equal(result.issues.numWarnings, 0, JSON.stringify(result.issues.messages.slice(0, 5)));
});

test('without --with-body the shirt is still bound to the skeleton (nodes after it), and a static target is not rigged', async () => {
  const out = path.join(work, 'shirt-only.glb');
  const run = cli('transfer', PRESET, '--out', out);
  assert.equal(run.status, 0, run.stderr);
  const glb = new Uint8Array(fs.readFileSync(out));
  const result = await validator.validateBytes(glb);
  assert.equal(result.issues.numErrors, 0, JSON.stringify(result.issues.messages.slice(0, 5)));
  const json = jsonOf(glb);
  assert.equal(json.meshes.length, 1);
  assert.equal(json.nodes[0].skin, 0);
  assert.ok(!json.nodes.slice(1).some((n) => 'mesh' in n), 'no body mesh');

  const cow = path.join(work, 'cow.glb');
  const report = path.join(work, 'cow.report.json');
  const cowRun = cli('transfer', path.join(ROOT, 'public', 'presets', 'shirt-human-to-cow.job.json'), '--out', cow, '--report', report);
  assert.equal(cowRun.status, 0, cowRun.stderr);
  assert.equal(jsonOf(new Uint8Array(fs.readFileSync(cow))).skins, undefined);
  assert.equal(JSON.parse(fs.readFileSync(report, 'utf8')).rigging, null);
});
