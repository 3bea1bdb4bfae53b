import { describe, expect, it } from 'vitest';
import type { MeshInfo } from '../solver/protocol';
import { figureRows } from './figures';

describe('figureRows', () => {
  it('formats the figures for reading', () => {
    const info: MeshInfo = {
      name: 'makehuman_base',
      vertices: 13380,
      triangles: 26756,
      components: 1,
      boundary_loops: 0,
      boundary_edges: 0,
      non_manifold_edges: 0,
      closed: true,
      degenerate_triangles: 0,
      has_uvs: true,
      uv_wedges: 14517,
      has_texture: false,
      bbox_min: [-4.9627, -8.1676, -1.0154],
      bbox_max: [4.9627, 8.4913, 3.2147],
      diagonal: 18.56,
      warnings: [],
    };
    const rows = Object.fromEntries(figureRows(info));
    expect(rows.vertices).toBe('13,380');
    expect(rows.triangles).toBe('26,756');
    expect(rows.closed).toBe('yes');
    expect(rows.UVs).toBe('14,517 wedges');
    expect(rows['size (x × y × z)']).toBe('9.925 × 16.66 × 4.23');
    expect(rows.diagonal).toBe('18.56');
    expect(rows['texture in file']).toBe('no');
    expect(rows['degenerate triangles']).toBe('0');
    expect(Object.fromEntries(figureRows({ ...info, has_uvs: false, closed: false })).UVs).toBe('none');
  });
});
