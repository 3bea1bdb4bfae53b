// The built-in garment textures as the app draws them: the checker (checker.ts), stripes and the logo.
// Stripes and the logo follow the solver's `procedural_texture.rs` (same motif, same placement rule:
// centred at the source UV of the garment corner nearest the first weight dab, as wide as the dab's
// diameter at the garment's mean texel density), so the preview shows the print the export carries.
// The checker is the app's own 16-cell one rather than the solver's 8-cell export checker: on a
// garment shrunk onto a cow the 8 cells leave two or three blotches per side, too coarse to read
// stretch from.
import type { WeightDab } from '../job/job';
import type { RenderBuffers } from '../solver/protocol';
import { checkerPixels } from './checker';

export const PROCEDURAL_TEXTURES = ['checker', 'stripes', 'logo'] as const;
export type ProceduralTexture = (typeof PROCEDURAL_TEXTURES)[number];

type Rgb = readonly [number, number, number];

function pixelsFrom(size: number, colour: (u: number, v: number) => Rgb): Uint8ClampedArray<ArrayBuffer> {
  if (!Number.isInteger(size) || size <= 0) throw new RangeError(`texture size ${size} is not a positive integer`);
  const pixels = new Uint8ClampedArray(size * size * 4);
  for (let row = 0; row < size; row++) {
    for (let column = 0; column < size; column++) {
      const [r, g, b] = colour((column + 0.5) / size, (row + 0.5) / size);
      const offset = 4 * (row * size + column);
      pixels[offset] = r;
      pixels[offset + 1] = g;
      pixels[offset + 2] = b;
      pixels[offset + 3] = 255;
    }
  }
  return pixels;
}

/** Vertical stripes, 10 per UV unit: a thin dark line, teal, then white. */
export function stripesPixels(size = 512): Uint8ClampedArray<ArrayBuffer> {
  return pixelsFrom(size, (u) => {
    const t = u * 10 - Math.floor(u * 10);
    return t < 0.06 ? [20, 20, 20] : t < 0.5 ? [0, 130, 130] : [245, 245, 240];
  });
}

/** The logo motif in its own unit square (x right, y down): an "F", a notched disc, a bar under both. */
export function logoInk(x: number, y: number): boolean {
  const inside = (x0: number, y0: number, x1: number, y1: number) => x >= x0 && x <= x1 && y >= y0 && y <= y1;
  const f = inside(0.08, 0.1, 0.2, 0.72) || inside(0.08, 0.1, 0.45, 0.22) || inside(0.08, 0.36, 0.36, 0.47);
  const disc = Math.hypot(x - 0.7, y - 0.42) < 0.2 && !inside(0.72, 0.2, 0.95, 0.4);
  const bar = inside(0.08, 0.8, 0.92, 0.88);
  return f || disc || bar;
}

export interface LogoPlacement {
  /** UV of the logo's centre. */
  center: [number, number];
  /** Width (and height) in UV units. */
  extent: number;
}

/** The logo on a light fabric: red ink where `logoInk`, in `placement`'s square (UVs repeat). */
export function logoPixels(placement: LogoPlacement, size = 512): Uint8ClampedArray<ArrayBuffer> {
  const extent = Math.max(placement.extent, 1e-9);
  return pixelsFrom(size, (u, v) => {
    const x = (u - placement.center[0]) / extent + 0.5;
    const y = (v - placement.center[1]) / extent + 0.5;
    return x >= 0 && x <= 1 && y >= 0 && y <= 1 && logoInk(x, y) ? [200, 30, 40] : [232, 232, 236];
  });
}

/**
 * Where the logo goes on a garment drawn from `buffers` (its source render buffers, UVs in glTF's
 * convention): at the UV of the render vertex nearest `dab.center`, `2 * dab.radius` wide at the
 * garment's texel density (UV edge length over 3D edge length, summed over all triangle edges). With
 * no dab, at the UV chart's centre, a fifth of its size.
 * @throws RangeError when the garment has no UVs.
 */
export function logoPlacement(buffers: Pick<RenderBuffers, 'positions' | 'uvs' | 'indices'>, dab: WeightDab | undefined): LogoPlacement {
  const { positions, uvs, indices } = buffers;
  const count = positions.length / 3;
  if (uvs.length !== count * 2 || count === 0) throw new RangeError('the garment has no UVs to place the logo on');
  let [uMin, vMin, uMax, vMax] = [Infinity, Infinity, -Infinity, -Infinity];
  for (let k = 0; k < count; k++) {
    const u = uvs[2 * k] as number;
    const v = uvs[2 * k + 1] as number;
    uMin = Math.min(uMin, u);
    uMax = Math.max(uMax, u);
    vMin = Math.min(vMin, v);
    vMax = Math.max(vMax, v);
  }
  if (!dab) return { center: [(uMin + uMax) / 2, (vMin + vMax) / 2], extent: 0.2 * Math.max(uMax - uMin, vMax - vMin) };
  let nearest = 0;
  let best = Infinity;
  for (let k = 0; k < count; k++) {
    const d = Math.hypot((positions[3 * k] as number) - dab.center[0], (positions[3 * k + 1] as number) - dab.center[1], (positions[3 * k + 2] as number) - dab.center[2]);
    if (d < best) {
      best = d;
      nearest = k;
    }
  }
  let uvLength = 0;
  let length = 0;
  for (let t = 0; t + 2 < indices.length; t += 3) {
    for (let c = 0; c < 3; c++) {
      const a = indices[t + c] as number;
      const b = indices[t + ((c + 1) % 3)] as number;
      uvLength += Math.hypot((uvs[2 * b] as number) - (uvs[2 * a] as number), (uvs[2 * b + 1] as number) - (uvs[2 * a + 1] as number));
      length += Math.hypot(
        (positions[3 * b] as number) - (positions[3 * a] as number),
        (positions[3 * b + 1] as number) - (positions[3 * a + 1] as number),
        (positions[3 * b + 2] as number) - (positions[3 * a + 2] as number),
      );
    }
  }
  const density = length > 0 ? uvLength / length : 1;
  return { center: [uvs[2 * nearest] as number, uvs[2 * nearest + 1] as number], extent: 2 * dab.radius * density };
}

/** RGBA pixels (row 0 at v = 0) of built-in `name` for a garment, the logo placed by `placement`. */
export function proceduralPixels(name: ProceduralTexture, placement: LogoPlacement | null, size = 512): Uint8ClampedArray<ArrayBuffer> {
  switch (name) {
    case 'checker':
      return checkerPixels();
    case 'stripes':
      return stripesPixels(size);
    case 'logo':
      return logoPixels(placement ?? { center: [0.5, 0.5], extent: 0.2 }, size);
  }
}

export function isProcedural(name: string | undefined): name is ProceduralTexture {
  return (PROCEDURAL_TEXTURES as readonly string[]).includes(name ?? '');
}
