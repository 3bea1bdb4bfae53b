// scripts/large-mesh.mjs: production-size bodies for the large-mesh benchmarks (issue 7), made at
// bench time and never stored: an OBJ read into flat arrays, Loop subdivision (each triangle into
// four, the surface smoothed: odd vertices 3/8-3/8-1/8-1/8, even ones by Loop's beta, boundary and
// non-manifold edges as creases), an OBJ writer, and the job that moves the garments onto the
// subdivided body.
//
// makehuman_base has 26,756 triangles: three Loop levels give 1,712,384, the smallest "1M-triangle"
// body this way (SPEC's import limit is 2,000,000 triangles).

import fs from 'node:fs';
import path from 'node:path';

/** Positions (Float64Array, xyz) and triangles (Uint32Array) of an OBJ; polygons as fans. */
export function readObj(text) {
  const positions = [];
  const triangles = [];
  for (const line of text.split('\n')) {
    if (line.startsWith('v ')) {
      const [, x, y, z] = line.trim().split(/\s+/);
      positions.push(Number(x), Number(y), Number(z));
    } else if (line.startsWith('f ')) {
      const corners = line.trim().split(/\s+/).slice(1).map((c) => {
        const k = Number.parseInt(c, 10);
        return k < 0 ? positions.length / 3 + k : k - 1;
      });
      for (let i = 1; i + 1 < corners.length; i++) triangles.push(corners[0], corners[i], corners[i + 1]);
    }
  }
  return { positions: Float64Array.from(positions), triangles: Uint32Array.from(triangles) };
}

/** One level of Loop subdivision of `mesh` ({positions, triangles} as from `readObj`). */
export function loopSubdivide({ positions, triangles }) {
  const n = positions.length / 3;
  const m = triangles.length / 3;
  // edges: key a*n+b (a < b) -> edge index; per edge its ends, opposite corners and face count
  const edgeOf = new Map();
  const ends = [];
  const opposite = [];
  const faces = [];
  const faceEdges = new Uint32Array(3 * m);
  for (let t = 0; t < m; t++) {
    for (let c = 0; c < 3; c++) {
      const a = triangles[3 * t + c];
      const b = triangles[3 * t + ((c + 1) % 3)];
      const o = triangles[3 * t + ((c + 2) % 3)];
      const key = a < b ? a * n + b : b * n + a;
      let e = edgeOf.get(key);
      if (e === undefined) {
        e = ends.length / 2;
        edgeOf.set(key, e);
        ends.push(Math.min(a, b), Math.max(a, b));
        opposite.push(o, -1);
        faces.push(1);
      } else {
        if (faces[e] === 1) opposite[2 * e + 1] = o;
        faces[e]++;
      }
      faceEdges[3 * t + c] = e;
    }
  }
  const edges = ends.length / 2;
  const out = new Float64Array(3 * (n + edges));
  // even vertices: interior neighbours' sum and count; crease (boundary / non-manifold) neighbours apart
  const sum = new Float64Array(3 * n);
  const count = new Uint32Array(n);
  const creaseSum = new Float64Array(3 * n);
  const creaseCount = new Uint32Array(n);
  for (let e = 0; e < edges; e++) {
    const a = ends[2 * e];
    const b = ends[2 * e + 1];
    const crease = faces[e] !== 2;
    for (const [v, w] of [[a, b], [b, a]]) {
      for (let k = 0; k < 3; k++) sum[3 * v + k] += positions[3 * w + k];
      count[v]++;
      if (crease) {
        for (let k = 0; k < 3; k++) creaseSum[3 * v + k] += positions[3 * w + k];
        creaseCount[v]++;
      }
    }
    // odd vertex of edge e
    const o1 = opposite[2 * e];
    const o2 = opposite[2 * e + 1];
    for (let k = 0; k < 3; k++) {
      const ab = positions[3 * a + k] + positions[3 * b + k];
      out[3 * (n + e) + k] = crease ? 0.5 * ab : 0.375 * ab + 0.125 * (positions[3 * o1 + k] + positions[3 * o2 + k]);
    }
  }
  for (let v = 0; v < n; v++) {
    const valence = count[v];
    for (let k = 0; k < 3; k++) {
      const p = positions[3 * v + k];
      let q = p;
      if (creaseCount[v] === 2) q = 0.75 * p + 0.125 * creaseSum[3 * v + k];
      else if (creaseCount[v] === 0 && valence >= 3) {
        const c = 0.375 + 0.25 * Math.cos((2 * Math.PI) / valence);
        const beta = (0.625 - c * c) / valence;
        q = (1 - valence * beta) * p + beta * sum[3 * v + k];
      }
      out[3 * v + k] = q; // a corner of more than two creases, or an unused vertex, stays put
    }
  }
  const tri = new Uint32Array(12 * m);
  for (let t = 0; t < m; t++) {
    const [a, b, c] = [triangles[3 * t], triangles[3 * t + 1], triangles[3 * t + 2]];
    const [ab, bc, ca] = [n + faceEdges[3 * t], n + faceEdges[3 * t + 1], n + faceEdges[3 * t + 2]];
    tri.set([a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca], 12 * t);
  }
  return { positions: out, triangles: tri };
}

/** Subdivides until the mesh has at least `minTriangles` triangles. */
export function subdivideTo(mesh, minTriangles) {
  let levels = 0;
  while (mesh.triangles.length / 3 < minTriangles) {
    mesh = loopSubdivide(mesh);
    levels++;
  }
  return { mesh, levels };
}

/** The OBJ text of `mesh` as bytes (positions to 6 decimals, 1-based faces). */
export function writeObj({ positions, triangles }, comment) {
  const chunks = [`# ${comment}\n`];
  let block = '';
  for (let v = 0; v < positions.length; v += 3) {
    block += `v ${positions[v].toFixed(6)} ${positions[v + 1].toFixed(6)} ${positions[v + 2].toFixed(6)}\n`;
    if (block.length > 1 << 20) { chunks.push(block); block = ''; }
  }
  for (let t = 0; t < triangles.length; t += 3) {
    block += `f ${triangles[t] + 1} ${triangles[t + 1] + 1} ${triangles[t + 2] + 1}\n`;
    if (block.length > 1 << 20) { chunks.push(block); block = ''; }
  }
  chunks.push(block);
  return Buffer.from(chunks.join(''));
}

export const LARGE_TARGET_URI = 'large-target.obj';

/**
 * The large-mesh job: the female preset (shirt and trousers) with its target replaced by
 * `LARGE_TARGET_URI`. `target` 'female' keeps the preset's target markers and loops (the
 * subdivided female body); 'base' moves the garments onto makehuman_base itself, subdivided, so
 * the target's markers and loops are the source's.
 */
export function largeJob(root, target) {
  const preset = JSON.parse(fs.readFileSync(path.join(root, 'public', 'presets', 'shirt-and-pants-human-to-female.job.json'), 'utf8'));
  preset.target_body = { uri: LARGE_TARGET_URI };
  if (target === 'base') {
    for (const m of preset.markers) m.target = m.source;
    for (const l of preset.loops) l.target = l.source;
  } else if (target !== 'female') {
    throw new Error(`large-mesh: the target must be 'base' or 'female', not '${target}'`);
  }
  return preset;
}

/** The OBJ file the large target is made from. */
export function largeTargetSource(root, target) {
  const file = target === 'base' ? 'makehuman_base.obj' : 'makehuman_female.obj';
  return path.join(root, 'public', 'assets', 'human', file);
}
