import { describe, expect, it } from 'vitest';
import { gatherUvs, penetratingRenderVertices, penetrationColours, scaleFieldColours } from './result-math';

describe('penetratingRenderVertices', () => {
  // three result render vertices onto source render vertices 2, 0, 1; those onto solver vertices 5, 7, 5
  const corners = new Uint32Array([2, 0, 1]);
  const sourceRenderToVertex = new Uint32Array([5, 7, 5]);

  it("marks the render vertices whose garment vertex the report counts inside", () => {
    const report = { metrics: [{ penetrating_vertices: [5] }] };
    expect([...(penetratingRenderVertices(report, corners, sourceRenderToVertex) as Uint8Array)]).toEqual([1, 1, 0]);
    expect([...(penetratingRenderVertices({ metrics: [{ penetrating_vertices: [7] }] }, corners, sourceRenderToVertex) as Uint8Array)]).toEqual([0, 0, 1]);
  });

  it('gives null (the view then tests for itself) without the list or the mapping', () => {
    expect(penetratingRenderVertices({ metrics: [{}] }, corners, sourceRenderToVertex)).toBeNull();
    expect(penetratingRenderVertices(undefined, corners, sourceRenderToVertex)).toBeNull();
    expect(penetratingRenderVertices({ metrics: [{ penetrating_vertices: [] }] }, null, sourceRenderToVertex)).toBeNull();
    expect(penetratingRenderVertices({ metrics: [{ penetrating_vertices: [] }] }, new Uint32Array([9]), sourceRenderToVertex)).toBeNull();
  });
});

describe('the heat maps', () => {
  it('counts the inside vertices in the legend and paints them red', () => {
    const { colours, legend } = penetrationColours(new Uint8Array([1, 0, 1]));
    expect(legend).toMatch(/^penetration: 2 of 3 garment render vertices inside/);
    expect(colours[0]).toBeGreaterThan(colours[2] as number);
    expect(colours[3]).toBeLessThan(colours[5] as number);
  });

  it('spans the scale field from its lowest (blue end) to its highest value (red end)', () => {
    const { colours, legend } = scaleFieldColours([0.5, 2, 1], new Uint32Array([0, 1, 2, 1]));
    expect(legend).toContain('0.500 (blue) … 2.00 (red)');
    expect(colours.length).toBe(12);
    expect([...colours.slice(3, 6)]).toEqual([...colours.slice(9, 12)]);
  });

  it('carries the source UVs through the corners', () => {
    expect([...gatherUvs(new Float32Array([0, 0.5, 1, 0.25]), new Uint32Array([1, 0, 1]))]).toEqual([1, 0.25, 0, 0.5, 1, 0.25]);
  });
});
