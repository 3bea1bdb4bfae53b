// The texture stage through the command line: the cow preset with a logo dab on the chest exports
// new UVs and an embedded texture, and the report carries the texture figures before and after.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import validator from 'gltf-validator';
import { ROOT, cli } from './helpers.mjs';

const PRESET = path.join(ROOT, 'public', 'presets', 'shirt-human-to-cow.job.json');
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'gt-texture-'));

function writeJob(name, job) {
  const file = path.join(path.dirname(PRESET), `.test-${process.pid}-${name}.job.json`);
  fs.writeFileSync(file, JSON.stringify(job));
  return file;
}

function glbJson(bytes) {
  const length = bytes.readUInt32LE(12);
  return JSON.parse(bytes.subarray(20, 20 + length).toString('utf8'));
}

test('a logo dab on the chest: new UVs and the logo in the .glb, texture figures in the report', async () => {
  const job = JSON.parse(fs.readFileSync(PRESET, 'utf8'));
  job.garments[0].texture = 'logo';
  job.texture_weights = [{ garment: 0, center: [0, 4.35216, 1.49376], radius: 0.6, weight: 10 }];
  const file = writeJob('logo', job);
  try {
    const out = path.join(work, 'logo.glb');
    const report = path.join(work, 'logo.json');
    const run = cli('transfer', file, '--out', out, '--report', report);
    assert.equal(run.status, 0, run.stderr);
    assert.match(run.stderr, /texture/);
    const bytes = fs.readFileSync(out);
    const result = await validator.validateBytes(new Uint8Array(bytes));
    assert.equal(result.issues.numErrors, 0, JSON.stringify(result.issues.messages.slice(0, 5)));
    const gltf = glbJson(bytes);
    assert.equal(gltf.images.length, 1);
    assert.equal(gltf.images[0].mimeType, 'image/png');
    assert.ok(gltf.meshes[0].primitives[0].attributes.TEXCOORD_0 !== undefined);
    const r = JSON.parse(fs.readFileSync(report, 'utf8'));
    const m = r.metrics[0];
    assert.ok(r.timings_ms.texture > 0);
    assert.equal(m.uv_flips, 0);
    assert.ok(m.texture_after.texture_anisotropy - 1 <= 0.5 * (m.texture_before.texture_anisotropy - 1));
    // issue 5 asks for the spread halved; measured 13 Dec (session 4): 0.35 -> 0.12
    assert.ok(m.texture_after.texture_scale_spread <= 0.5 * m.texture_before.texture_scale_spread,
      `scale spread ${m.texture_before.texture_scale_spread} -> ${m.texture_after.texture_scale_spread}`);
    assert.ok(m.texture_anisotropy_weighted < m.texture_before.texture_anisotropy_weighted);
  } finally {
    fs.rmSync(file, { force: true });
  }
});

test('a dab far from the garment and an unknown texture are refused with one line', () => {
  const job = JSON.parse(fs.readFileSync(PRESET, 'utf8'));
  job.texture_weights = [{ garment: 0, center: [100, 0, 0], radius: 0.5, weight: 10 }];
  let file = writeJob('far', job);
  try {
    const run = cli('transfer', file, '--out', path.join(work, 'far.glb'));
    assert.equal(run.status, 1);
    assert.match(run.stderr, /texture weight 0: .*reaches nothing/);
  } finally {
    fs.rmSync(file, { force: true });
  }
  const bad = JSON.parse(fs.readFileSync(PRESET, 'utf8'));
  bad.garments[0].texture = 'plaid-missing.png';
  file = writeJob('plaid', bad);
  try {
    const run = cli('transfer', file, '--out', path.join(work, 'plaid.glb'));
    assert.equal(run.status, 1);
    assert.match(run.stderr, /neither a built-in/);
    assert.ok(!fs.existsSync(path.join(work, 'plaid.glb')));
  } finally {
    fs.rmSync(file, { force: true });
  }
});
