// What the result view shows, computed from the result and the source (issue 19: was part of
// app.ts): the glb's vertex order, UVs and positions carried through the result's corners, the
// report after a texture re-solve, and the heat maps' colours with their legends.
import type { RenderBuffers } from '../solver/protocol';
import { readAttribute } from '../solver/glb';
import { ANISOTROPY_CAP, anisotropyRamp, areaWeightedMean, heatColour } from '../viewport/heat-map';

/**
 * #R result render vertex -> vertex of the glb's first primitive. The session re-imports the glb, so
 * its render vertices are matched to the primitive's by position and UV (the identity when the import
 * kept the order, which is checked first). Null when some render vertex has no match.
 */
export function glbOrderOf(glb: Uint8Array, buffers: RenderBuffers): Uint32Array | null {
  let positions: Float32Array;
  let uvs: Float32Array;
  try {
    positions = readAttribute(glb, 'POSITION');
    uvs = readAttribute(glb, 'TEXCOORD_0');
  } catch {
    return null;
  }
  const count = buffers.positions.length / 3;
  const order = new Uint32Array(count);
  const same = uvs.length === buffers.uvs.length && buffers.uvs.every((u, k) => Math.abs(u - (uvs[k] as number)) < 1e-6);
  if (same) return order.map((_, k) => k);
  const key = (p: Float32Array, t: Float32Array, k: number) =>
    `${(p[3 * k] as number).toFixed(5)},${(p[3 * k + 1] as number).toFixed(5)},${(p[3 * k + 2] as number).toFixed(5)},${(t[2 * k] as number).toFixed(5)},${(t[2 * k + 1] as number).toFixed(5)}`;
  const byKey = new Map<string, number>();
  for (let k = 0; k < uvs.length / 2; k++) byKey.set(key(positions, uvs, k), k);
  for (let k = 0; k < count; k++) {
    const found = byKey.get(key(buffers.positions, buffers.uvs, k));
    if (found === undefined) return null;
    order[k] = found;
  }
  return order;
}

/** The report with the first garment's texture figures replaced by a texture editor's re-solve. */
export function withTextureFigures(report: Record<string, unknown>, figures: Record<string, unknown>): Record<string, unknown> {
  const metrics = Array.isArray(report.metrics) ? [...(report.metrics as Record<string, unknown>[])] : [];
  const first = metrics[0];
  const after = figures.after as Record<string, unknown> | undefined;
  if (!first || !after) return report;
  metrics[0] = {
    ...first,
    texture_anisotropy: after.texture_anisotropy,
    texture_anisotropy_weighted: after.texture_anisotropy_weighted,
    texture_scale_spread: after.texture_scale_spread,
    uv_flips: after.uv_flips,
    texture_before: figures.before,
    texture_after: after,
  };
  return { ...report, metrics };
}

/** #R x 2 UVs of a result, taken from the source's render vertices through `corners`. */
export function gatherUvs(sourceUvs: Float32Array, corners: Uint32Array): Float32Array {
  const out = new Float32Array(corners.length * 2);
  for (const [r, s] of corners.entries()) {
    out[2 * r] = sourceUvs[2 * s] as number;
    out[2 * r + 1] = sourceUvs[2 * s + 1] as number;
  }
  return out;
}

/** #R x 3 source positions of a result's render vertices, through `corners`. */
export function gatherPositions(sourcePositions: Float32Array, corners: Uint32Array): Float32Array {
  const out = new Float32Array(corners.length * 3);
  for (const [r, s] of corners.entries()) out.set(sourcePositions.subarray(3 * s, 3 * s + 3), 3 * r);
  return out;
}

/** Colours per triangle for the distortion heat map of `values` (anisotropy per triangle), and its legend. */
export function distortionColours(values: Float32Array, buffers: RenderBuffers, which: 'before' | 'after'): { colours: Float32Array; legend: string } {
  const colours = new Float32Array(values.length * 3);
  let worst = 1;
  for (const [t, value] of values.entries()) {
    colours.set(heatColour(anisotropyRamp(value)), 3 * t);
    if (value < ANISOTROPY_CAP) worst = Math.max(worst, value);
  }
  const mean = areaWeightedMean(values, buffers);
  return { colours, legend: `distortion (${which}): anisotropy ${mean.toFixed(3)} (area-weighted mean), max ${worst.toFixed(2)}; blue 1 … red ≥ 2` };
}

/**
 * Per result render vertex, 1 where the report counts its vertex as inside the body: the first
 * garment's `penetrating_vertices` (its welded vertex order, SPEC's signed distance below -0.001 D,
 * on the geometry written), reached through `corners` (result render vertex -> source render vertex)
 * and the source garment's `renderToVertex`. Null when the report or the mapping lacks them.
 */
export function penetratingRenderVertices(report: Record<string, unknown> | undefined, corners: Uint32Array | null, sourceRenderToVertex: Uint32Array | null): Uint8Array | null {
  const metrics = report?.metrics;
  const listed = Array.isArray(metrics) ? (metrics[0] as Record<string, unknown> | undefined)?.penetrating_vertices : undefined;
  if (!Array.isArray(listed) || !corners || !sourceRenderToVertex) return null;
  const inside = new Set(listed as number[]);
  const out = new Uint8Array(corners.length);
  for (const [r, s] of corners.entries()) {
    const vertex = sourceRenderToVertex[s];
    if (vertex === undefined) return null;
    out[r] = inside.has(vertex) ? 1 : 0;
  }
  return out;
}

/** Colours per render vertex for the penetration view of `inside` (1: inside the body), and its legend. */
export function penetrationColours(inside: Uint8Array): { colours: Float32Array; legend: string } {
  const colours = new Float32Array(inside.length * 3);
  let count = 0;
  for (const [k, flag] of inside.entries()) {
    colours.set(flag ? [0.9, 0.08, 0.08] : [0.3, 0.42, 0.6], 3 * k);
    count += flag;
  }
  return { colours, legend: `penetration: ${count} of ${inside.length} garment render vertices inside the body (red)` };
}

/** Colours per render vertex of the scale field `values` (per solver vertex) on a body, log scale, and its legend. */
export function scaleFieldColours(values: number[], renderToVertex: Uint32Array): { colours: Float32Array; legend: string } {
  let [low, high] = [Infinity, -Infinity];
  for (const v of values) [low, high] = [Math.min(low, v), Math.max(high, v)];
  const span = Math.log(high / low) || 1;
  const colours = new Float32Array(renderToVertex.length * 3);
  for (const [r, vertex] of renderToVertex.entries()) colours.set(heatColour(Math.log((values[vertex] ?? low) / low) / span), 3 * r);
  return { colours, legend: `scale field on the source body: ${low.toPrecision(3)} (blue) … ${high.toPrecision(3)} (red)` };
}
