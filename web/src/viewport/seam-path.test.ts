import { describe, expect, it } from 'vitest';
import { SeamPaths } from './seam-path';

/** An n x n grid of unit cells on z = 0, split by its diagonals, with every vertex drawn twice (two
 * render vertices, one solver vertex each), as a garment's UV wedges are. */
function grid(n: number) {
  const positions: number[] = [];
  const renderToVertex: number[] = [];
  for (let j = 0; j <= n; j++) for (let i = 0; i <= n; i++) positions.push(i, j, 0);
  const count = (n + 1) * (n + 1);
  for (let v = 0; v < count; v++) renderToVertex.push(v);
  // the copies: render vertex count + v is vertex v again
  positions.push(...positions.slice());
  for (let v = 0; v < count; v++) renderToVertex.push(v);
  const indices: number[] = [];
  const at = (i: number, j: number, copy: boolean) => i + j * (n + 1) + (copy ? count : 0);
  for (let j = 0; j < n; j++) {
    for (let i = 0; i < n; i++) {
      const copy = i >= n / 2;
      indices.push(at(i, j, copy), at(i + 1, j, copy), at(i + 1, j + 1, copy), at(i, j, copy), at(i + 1, j + 1, copy), at(i, j + 1, copy));
    }
  }
  return { positions: Float32Array.from(positions), indices: Uint32Array.from(indices), renderToVertex: Uint32Array.from(renderToVertex) };
}

describe('SeamPaths', () => {
  it('joins the points by the shortest edge path, across the drawn copies of a vertex', () => {
    const paths = new SeamPaths(grid(4));
    expect(paths.polyline([[0, 2, 0], [4, 2, 0]])).toEqual([[0, 2, 0], [1, 2, 0], [2, 2, 0], [3, 2, 0], [4, 2, 0]]);
    // along the diagonals where they are shorter
    expect(paths.polyline([[0, 0, 0], [2, 2, 0], [2, 4, 0]])).toEqual([[0, 0, 0], [1, 1, 0], [2, 2, 0], [2, 3, 0], [2, 4, 0]]);
    // a point off a vertex snaps to the nearest
    expect(paths.polyline([[0.1, -0.2, 0], [1.1, 0.1, 0]])).toEqual([[0, 0, 0], [1, 0, 0]]);
  });
});
