import { describe, expect, it } from 'vitest';
import type { MeshInfo } from './solver/protocol';
import { AppState } from './state';

const info: MeshInfo = {
  name: 'cube',
  vertices: 8,
  triangles: 12,
  components: 1,
  boundary_loops: 0,
  boundary_edges: 0,
  non_manifold_edges: 0,
  closed: true,
  degenerate_triangles: 0,
  has_uvs: false,
  uv_wedges: 0,
  has_texture: false,
  bbox_min: [0, 0, 0],
  bbox_max: [1, 1, 1],
  diagonal: Math.sqrt(3),
  warnings: [],
};

describe('AppState', () => {
  it('is ready once both sides have finished loading', () => {
    const state = new AppState();
    const source = state.beginLoad('source');
    const target = state.beginLoad('target');
    expect(state.sides.source.status).toBe('loading');
    expect(state.addAsset('source', source, { role: 'body', uri: 'cube.obj', solverId: 1, info })).toBe(true);
    state.finishLoad('source', source);
    expect(state.ready).toBe(false);
    state.finishLoad('target', target);
    expect(state.ready).toBe(true);
    expect(state.sides.source.assets.map((asset) => asset.solverId)).toEqual([1]);
  });

  it('drops results of a load that a newer one replaced', () => {
    const state = new AppState();
    const first = state.beginLoad('target');
    const second = state.beginLoad('target');
    expect(state.addAsset('target', first, { role: 'body', uri: 'a.obj', solverId: 1, info })).toBe(false);
    expect(state.finishLoad('target', first)).toBe(false);
    expect(state.failLoad('target', first, 'late')).toBe(false);
    expect(state.sides.target).toMatchObject({ status: 'loading', assets: [], error: null });
    expect(state.addAsset('target', second, { role: 'body', uri: 'b.obj', solverId: 2, info })).toBe(true);
  });

  it('makes a load in flight stale when the side is cleared', () => {
    const state = new AppState();
    const load = state.beginLoad('source');
    state.clear('source');
    expect(state.sides.source.status).toBe('empty');
    expect(state.finishLoad('source', load)).toBe(false);
    expect(state.sides.source.status).toBe('empty');
  });

  it('records a failure, and tells its listeners of every change', () => {
    const state = new AppState();
    const seen: string[] = [];
    const unsubscribe = state.subscribe((s) => seen.push(s.sides.target.status));
    const load = state.beginLoad('target');
    state.failLoad('target', load, 'spot.obj: bad face');
    expect(state.failed).toBe(true);
    expect(state.sides.target.error).toBe('spot.obj: bad face');
    unsubscribe();
    state.clear('target');
    expect(seen).toEqual(['loading', 'error']);
  });
});
