// A user seam as the pattern will cut it: its points (garment vertices) joined by the shortest path
// along the garment's edges, as `pattern/user_seams.rs` joins them, so the line drawn on the garment
// is the cut and not a chord under its surface. On the drawn geometry: render vertices are welded to
// the solver's vertices by `renderToVertex` (one render vertex per UV wedge).
import type { Vec3 } from '../job/job';

export interface GarmentGeometry {
  /** #R x 3 render positions. */
  positions: ArrayLike<number>;
  /** #T x 3 render vertex indices. */
  indices: ArrayLike<number>;
  /** Per render vertex, its solver vertex. */
  renderToVertex: ArrayLike<number>;
}

/** The edge graph of a garment, built once and asked for many seams. */
export class SeamPaths {
  private readonly positions: Vec3[] = [];
  private readonly neighbours: { to: number; length: number }[][] = [];

  constructor(geometry: GarmentGeometry) {
    // a loop, not Math.max(...): a big garment's vertices are too many arguments
    let count = 0;
    for (let r = 0; r < geometry.renderToVertex.length; r++) count = Math.max(count, (geometry.renderToVertex[r] as number) + 1);
    for (let r = 0; r < geometry.renderToVertex.length; r++) {
      const v = geometry.renderToVertex[r] as number;
      this.positions[v] ??= [geometry.positions[3 * r] as number, geometry.positions[3 * r + 1] as number, geometry.positions[3 * r + 2] as number];
    }
    for (let v = 0; v < count; v++) this.neighbours.push([]);
    const seen = new Set<number>();
    for (let t = 0; t + 2 < geometry.indices.length; t += 3) {
      for (let k = 0; k < 3; k++) {
        const a = geometry.renderToVertex[geometry.indices[t + k] as number] as number;
        const b = geometry.renderToVertex[geometry.indices[t + ((k + 1) % 3)] as number] as number;
        const key = Math.min(a, b) * count + Math.max(a, b);
        if (a === b || seen.has(key)) continue;
        seen.add(key);
        const length = distance(this.positions[a] as Vec3, this.positions[b] as Vec3);
        (this.neighbours[a] as { to: number; length: number }[]).push({ to: b, length });
        (this.neighbours[b] as { to: number; length: number }[]).push({ to: a, length });
      }
    }
  }

  /** The nearest vertex to `point`. */
  nearest(point: Vec3): number {
    let best = 0;
    let bestDistance = Infinity;
    for (const [v, p] of this.positions.entries()) {
      if (!p) continue;
      const d = distance(p, point);
      if (d < bestDistance) [best, bestDistance] = [v, d];
    }
    return best;
  }

  /** `points` joined by shortest edge paths: the positions along them (the points themselves where
   * two are on pieces no path joins). */
  polyline(points: readonly Vec3[]): Vec3[] {
    const snapped = points.map((p) => this.nearest(p));
    const out: Vec3[] = [];
    for (let k = 0; k < snapped.length; k++) {
      const here = snapped[k] as number;
      if (k === 0) {
        out.push(this.positions[here] as Vec3);
        continue;
      }
      const path = this.shortest(snapped[k - 1] as number, here) ?? [here];
      for (const v of path.slice(path[0] === snapped[k - 1] ? 1 : 0)) out.push(this.positions[v] as Vec3);
    }
    return out;
  }

  /** Dijkstra from `from` to `to`: the vertices on the way, both ends included, or null. */
  private shortest(from: number, to: number): number[] | null {
    const dist = new Float64Array(this.neighbours.length).fill(Infinity);
    const previous = new Int32Array(this.neighbours.length).fill(-1);
    dist[from] = 0;
    const heap: [number, number][] = [[0, from]];
    while (heap.length > 0) {
      const [d, v] = pop(heap);
      if (d > (dist[v] as number)) continue;
      if (v === to) {
        const path = [to];
        while (path[path.length - 1] !== from) path.push(previous[path[path.length - 1] as number] as number);
        return path.reverse();
      }
      for (const { to: w, length } of this.neighbours[v] ?? []) {
        const through = d + length;
        if (through < (dist[w] as number)) {
          dist[w] = through;
          previous[w] = v;
          push(heap, [through, w]);
        }
      }
    }
    return null;
  }
}

function distance(a: Vec3, b: Vec3): number {
  return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

function push(heap: [number, number][], item: [number, number]): void {
  heap.push(item);
  let k = heap.length - 1;
  while (k > 0) {
    const parent = (k - 1) >> 1;
    if ((heap[parent] as [number, number])[0] <= item[0]) break;
    heap[k] = heap[parent] as [number, number];
    k = parent;
  }
  heap[k] = item;
}

function pop(heap: [number, number][]): [number, number] {
  const top = heap[0] as [number, number];
  const last = heap.pop() as [number, number];
  if (heap.length > 0) {
    let k = 0;
    for (;;) {
      const left = 2 * k + 1;
      if (left >= heap.length) break;
      const right = left + 1;
      const child = right < heap.length && (heap[right] as [number, number])[0] < (heap[left] as [number, number])[0] ? right : left;
      if ((heap[child] as [number, number])[0] >= last[0]) break;
      heap[k] = heap[child] as [number, number];
      k = child;
    }
    heap[k] = last;
  }
  return top;
}
