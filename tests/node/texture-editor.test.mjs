// The app's texture brushing API (`TransferOutput::texture_editor`, api.rs): after a transfer of the
// cow preset, the editor's UVs are the exported primitive's TEXCOORD_0 in the same vertex order, a
// logo dab on the chest re-solves to a weighted region that keeps the source's look, the weights
// overlay shows the dab, bad dabs are refused with a message naming the dab, and a stroke of 24
// dabs re-solved after each dab (warm, from the previous UVs) converges every time, without a flip,
// to UVs that keep the figures, in fewer iterations than the whole transfer's cold solve.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { ROOT, solver } from './helpers.mjs';

const PRESET = path.join(ROOT, 'public', 'presets', 'shirt-human-to-cow.job.json');
const CHEST = { garment: 0, center: [0, 4.35216, 1.49376], radius: 0.6, weight: 10 };

function runPreset(job) {
  const folder = path.dirname(PRESET);
  const resolve = (uri) => {
    try {
      return new Uint8Array(fs.readFileSync(path.resolve(folder, uri)));
    } catch {
      return undefined;
    }
  };
  return new (solver().Transferer)().transfer(JSON.stringify(job), 'shirt-human-to-cow.job.json', resolve, undefined, false);
}

/** TEXCOORD_0 of the first primitive of the first mesh of a .glb, as a Float32Array. */
function texcoords(glb) {
  const view = new DataView(glb.buffer, glb.byteOffset, glb.byteLength);
  const jsonLength = view.getUint32(12, true);
  const gltf = JSON.parse(new TextDecoder().decode(glb.subarray(20, 20 + jsonLength)));
  const binStart = 20 + jsonLength + 8;
  const accessor = gltf.accessors[gltf.meshes[0].primitives[0].attributes.TEXCOORD_0];
  const bufferView = gltf.bufferViews[accessor.bufferView];
  const offset = glb.byteOffset + binStart + (bufferView.byteOffset ?? 0) + (accessor.byteOffset ?? 0);
  return new Float32Array(glb.buffer.slice(offset, offset + accessor.count * 8));
}

test('texture editor: UVs in the glb order, a chest dab re-solves, weights overlay, refusals', () => {
  const job = JSON.parse(fs.readFileSync(PRESET, 'utf8'));
  job.texture_weights = [];
  const output = runPreset(job);
  let editor;
  try {
    assert.throws(() => output.texture_editor(3), /garment 3 is not in the job \(1 garments\)/);
    editor = output.texture_editor(0);
    const exported = texcoords(output.glb());
    const uvs = editor.uvs();
    assert.equal(uvs.length, exported.length);
    assert.equal(editor.render_vertex_count() * 2, uvs.length);
    assert.ok(uvs.every((u, k) => u === exported[k]), 'the editor starts from the exported UVs, same order');
    assert.ok(editor.weights().every((w) => w === 1), 'no dab yet: every weight is 1');
  } finally {
    output.free();
  }
  try {
    // the output is freed: the editor owns its copies
    editor.set_dabs(JSON.stringify([CHEST]));
    const weights = editor.weights();
    const brushed = weights.filter((w) => w > 1).length;
    assert.ok(brushed > 10 && brushed < weights.length / 4, `${brushed} brushed render vertices of ${weights.length}`);
    assert.ok(weights.every((w) => w === 1 || w === 11));
    const start = editor.uvs();
    const result = JSON.parse(editor.solve());
    assert.ok(result.converged, JSON.stringify(result));
    assert.ok(result.weighted_triangles > 5);
    assert.equal(result.after.uv_flips, 0);
    const { before, after } = result;
    assert.ok(after.texture_anisotropy_weighted < 0.6 * before.texture_anisotropy_weighted, `weighted anisotropy ${before.texture_anisotropy_weighted} -> ${after.texture_anisotropy_weighted}`);
    assert.ok(after.texture_anisotropy - 1 <= 0.5 * (before.texture_anisotropy - 1));
    assert.ok(result.ms >= 0 && Number.isFinite(result.final_change));
    const solved = editor.uvs();
    assert.ok(solved.every(Number.isFinite));
    assert.ok(solved.some((u, k) => Math.abs(u - start[k]) > 1e-4), 'the dab changed the UVs');

    // a second solve with the same dabs starts where the first ended (warm): it stays there
    const again = JSON.parse(editor.solve());
    assert.ok(again.converged, JSON.stringify(again));
    assert.ok(again.iterations < result.iterations, `warm ${again.iterations} iterations, first ${result.iterations}`);
    const moved = editor.uvs().reduce((m, u, k) => Math.max(m, Math.abs(u - solved[k])), 0);
    assert.ok(moved < 2e-2, `the same dabs moved the UVs by ${moved}`);

    // refusals name the dab; the previous dabs stay
    const far = { ...CHEST, center: [100, 0, 0] };
    assert.throws(() => editor.set_dabs(JSON.stringify([CHEST, far])), /texture weight 1: .*reaches nothing/);
    assert.throws(() => editor.set_dabs(JSON.stringify([{ ...CHEST, radius: -1 }])), /texture weight 0: the radius must be positive/);
    assert.throws(() => editor.set_dabs(JSON.stringify([CHEST, { ...CHEST, weight: NaN }])), /texture weight 1: not a dab/);
    assert.throws(() => editor.set_dabs(JSON.stringify([{ ...CHEST, garment: 2 }])), /texture weight 0: names garment 2, but the job has 1/);
    assert.throws(() => editor.set_dabs('{"garment": 0}'), /set_dabs: not a JSON array/);
    assert.deepEqual(JSON.parse(editor.dabs()), [CHEST]);

    // clearing the dabs: the weights overlay is flat again
    editor.set_dabs('[]');
    assert.ok(editor.weights().every((w) => w === 1));
    assert.equal(JSON.parse(editor.solve()).after.uv_flips, 0);
  } finally {
    editor.free();
  }
});

/** `count` dabs of weight 8 along the shoulders, left to right, on vertices of the source shirt. */
function shoulderStroke(count) {
  const obj = fs.readFileSync(path.join(ROOT, 'public', 'assets', 'garments', 'shirt.obj'), 'utf8');
  const vertices = obj.split('\n').filter((l) => l.startsWith('v ')).map((l) => l.split(/\s+/).slice(1, 4).map(Number));
  const top = Math.max(...vertices.map((v) => v[1]));
  const shoulders = vertices.filter((v) => v[1] > top - 0.4);
  const xs = shoulders.map((v) => v[0]);
  const [lo, hi] = [Math.min(...xs), Math.max(...xs)];
  return Array.from({ length: count }, (_, k) => {
    const x = lo + ((hi - lo) * k) / (count - 1);
    const nearest = shoulders.reduce((a, v) => (Math.abs(v[0] - x) < Math.abs(a[0] - x) ? v : a));
    return { garment: 0, center: nearest, radius: 0.4, weight: 8 };
  });
}

test('texture editor: 24 dabs one after another, every warm re-solve converges without a flip and keeps the figures', () => {
  const job = JSON.parse(fs.readFileSync(PRESET, 'utf8'));
  job.texture_weights = [];
  const dabs = shoulderStroke(24);
  const output = runPreset(job);
  const editor = output.texture_editor(0);
  output.free();
  try {
    let last;
    for (let n = 1; n <= dabs.length; n++) {
      editor.set_dabs(JSON.stringify(dabs.slice(0, n)));
      last = JSON.parse(editor.solve());
      assert.ok(last.converged, `${n} dabs: ${JSON.stringify(last)}`);
      assert.equal(last.after.uv_flips, 0, `${n} dabs`);
      const { before, after } = last;
      assert.ok(after.texture_anisotropy - 1 <= 0.5 * (before.texture_anisotropy - 1), `${n} dabs: anisotropy ${before.texture_anisotropy} -> ${after.texture_anisotropy}`);
      assert.ok(after.texture_scale_spread <= 0.5 * before.texture_scale_spread, `${n} dabs: spread ${before.texture_scale_spread} -> ${after.texture_scale_spread}`);
    }
    // the same dabs in one whole transfer (a cold solve): its report's iterations against the last
    // warm re-solve's, and its figures (the two end at different points of a flat valley of the
    // energy, see texture.rs)
    const whole = runPreset({ ...job, texture_weights: dabs });
    try {
      const report = JSON.parse(whole.report());
      const m = report.metrics[0];
      assert.ok(last.iterations < m.texture_solve.iterations, `warm ${last.iterations} iterations, whole transfer ${m.texture_solve.iterations}`);
      assert.equal(texcoords(whole.glb()).length, editor.uvs().length);
      assert.ok(last.after.texture_anisotropy <= m.texture_after.texture_anisotropy + 0.05, `editor ${last.after.texture_anisotropy}, whole transfer ${m.texture_after.texture_anisotropy}`);
    } finally {
      whole.free();
    }
  } finally {
    editor.free();
  }
});
