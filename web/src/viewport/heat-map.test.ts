import { describe, expect, it } from 'vitest';
import { ANISOTROPY_CAP, anisotropyRamp, areaWeightedMean, heatColour, resultToSourceCorners, singularRatio, triangleAnisotropy } from './heat-map';

// Two triangles of a unit square in the z = 0 plane, UVs = (x, y).
const square = {
  positions: new Float32Array([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]),
  uvs: new Float32Array([0, 0, 1, 0, 1, 1, 0, 1]),
  indices: new Uint32Array([0, 1, 2, 0, 2, 3]),
};

function transformed(map: (x: number, y: number) => [number, number, number]) {
  const positions = new Float32Array(square.positions.length);
  for (let k = 0; k < 4; k++) positions.set(map(square.positions[3 * k] as number, square.positions[3 * k + 1] as number), 3 * k);
  return { ...square, positions };
}

describe('triangleAnisotropy', () => {
  const identity = resultToSourceCorners(square, square);

  it('is 1 for a rigid motion or a uniform scale of the garment with its UVs', () => {
    const c = Math.cos(0.7);
    const s = Math.sin(0.7);
    const rotated = transformed((x, y) => [3 * (c * x - s * y), 0.5, 3 * (s * x + c * y)]);
    for (const value of triangleAnisotropy(rotated, square, identity)) expect(value).toBeCloseTo(1, 5);
  });

  it('is the stretch ratio for a stretch along one axis, and back to 1 when the UVs stretch alike', () => {
    const stretched = transformed((x, y) => [2 * x, y, 0]);
    for (const value of triangleAnisotropy(stretched, square, identity)) expect(value).toBeCloseTo(2, 5);
    const uvs = new Float32Array([0, 0, 2, 0, 2, 1, 0, 1]);
    for (const value of triangleAnisotropy(stretched, square, identity, uvs)) expect(value).toBeCloseTo(1, 5);
  });

  it('maps corners through the render vertex order and caps degenerate triangles', () => {
    // the result lists the same vertices in another order
    const permuted = { positions: new Float32Array([1, 1, 0, 0, 0, 0, 0, 1, 0, 1, 0, 0]), uvs: new Float32Array([1, 1, 0, 0, 0, 1, 1, 0]), indices: new Uint32Array([1, 3, 0, 1, 0, 2]) };
    const corners = resultToSourceCorners(permuted, square);
    expect([...corners]).toEqual([2, 0, 3, 1]);
    for (const value of triangleAnisotropy(permuted, square, corners)) expect(value).toBeCloseTo(1, 5);
    const flat = transformed((x) => [x, 0, 0]);
    expect([...triangleAnisotropy(flat, square, identity)]).toEqual([ANISOTROPY_CAP, ANISOTROPY_CAP]);
    expect(() => resultToSourceCorners({ ...square, indices: new Uint32Array([0, 1, 2]) }, square)).toThrow(/1 triangles and the source garment 2/);
  });
});

describe('areaWeightedMean', () => {
  it('weights by the 3D area and leaves degenerate triangles out', () => {
    // triangle 0 has area 0.5, triangle 1 area 1.5 (the quad stretched on one side)
    const buffers = { positions: new Float32Array([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 3, 0]), indices: new Uint32Array([0, 1, 2, 0, 2, 3]) };
    expect(areaWeightedMean(new Float32Array([1, 3]), buffers)).toBeCloseTo((0.5 * 1 + 1.5 * 3) / 2);
    expect(areaWeightedMean(new Float32Array([2, ANISOTROPY_CAP]), buffers)).toBeCloseTo(2);
  });
});

describe('singularRatio and the ramp', () => {
  it('gives the singular value ratio of a 2 x 2 matrix', () => {
    expect(singularRatio(3, 0, 0, 1)).toBeCloseTo(3);
    expect(singularRatio(0, 2, -2, 0)).toBeCloseTo(1); // a scaled rotation
    expect(singularRatio(1, 1, 1, 1)).toBe(ANISOTROPY_CAP);
  });

  it('runs from blue at 1 to red at 2 and above', () => {
    expect(anisotropyRamp(1)).toBe(0);
    expect(anisotropyRamp(2)).toBeCloseTo(1);
    const [r0, , b0] = heatColour(0);
    const [r1, , b1] = heatColour(anisotropyRamp(4));
    expect(b0).toBeGreaterThan(r0);
    expect(r1).toBeGreaterThan(b1);
  });
});
