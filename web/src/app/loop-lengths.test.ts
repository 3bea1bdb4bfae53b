import { describe, expect, it } from 'vitest';
import type { Job, Vec3 } from '../job/job';
import type { LoopMeasurement } from '../solver/protocol';
import { LoopLengths } from './loop-lengths';

/** A solver that answers each request when told to, recording what was asked. */
function fakeSolver() {
  const asked: string[] = [];
  const pending: (() => void)[] = [];
  const answer = (length: number): Promise<LoopMeasurement> => new Promise((resolve) => pending.push(() => resolve({ length, path: [0, 0, 0], points: [] })));
  return {
    asked,
    pending,
    measureLoop(id: number, name: string, points: Vec3[]) {
      asked.push(`measure ${id} ${name} ${points.length}`);
      return answer(points.length);
    },
    moveLoopPoint(id: number, index: number, point: Vec3) {
      asked.push(`move ${id} ${index} ${point.join(',')}`);
      return answer(100 + point[0]);
    },
  };
}

const job = {
  loops: [{ name: 'chest', source: [[0, 0, 0], [1, 0, 0], [0, 1, 0]] as Vec3[], target: [[0, 0, 0], [1, 0, 0]] as Vec3[] }],
} as unknown as Job;

async function settle(solver: ReturnType<typeof fakeSolver>) {
  while (solver.pending.length) {
    solver.pending.shift()?.();
    await new Promise((resolve) => setTimeout(resolve, 0));
  }
}

describe('LoopLengths', () => {
  it('measures each loop side once, pending until the solver answers, again only when its points change', async () => {
    const solver = fakeSolver();
    const changed: string[] = [];
    const lengths = new LoopLengths({ job: () => job, bodySolverId: (side) => (side === 'source' ? 1 : 2), solver, measured: (side) => changed.push(side) });
    lengths.measureAll();
    expect(solver.asked).toEqual(['measure 1 chest 3', 'measure 2 chest 2']);
    expect(lengths.measurement(0, 'source')).toEqual({ length: null, error: null, pending: true });
    await settle(solver);
    expect(lengths.measurement(0, 'source')).toEqual({ length: 3, error: null, pending: false });
    expect(changed.sort()).toEqual(['source', 'target']);
    lengths.measureAll();
    expect(solver.asked.length).toBe(2);
  });

  it('re-measures a dragged point live, one request at a time, the latest position waiting', async () => {
    const solver = fakeSolver();
    const lengths = new LoopLengths({ job: () => job, bodySolverId: () => 1, solver, measured: () => {} });
    lengths.preview(0, 'source', 1, [5, 0, 0]);
    lengths.preview(0, 'source', 1, [6, 0, 0]);
    lengths.preview(0, 'source', 1, [7, 0, 0]);
    expect(lengths.pointsOf(0, 'source')[1]).toEqual([7, 0, 0]);
    await settle(solver);
    // primed with the loop as it was, the first move, then only the latest of the waiting ones
    expect(solver.asked).toEqual(['measure 1 chest 3', 'move 1 1 5,0,0', 'move 1 1 7,0,0']);
    expect(lengths.measurement(0, 'source')).toEqual({ length: 107, error: null, pending: false });
    lengths.endPreview();
    expect(lengths.pointsOf(0, 'source')[1]).toEqual([1, 0, 0]);
  });
});
