// `garment-transfer inspect` on the shipped meshes and on bad files.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { asset, cli } from './helpers.mjs';

function inspectJson(file) {
  const { status, stdout, stderr } = cli('inspect', file, '--json');
  assert.equal(status, 0, stderr);
  return JSON.parse(stdout);
}

test('makehuman_base: 13,380 vertices, 26,756 triangles, 1 component, closed', () => {
  const f = inspectJson(asset('human/makehuman_base.obj'));
  assert.deepEqual([f.vertices, f.triangles, f.components, f.boundary_loops, f.closed], [13380, 26756, 1, 0, true]);
  const text = cli('inspect', asset('human/makehuman_base.obj')).stdout;
  assert.match(text, /vertices \(welded\)\s+13,380/);
  assert.match(text, /closed\s+yes/);
});

test('shirt: 4 boundary loops (neck, sleeves, hem)', () => {
  const f = inspectJson(asset('garments/shirt.obj'));
  assert.equal(f.boundary_loops, 4);
  assert.equal(f.closed, false);
  assert.equal(f.has_uvs, true);
});

test('Fox: 290 welded vertices, 576 triangles, closed, textured', () => {
  const f = inspectJson(asset('quadrupeds/fox/Fox.glb'));
  assert.deepEqual([f.vertices, f.triangles, f.closed, f.has_texture], [290, 576, true, true]);
});

test('a .gltf finds its external buffer next to it, and names it when missing', () => {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'gt-gltf-'));
  const positions = new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0]);
  const indices = new Uint8Array([0, 1, 2, 0]); // 8-bit indices, padded to 4 bytes
  const bin = Buffer.concat([Buffer.from(positions.buffer), Buffer.from(indices.buffer)]);
  const gltf = {
    asset: { version: '2.0' },
    buffers: [{ uri: 'tri%20angle.bin', byteLength: bin.length }],
    bufferViews: [{ buffer: 0, byteLength: 36 }, { buffer: 0, byteOffset: 36, byteLength: 3 }],
    accessors: [
      { bufferView: 0, componentType: 5126, count: 3, type: 'VEC3', min: [0, 0, 0], max: [1, 1, 0] },
      { bufferView: 1, componentType: 5121, count: 3, type: 'SCALAR' },
    ],
    meshes: [{ primitives: [{ attributes: { POSITION: 0 }, indices: 1 }] }],
    nodes: [{ mesh: 0, scale: [2, 2, 2] }],
    scenes: [{ nodes: [0] }],
    scene: 0,
  };
  fs.writeFileSync(path.join(dir, 'triangle.gltf'), JSON.stringify(gltf));
  const missing = cli('inspect', path.join(dir, 'triangle.gltf'));
  assert.equal(missing.status, 1);
  assert.match(missing.stderr, /tri angle\.bin/);
  assert.equal(missing.stderr.trim().split('\n').length, 1, 'one line');
  fs.writeFileSync(path.join(dir, 'tri angle.bin'), bin);
  const f = inspectJson(path.join(dir, 'triangle.gltf'));
  assert.deepEqual([f.vertices, f.triangles, f.boundary_loops], [3, 1, 1]);
  assert.deepEqual(f.bbox_max, [2, 2, 0], 'the node scale is applied');
});

test('bad input: one clear line naming the file, exit 1', () => {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'gt-bad-'));
  const cases = [
    ['missing.obj', null, /missing\.obj: cannot read the file \(no such file\)/],
    ['notes.obj', 'shopping list: milk, eggs\n', /notes\.obj: no faces found/],
    ['broken.glb', 'glTF\u0002\u0000\u0000\u0000garbage', /broken\.glb: .*(corrupt|truncated)/],
    ['bad.gltf', '{"asset": {"version": "2.0"}, "meshes": [', /bad\.gltf: the glTF JSON is invalid/],
    ['range.obj', 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n', /range\.obj, line 4: .*vertex 4/],
  ];
  for (const [name, content, pattern] of cases) {
    const file = path.join(dir, name);
    if (content !== null) fs.writeFileSync(file, content);
    const { status, stderr } = cli('inspect', file);
    assert.equal(status, 1, `${name}: ${stderr}`);
    assert.match(stderr, pattern);
    assert.equal(stderr.trim().split('\n').length, 1, `${name}: one line`);
  }
  assert.equal(cli('frobnicate').status, 2);
});
