// Render buffers from the solver -> three.js geometry. The solver's render vertices are one per
// (vertex, UV wedge); `renderToVertex` maps them back, so a pick on the drawn mesh names a solver vertex.
import { Box3, BufferAttribute, BufferGeometry } from 'three';
import type { RenderBuffers } from '../solver/protocol';

/** Checks that the buffers agree with each other; throws a RangeError naming the first mismatch. */
export function validateBuffers(buffers: RenderBuffers): void {
  const { positions, normals, uvs, indices, renderToVertex } = buffers;
  if (positions.length % 3 !== 0) throw new RangeError(`positions has ${positions.length} floats, not a multiple of 3`);
  const renderVertices = positions.length / 3;
  if (normals.length !== positions.length) {
    throw new RangeError(`normals has ${normals.length} floats for ${renderVertices} render vertices`);
  }
  if (uvs.length !== 0 && uvs.length !== renderVertices * 2) {
    throw new RangeError(`uvs has ${uvs.length} floats for ${renderVertices} render vertices`);
  }
  if (renderToVertex.length !== renderVertices) {
    throw new RangeError(`renderToVertex has ${renderToVertex.length} entries for ${renderVertices} render vertices`);
  }
  if (indices.length % 3 !== 0) throw new RangeError(`indices has ${indices.length} entries, not a multiple of 3`);
  for (let k = 0; k < indices.length; k++) {
    const index = indices[k] as number;
    if (index >= renderVertices) {
      throw new RangeError(`index ${index} at corner ${k} is out of range (${renderVertices} render vertices)`);
    }
  }
  for (let k = 0; k < positions.length; k++) {
    if (!Number.isFinite(positions[k])) {
      throw new RangeError(`render vertex ${Math.floor(k / 3)} has a non-finite position`);
    }
  }
}

/** An indexed geometry whose triangle k is solver triangle k. The buffers are used, not copied. */
export function buffersToGeometry(buffers: RenderBuffers): BufferGeometry {
  validateBuffers(buffers);
  const geometry = new BufferGeometry();
  geometry.setAttribute('position', new BufferAttribute(buffers.positions, 3));
  geometry.setAttribute('normal', new BufferAttribute(buffers.normals, 3));
  if (buffers.uvs.length > 0) geometry.setAttribute('uv', new BufferAttribute(buffers.uvs, 2));
  geometry.setIndex(new BufferAttribute(buffers.indices, 1));
  geometry.computeBoundingBox();
  geometry.computeBoundingSphere();
  return geometry;
}

/** The bounding box of #R x 3 positions. */
export function boundsOf(positions: Float32Array): Box3 {
  const box = new Box3();
  for (let k = 0; k + 2 < positions.length; k += 3) {
    box.expandByPoint({ x: positions[k] as number, y: positions[k + 1] as number, z: positions[k + 2] as number });
  }
  return box;
}

/**
 * The solver vertex a pick lands on: the corner of `face` with the largest barycentric weight, mapped
 * through `renderToVertex`. (The full pick goes through the solver's `closest_point`; this is for
 * picks already on the drawn triangle.)
 */
export function solverVertexOfPick(
  indices: Uint32Array,
  renderToVertex: Uint32Array,
  face: number,
  barycentric: readonly [number, number, number],
): number {
  if (!Number.isInteger(face) || face < 0 || 3 * face + 2 >= indices.length) {
    throw new RangeError(`face ${face} is out of range (${indices.length / 3} triangles)`);
  }
  const [a, b, c] = barycentric;
  const corner = a >= b && a >= c ? 0 : b >= c ? 1 : 2;
  const renderVertex = indices[3 * face + corner] as number;
  return renderToVertex[renderVertex] as number;
}
