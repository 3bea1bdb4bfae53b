// The wasm Session: load, render buffers, picks, and GLB export checked by the Khronos validator.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import validator from 'gltf-validator';
import { asset, readBytes, solver } from './helpers.mjs';

const { Session } = solver();

async function validate(glb) {
  const report = await validator.validateBytes(glb, { maxIssues: 50 });
  const errors = report.issues.messages.filter((m) => m.severity === 0);
  return { report, errors };
}

for (const file of ['garments/shirt.obj', 'quadrupeds/fox/Fox.glb', 'human/makehuman_base.obj']) {
  test(`export of ${file} passes the Khronos validator with zero errors and loads back`, async () => {
    const session = new Session();
    const id = session.load_mesh(file.split('/').pop(), readBytes(asset(file)));
    const glb = session.export_glb(new Uint32Array([id]));
    const { report, errors } = await validate(glb);
    assert.deepEqual(errors, [], JSON.stringify(errors, null, 1));
    assert.equal(report.issues.numErrors, 0);
    const back = session.load_mesh('back.glb', glb);
    assert.deepEqual(session.render_indices(back), session.render_indices(id));
    assert.deepEqual(session.render_uvs(back), session.render_uvs(id));
    assert.deepEqual(session.render_positions(back), session.render_positions(id));
    assert.deepEqual(JSON.parse(session.inspect(back)).vertices, JSON.parse(session.inspect(id)).vertices);
  });
}

test('several meshes export as one node each, in order, textured where they have a texture', async () => {
  const session = new Session();
  const shirt = session.load_mesh('shirt.obj', readBytes(asset('garments/shirt.obj')));
  const fox = session.load_mesh('Fox.glb', readBytes(asset('quadrupeds/fox/Fox.glb')));
  const glb = session.export_glb(new Uint32Array([shirt, fox]));
  const { report, errors } = await validate(glb);
  assert.deepEqual(errors, []);
  assert.equal(report.info.meshCount ?? 2, 2);
  const jsonLength = new DataView(glb.buffer, glb.byteOffset).getUint32(12, true);
  const json = JSON.parse(new TextDecoder().decode(glb.subarray(20, 20 + jsonLength)));
  assert.deepEqual(json.nodes.map((n) => n.name), ['shirt', 'Fox']);
  assert.equal(json.images.length, 1, 'the fox keeps its texture; the shirt has none');
  assert.equal(json.images[0].mimeType, 'image/png');
});

test('render buffers map one-to-one onto solver vertices and picks are surface points', () => {
  const session = new Session();
  const id = session.load_mesh('spot.obj', readBytes(asset('quadrupeds/spot/spot.obj')));
  const info = JSON.parse(session.inspect(id));
  const positions = session.render_positions(id);
  const toVertex = session.render_vertex_to_vertex(id);
  const indices = session.render_indices(id);
  assert.equal(indices.length, info.triangles * 3);
  assert.equal(positions.length, toVertex.length * 3);
  assert.equal(new Set(toVertex).size, info.vertices, 'every solver vertex has a render vertex');
  // A pick on a render vertex's position lands on that solver vertex.
  const r = 1234;
  const hit = JSON.parse(session.closest_point(id, positions[3 * r], positions[3 * r + 1], positions[3 * r + 2]));
  assert.equal(hit.vertex, toVertex[r]);
  assert.ok(hit.distance < 1e-6);
  assert.equal(hit.barycentric.length, 3);
  assert.ok(Math.abs(hit.barycentric.reduce((a, b) => a + b, 0) - 1) < 1e-9);
  assert.throws(() => session.closest_point(id, NaN, 0, 0), /not finite/);
  assert.throws(() => session.inspect(99), /no mesh with id 99/);
  assert.throws(() => session.load_mesh('x.obj', new TextEncoder().encode('f 1 2 3\n')), /x\.obj, line 1/);
});
