// The procedural checker shown on garments with UVs: it makes stretch and UV seams visible. The pixels
// come from a pure function (unit-tested); a canvas turns them into a texture.
import type { CanvasTexture } from 'three';
import { pixelsTexture } from './texture';

export type Rgb = readonly [number, number, number];

export interface CheckerOptions {
  /** Texture width and height in pixels. */
  size: number;
  /** Squares along each side. */
  cells: number;
  /** Colour of the square at the UV origin (u = v = 0), then of its neighbours. */
  colors: readonly [Rgb, Rgb];
  /** Colour of the square at the UV origin, so that a flipped or mirrored UV layout shows. */
  originColor: Rgb;
}

export const DEFAULT_CHECKER: CheckerOptions = {
  size: 512,
  cells: 16,
  colors: [
    [235, 232, 222],
    [52, 96, 160],
  ],
  originColor: [214, 62, 50],
};

/**
 * RGBA pixels of the checker, row 0 at the top of the image, as a canvas wants them. The solver's UVs
 * follow glTF (v = 0 at the image's top), so the square at the top left is the UV origin.
 */
export function checkerPixels(options: CheckerOptions = DEFAULT_CHECKER): Uint8ClampedArray<ArrayBuffer> {
  const { size, cells, colors, originColor } = options;
  if (!Number.isInteger(size) || size <= 0) throw new RangeError(`checker size ${size} is not a positive integer`);
  if (!Number.isInteger(cells) || cells <= 0 || cells > size) {
    throw new RangeError(`checker cells ${cells} must be an integer in 1..${size}`);
  }
  const pixels = new Uint8ClampedArray(size * size * 4);
  for (let row = 0; row < size; row++) {
    const cellV = Math.floor((row * cells) / size);
    for (let column = 0; column < size; column++) {
      const cellU = Math.floor((column * cells) / size);
      const color = cellU === 0 && cellV === 0 ? originColor : colors[(cellU + cellV) % 2] as Rgb;
      const offset = 4 * (row * size + column);
      pixels[offset] = color[0];
      pixels[offset + 1] = color[1];
      pixels[offset + 2] = color[2];
      pixels[offset + 3] = 255;
    }
  }
  return pixels;
}

/** The checker as a repeating sRGB texture, drawn into a canvas. */
export function checkerTexture(options: CheckerOptions = DEFAULT_CHECKER): CanvasTexture {
  return pixelsTexture(checkerPixels(options), 'checker');
}
