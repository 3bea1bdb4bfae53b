import { describe, expect, it } from 'vitest';
import type { RenderBuffers } from '../solver/protocol';
import { boundsOf, buffersToGeometry, solverVertexOfPick, validateBuffers } from './geometry';

/** Two triangles of a unit square; the UV seam splits solver vertex 2 into render vertices 2 and 4. */
function square(): RenderBuffers {
  return {
    positions: new Float32Array([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 1, 1, 0]),
    normals: new Float32Array([0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1]),
    uvs: new Float32Array([0, 0, 1, 0, 1, 1, 0, 1, 0.5, 0.5]),
    indices: new Uint32Array([0, 1, 2, 0, 4, 3]),
    renderToVertex: new Uint32Array([0, 1, 2, 3, 2]),
  };
}

describe('buffersToGeometry', () => {
  it('keeps the buffers as attributes and triangle order as the index', () => {
    const buffers = square();
    const geometry = buffersToGeometry(buffers);
    expect(geometry.getAttribute('position').array).toBe(buffers.positions);
    expect(geometry.getAttribute('position').count).toBe(5);
    expect(geometry.getAttribute('normal').itemSize).toBe(3);
    expect(geometry.getAttribute('uv').itemSize).toBe(2);
    expect([...(geometry.getIndex()?.array ?? [])]).toEqual([0, 1, 2, 0, 4, 3]);
    expect(geometry.boundingBox?.max.toArray()).toEqual([1, 1, 0]);
  });

  it('has no uv attribute for a mesh without UVs', () => {
    const geometry = buffersToGeometry({ ...square(), uvs: new Float32Array() });
    expect(geometry.getAttribute('uv')).toBeUndefined();
  });
});

describe('validateBuffers', () => {
  it('accepts consistent buffers', () => {
    expect(() => validateBuffers(square())).not.toThrow();
  });

  it('names the buffer that disagrees', () => {
    expect(() => validateBuffers({ ...square(), normals: new Float32Array(12) })).toThrow(/normals has 12 floats for 5/);
    expect(() => validateBuffers({ ...square(), uvs: new Float32Array(4) })).toThrow(/uvs has 4 floats/);
    expect(() => validateBuffers({ ...square(), renderToVertex: new Uint32Array(4) })).toThrow(/renderToVertex/);
    expect(() => validateBuffers({ ...square(), indices: new Uint32Array([0, 1, 5]) })).toThrow(/index 5 at corner 2/);
    const positions = square().positions;
    positions[7] = Number.NaN;
    expect(() => validateBuffers({ ...square(), positions })).toThrow(/render vertex 2 has a non-finite/);
  });
});

describe('solverVertexOfPick', () => {
  const { indices, renderToVertex } = square();

  it('maps the nearest corner of the picked triangle to its solver vertex', () => {
    expect(solverVertexOfPick(indices, renderToVertex, 0, [0.8, 0.1, 0.1])).toBe(0);
    expect(solverVertexOfPick(indices, renderToVertex, 0, [0.1, 0.1, 0.8])).toBe(2);
    // render vertex 4 is the seam copy of solver vertex 2
    expect(solverVertexOfPick(indices, renderToVertex, 1, [0.1, 0.7, 0.2])).toBe(2);
    expect(solverVertexOfPick(indices, renderToVertex, 1, [0.1, 0.2, 0.7])).toBe(3);
  });

  it('refuses a face that is not there', () => {
    expect(() => solverVertexOfPick(indices, renderToVertex, 2, [1, 0, 0])).toThrow(/face 2 is out of range/);
    expect(() => solverVertexOfPick(indices, renderToVertex, -1, [1, 0, 0])).toThrow(/face -1/);
  });
});

describe('boundsOf', () => {
  it('spans every position', () => {
    const box = boundsOf(new Float32Array([1, -2, 3, -4, 5, 0.5]));
    expect(box.min.toArray()).toEqual([-4, -2, 0.5]);
    expect(box.max.toArray()).toEqual([1, 5, 3]);
  });
});
