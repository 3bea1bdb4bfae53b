import { describe, expect, it } from 'vitest';
import { logoInk, logoPixels, logoPlacement, stripesPixels } from './procedural';

const pixel = (pixels: Uint8ClampedArray, size: number, column: number, row: number) => [...pixels.slice(4 * (row * size + column), 4 * (row * size + column) + 3)];

describe('procedural textures (as the solver draws them)', () => {
  it('stripes run along v: 10 per UV unit, every column one colour', () => {
    const size = 100;
    const pixels = stripesPixels(size);
    for (let column = 0; column < size; column += 7) expect(pixel(pixels, size, column, 3)).toEqual(pixel(pixels, size, column, 91));
    expect(pixel(pixels, size, 2, 0)).toEqual([0, 130, 130]);
    expect(pixel(pixels, size, 7, 0)).toEqual([245, 245, 240]);
  });

  it('the logo is asymmetric and sits where it is placed', () => {
    expect(logoInk(0.1, 0.5)).toBe(true); // the F's stem
    expect(logoInk(0.9, 0.5)).toBe(false); // mirrored, it would be ink
    const size = 64;
    const pixels = logoPixels({ center: [0.25, 0.75], extent: 0.5 }, size);
    // the F's stem at local (0.1, 0.5) -> uv (0.05, 0.75); nothing far from the placement
    expect(pixel(pixels, size, Math.floor(0.05 * size) + 1, Math.floor(0.75 * size))).toEqual([200, 30, 40]);
    expect(pixel(pixels, size, Math.floor(0.8 * size), Math.floor(0.2 * size))).toEqual([232, 232, 236]);
  });

  it('places the logo at the UV of the vertex nearest the first dab, the dab diameter wide', () => {
    // a 2 x 1 quad whose UVs are half its size: density 0.5 UV per unit length
    const buffers = {
      positions: new Float32Array([0, 0, 0, 2, 0, 0, 2, 1, 0, 0, 1, 0]),
      uvs: new Float32Array([0, 0, 1, 0, 1, 0.5, 0, 0.5]),
      indices: new Uint32Array([0, 1, 2, 0, 2, 3]),
    };
    const placed = logoPlacement(buffers, { garment: 0, center: [1.9, 0.9, 0.1], radius: 0.4, weight: 5 });
    expect(placed.center).toEqual([1, 0.5]);
    expect(placed.extent).toBeCloseTo(0.4, 5);
    expect(logoPlacement(buffers, undefined)).toEqual({ center: [0.5, 0.25], extent: 0.2 });
    expect(() => logoPlacement({ ...buffers, uvs: new Float32Array(0) }, undefined)).toThrow(/no UVs/);
  });
});
