import { describe, expect, it } from 'vitest';
import { type CheckerOptions, checkerPixels } from './checker';

const options: CheckerOptions = {
  size: 8,
  cells: 4,
  colors: [
    [10, 20, 30],
    [200, 210, 220],
  ],
  originColor: [255, 0, 0],
};

function pixel(pixels: Uint8ClampedArray, size: number, column: number, row: number): number[] {
  const offset = 4 * (row * size + column);
  return [...pixels.slice(offset, offset + 4)];
}

describe('checkerPixels', () => {
  const pixels = checkerPixels(options);

  it('is size x size RGBA, opaque', () => {
    expect(pixels.length).toBe(8 * 8 * 4);
    for (let k = 3; k < pixels.length; k += 4) expect(pixels[k]).toBe(255);
  });

  it('marks the UV origin square at the top left of the image (glTF UVs: v = 0 at the top)', () => {
    // rows 0 and 1, columns 0 and 1 are the first cell (u = 0, v = 0)
    for (const [column, row] of [[0, 0], [1, 0], [0, 1], [1, 1]] as const) {
      expect(pixel(pixels, 8, column, row)).toEqual([255, 0, 0, 255]);
    }
  });

  it('alternates the two colours between neighbouring squares', () => {
    expect(pixel(pixels, 8, 2, 0)).toEqual([200, 210, 220, 255]); // u cell 1, v cell 0
    expect(pixel(pixels, 8, 4, 1)).toEqual([10, 20, 30, 255]); // u cell 2, v cell 0
    expect(pixel(pixels, 8, 0, 2)).toEqual([200, 210, 220, 255]); // u cell 0, v cell 1
    expect(pixel(pixels, 8, 7, 7)).toEqual([10, 20, 30, 255]); // u cell 3, v cell 3: even
    expect(pixel(pixels, 8, 0, 7)).toEqual([200, 210, 220, 255]); // u cell 0, v cell 3: odd
  });

  it('has exactly three colours', () => {
    const colours = new Set<string>();
    for (let k = 0; k < pixels.length; k += 4) colours.add(`${pixels[k]},${pixels[k + 1]},${pixels[k + 2]}`);
    expect(colours.size).toBe(3);
  });

  it('refuses sizes and cell counts that make no checker', () => {
    expect(() => checkerPixels({ ...options, size: 0 })).toThrow(/size 0/);
    expect(() => checkerPixels({ ...options, cells: 9 })).toThrow(/cells 9/);
    expect(() => checkerPixels({ ...options, cells: 1.5 })).toThrow(/cells 1.5/);
  });
});
