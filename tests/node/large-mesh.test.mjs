// Large meshes (issue 7): the Loop subdivision the 1M-triangle benchmark makes its target with
// (scripts/large-mesh.mjs), and the wasm heap counters it reports memory with (`memory_stats`).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import { asset, readBytes, solver } from './helpers.mjs';
import { loopSubdivide, readObj, writeObj } from '../../scripts/large-mesh.mjs';

test('Loop subdivision: four triangles each, a vertex per edge, the Euler characteristic kept, a flat patch flat', () => {
  const body = readObj(fs.readFileSync(asset('human/makehuman_base.obj'), 'utf8'));
  const edges = new Set();
  for (let t = 0; t < body.triangles.length; t += 3) {
    for (let c = 0; c < 3; c++) {
      const [a, b] = [body.triangles[t + c], body.triangles[t + ((c + 1) % 3)]];
      edges.add(Math.min(a, b) * 1e6 + Math.max(a, b));
    }
  }
  const fine = loopSubdivide(body);
  const [v, e, f] = [body.positions.length / 3, edges.size, body.triangles.length / 3];
  assert.equal(fine.triangles.length / 3, 4 * f);
  assert.equal(fine.positions.length / 3, v + e);
  // V - E + F: the fine mesh has 2E + 3F edges
  assert.equal(fine.positions.length / 3 - (2 * e + 3 * f) + 4 * f, v - e + f);
  assert.ok(fine.positions.every(Number.isFinite));

  // a square of two triangles in z = 0: everything stays in the plane and inside the square (each
  // new point is a convex combination of old ones; boundary edges take the crease rules)
  const square = { positions: Float64Array.from([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]), triangles: Uint32Array.from([0, 1, 2, 0, 2, 3]) };
  const twice = loopSubdivide(loopSubdivide(square));
  assert.equal(twice.triangles.length / 3, 32);
  for (let k = 0; k < twice.positions.length; k += 3) {
    const [x, y, z] = twice.positions.subarray(k, k + 3);
    assert.equal(z, 0);
    assert.ok(x >= 0 && x <= 1 && y >= 0 && y <= 1, `vertex ${k / 3} at ${x}, ${y} left the square`);
  }
  // the OBJ the benchmark writes reads back as the same mesh (to its 6 decimals)
  const back = readObj(writeObj(twice, 'test').toString('utf8'));
  assert.deepEqual([...back.triangles], [...twice.triangles]);
  assert.ok(back.positions.every((p, k) => Math.abs(p - twice.positions[k]) < 1e-6));
});

test('memory_stats: the heap grows by a loaded mesh and shrinks when it is freed; the peak and the linear memory bound it', () => {
  const core = solver();
  const stats = (reset = false) => JSON.parse(core.memory_stats(reset));
  const session = new core.Session();
  const before = stats(true);
  assert.equal(before.peak_bytes, before.live_bytes, 'a reset starts the peak at the bytes live');
  const bytes = readBytes(asset('human/makehuman_base.obj'));
  const id = session.load_mesh('makehuman_base.obj', bytes, undefined);
  const loaded = stats();
  // 13,380 vertices and 26,756 triangles as f64 positions and u32 corners at the least
  assert.ok(loaded.live_bytes - before.live_bytes > 13_380 * 24 + 26_756 * 12, `the heap grew by ${loaded.live_bytes - before.live_bytes} bytes`);
  assert.ok(loaded.peak_bytes >= loaded.live_bytes);
  assert.ok(loaded.linear_memory_bytes >= loaded.peak_bytes);
  assert.equal(loaded.linear_memory_bytes % 65_536, 0, 'whole wasm pages');
  session.free_mesh(id);
  session.free();
  const freed = stats();
  assert.ok(freed.live_bytes < loaded.live_bytes, 'freeing the mesh gives its bytes back');
  assert.ok(freed.peak_bytes >= loaded.live_bytes, 'the peak remembers the loaded mesh');
});
