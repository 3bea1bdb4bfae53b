// Figures the result panels colour the meshes by: per-triangle texture anisotropy (SPEC section 5,
// computed here from the render buffers so both "before" (the source UVs carried along) and "after"
// (the re-solved UVs) can be shown without asking the solver), the render-corner map from a result
// garment to its source garment, and the colour ramp of the heat maps.
import type { RenderBuffers } from '../solver/protocol';

type Buffers = Pick<RenderBuffers, 'positions' | 'uvs' | 'indices'>;

/** Anisotropy above this is drawn as the ramp's top (and a degenerate triangle counts as this). */
export const ANISOTROPY_CAP = 1e6;

/**
 * #Rr result render vertex -> source render vertex, through the triangles' corners (render triangle k
 * is solver triangle k on both meshes, and the transfer keeps the garment's triangles and wedges).
 * @throws RangeError when the two meshes do not have the same triangles.
 */
export function resultToSourceCorners(result: Pick<RenderBuffers, 'indices' | 'positions'>, source: Pick<RenderBuffers, 'indices' | 'positions'>): Uint32Array {
  if (result.indices.length !== source.indices.length) {
    throw new RangeError(`the result has ${result.indices.length / 3} triangles and the source garment ${source.indices.length / 3}: they are not the same garment`);
  }
  const count = result.positions.length / 3;
  const map = new Uint32Array(count).fill(0xffffffff);
  for (let k = 0; k < result.indices.length; k++) {
    const r = result.indices[k] as number;
    const s = source.indices[k] as number;
    if (map[r] === 0xffffffff) map[r] = s;
  }
  for (let r = 0; r < count; r++) if (map[r] === 0xffffffff) map[r] = 0; // a render vertex no triangle uses
  return map;
}

/** Singular-value ratio of the 2 x 2 matrix [[a, b], [c, d]] (>= 1; `ANISOTROPY_CAP` when singular). */
export function singularRatio(a: number, b: number, c: number, d: number): number {
  const sum = a * a + b * b + c * c + d * d;
  const det = a * d - b * c;
  const root = Math.sqrt(Math.max(0, sum * sum - 4 * det * det));
  const large = Math.sqrt((sum + root) / 2);
  const small = Math.sqrt(Math.max(0, (sum - root) / 2));
  if (!(small > large * 1e-9)) return ANISOTROPY_CAP;
  return Math.min(ANISOTROPY_CAP, large / small);
}

/** A triangle's 3D edges in its own 2D frame, as columns [[e1x, e2x], [0, e2y]]. */
function edgeFrame(p: Float32Array, i0: number, i1: number, i2: number): [number, number, number] {
  const e1 = [(p[3 * i1] as number) - (p[3 * i0] as number), (p[3 * i1 + 1] as number) - (p[3 * i0 + 1] as number), (p[3 * i1 + 2] as number) - (p[3 * i0 + 2] as number)];
  const e2 = [(p[3 * i2] as number) - (p[3 * i0] as number), (p[3 * i2 + 1] as number) - (p[3 * i0 + 1] as number), (p[3 * i2 + 2] as number) - (p[3 * i0 + 2] as number)];
  const l1 = Math.hypot(e1[0] as number, e1[1] as number, e1[2] as number);
  if (l1 === 0) return [0, 0, 0];
  const along = ((e1[0] as number) * (e2[0] as number) + (e1[1] as number) * (e2[1] as number) + (e1[2] as number) * (e2[2] as number)) / l1;
  const l2 = Math.hypot(e2[0] as number, e2[1] as number, e2[2] as number);
  return [l1, along, Math.sqrt(Math.max(0, l2 * l2 - along * along))];
}

/**
 * #F per-triangle `sigma_max / sigma_min` of `A_out * A_src^-1` (SPEC section 5), where `A` maps a
 * triangle's UV edges to its 3D edges in the triangle's own frame. `result` holds the transferred
 * positions with the UVs to judge (`uvs`: the re-solved ones, or the source's carried along for
 * "before"); `corners` maps its render vertices to `source`'s (see `resultToSourceCorners`).
 */
export function triangleAnisotropy(result: Buffers, source: Buffers, corners: Uint32Array, uvs: Float32Array = result.uvs): Float32Array {
  const triangles = result.indices.length / 3;
  const out = new Float32Array(triangles);
  for (let t = 0; t < triangles; t++) {
    const r0 = result.indices[3 * t] as number;
    const r1 = result.indices[3 * t + 1] as number;
    const r2 = result.indices[3 * t + 2] as number;
    const s0 = corners[r0] as number;
    const s1 = corners[r1] as number;
    const s2 = corners[r2] as number;
    // A = E T^-1 per mesh, so J = A_out A_src^-1 = E_out T_out^-1 T_src E_src^-1.
    const [oa, ob, od] = edgeFrame(result.positions, r0, r1, r2);
    const [sa, sb, sd] = edgeFrame(source.positions, s0, s1, s2);
    const uvEdges = (uv: Float32Array, i0: number, i1: number, i2: number) => [
      (uv[2 * i1] as number) - (uv[2 * i0] as number),
      (uv[2 * i2] as number) - (uv[2 * i0] as number),
      (uv[2 * i1 + 1] as number) - (uv[2 * i0 + 1] as number),
      (uv[2 * i2 + 1] as number) - (uv[2 * i0 + 1] as number),
    ];
    const [ta, tb, tc, td] = uvEdges(uvs, r0, r1, r2) as [number, number, number, number];
    const [ua, ub, uc, ud] = uvEdges(source.uvs, s0, s1, s2) as [number, number, number, number];
    const tDet = ta * td - tb * tc;
    const sDet = sa * sd; // E_src is upper triangular
    if (tDet === 0 || sDet === 0) {
      out[t] = ANISOTROPY_CAP;
      continue;
    }
    // T_out^-1
    const ia = td / tDet;
    const ib = -tb / tDet;
    const ic = -tc / tDet;
    const id = ta / tDet;
    // M1 = T_out^-1 T_src
    const m1a = ia * ua + ib * uc;
    const m1b = ia * ub + ib * ud;
    const m1c = ic * ua + id * uc;
    const m1d = ic * ub + id * ud;
    // E_src^-1 = [[1/sa, -sb/(sa sd)], [0, 1/sd]]
    const ea = 1 / sa;
    const eb = -sb / sDet;
    const ed = 1 / sd;
    // M2 = M1 E_src^-1
    const m2a = m1a * ea;
    const m2b = m1a * eb + m1b * ed;
    const m2c = m1c * ea;
    const m2d = m1c * eb + m1d * ed;
    // J = E_out M2, E_out = [[oa, ob], [0, od]]
    out[t] = singularRatio(oa * m2a + ob * m2c, oa * m2b + ob * m2d, od * m2c, od * m2d);
  }
  return out;
}

/**
 * The mean of per-triangle `values` weighted by each triangle's 3D area in `buffers` (the result), as
 * the report's `texture_anisotropy` is; triangles at `ANISOTROPY_CAP` (degenerate) are left out.
 */
export function areaWeightedMean(values: Float32Array, buffers: Pick<RenderBuffers, 'positions' | 'indices'>): number {
  const p = buffers.positions;
  let sum = 0;
  let area = 0;
  for (let t = 0; t < values.length; t++) {
    const value = values[t] as number;
    if (!(value < ANISOTROPY_CAP)) continue;
    const [a, b, c] = [buffers.indices[3 * t] as number, buffers.indices[3 * t + 1] as number, buffers.indices[3 * t + 2] as number];
    const u = [(p[3 * b] as number) - (p[3 * a] as number), (p[3 * b + 1] as number) - (p[3 * a + 1] as number), (p[3 * b + 2] as number) - (p[3 * a + 2] as number)] as const;
    const v = [(p[3 * c] as number) - (p[3 * a] as number), (p[3 * c + 1] as number) - (p[3 * a + 1] as number), (p[3 * c + 2] as number) - (p[3 * a + 2] as number)] as const;
    const w = Math.hypot(u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]) / 2;
    sum += w * value;
    area += w;
  }
  return area > 0 ? sum / area : 1;
}

const RAMP: readonly (readonly [number, number, number])[] = [
  [0.13, 0.2, 0.55],
  [0.12, 0.55, 0.65],
  [0.55, 0.78, 0.35],
  [0.98, 0.8, 0.2],
  [0.85, 0.2, 0.15],
];

/** The heat maps' colour for `t` in [0, 1] (clamped): deep blue, teal, green, yellow, red; linear RGB. */
export function heatColour(t: number): [number, number, number] {
  const x = Math.min(1, Math.max(0, Number.isFinite(t) ? t : 1)) * (RAMP.length - 1);
  const k = Math.min(RAMP.length - 2, Math.floor(x));
  const f = x - k;
  const a = RAMP[k] as readonly number[];
  const b = RAMP[k + 1] as readonly number[];
  return [(a[0] as number) + f * ((b[0] as number) - (a[0] as number)), (a[1] as number) + f * ((b[1] as number) - (a[1] as number)), (a[2] as number) + f * ((b[2] as number) - (a[2] as number))];
}

/** Anisotropy -> ramp position: 1 (undistorted) at the bottom, 2 and above at the top, log scale. */
export function anisotropyRamp(value: number): number {
  return Math.log(Math.max(1, value)) / Math.log(2);
}
