import { describe, expect, it } from 'vitest';
import { JobHistory } from './history';
import { type Job, type Vec3, emptyJob } from './job';
import { type Plane, loopMirrorCommand, mirrorCommand, mirrorPoint, partnerName, planLoopMirror, planMirror, planeDistance } from './mirror';

const close = (a: Vec3, b: Vec3) => a.forEach((x, k) => expect(x).toBeCloseTo(b[k] as number, 12));

/** A plane through (1, 2, 3) with normal (1, 1, 0) / sqrt 2. */
const tilted: Plane = { origin: [1, 2, 3], normal: [Math.SQRT1_2, Math.SQRT1_2, 0] };
const yz: Plane = { origin: [0, 0, 0], normal: [1, 0, 0] };

describe('mirrorPoint', () => {
  it('reflects across the plane: twice is the identity, the distance changes sign, the plane stays put', () => {
    const p: Vec3 = [4, -1, 7];
    const m = mirrorPoint(p, tilted);
    close(mirrorPoint(m, tilted), p);
    expect(planeDistance(m, tilted)).toBeCloseTo(-planeDistance(p, tilted), 12);
    const midpoint: Vec3 = [(p[0] + m[0]) / 2, (p[1] + m[1]) / 2, (p[2] + m[2]) / 2];
    expect(planeDistance(midpoint, tilted)).toBeCloseTo(0, 12);
    // the move is along the normal only
    const d: Vec3 = [m[0] - p[0], m[1] - p[1], m[2] - p[2]];
    expect(d[0] * -Math.SQRT1_2 + d[1] * Math.SQRT1_2).toBeCloseTo(0, 12);
    expect(d[2]).toBeCloseTo(0, 12);
    close(mirrorPoint([1, 2, 3], tilted), [1, 2, 3]);
  });
});

describe('partnerName', () => {
  it('swaps the side suffix of the template names and leaves other names alone', () => {
    expect(partnerName('knee l')).toBe('knee r');
    expect(partnerName('upper arm r')).toBe('upper arm l');
    expect(partnerName('nose')).toBeNull();
    expect(partnerName('marker 3')).toBeNull();
    expect(partnerName(undefined)).toBeNull();
  });
});

function job(): Job {
  const j = emptyJob({ uri: 'human.obj' }, [{ uri: 'shirt.obj' }], { uri: 'cow.obj' });
  j.markers.push(
    { name: 'knee l', source: [0.1, 0.5, 0], target: [0.3, 0.2, 1] },
    { name: 'knee r', source: [-0.1, 0.5, 0], target: [-0.25, 0.22, 1.1] },
    { name: 'nose', source: [0, 1.6, 0.1], target: [0.001, 0.9, 2] },
    { name: 'hand l', source: [0.4, 0.9, 0], target: [0.2, 0.05, 1.8] },
    { source: [0.2, 1, 0], target: [0.3, 0.6, 1] },
  );
  return j;
}

describe('planMirror', () => {
  it("moves a side marker's partner onto its mirror, as one undo step", () => {
    const start = job();
    const plan = planMirror(start, 0, yz, yz, 2);
    expect(plan).toEqual({ kind: 'move', index: 1, from: [-0.25, 0.22, 1.1], to: [-0.3, 0.2, 1], name: 'knee r' });
    const history = new JobHistory(start);
    history.execute(mirrorCommand(start, plan));
    expect(history.job.markers[1]?.target).toEqual([-0.3, 0.2, 1]);
    expect(history.job.markers[1]?.source).toEqual([-0.1, 0.5, 0]);
    history.undo();
    expect(history.job).toEqual(start);
  });

  it('adds the partner when the job has none: the source across the source plane, the target across the target plane', () => {
    const start = job();
    const source: Plane = { origin: [0.05, 0, 0], normal: [1, 0, 0] };
    const plan = planMirror(start, 3, yz, source, 2);
    expect(plan.kind).toBe('add');
    if (plan.kind !== 'add') return;
    expect(plan.marker.name).toBe('hand r');
    close(plan.marker.source, [-0.3, 0.9, 0]);
    close(plan.marker.target, [-0.2, 0.05, 1.8]);
    const command = mirrorCommand(start, plan);
    expect(command).toEqual({ type: 'marker.add', index: 5, marker: plan.marker });
  });

  it('copies an unnamed marker off the plane as a new pair, and refuses one on the plane or without a source plane', () => {
    const start = job();
    const plan = planMirror(start, 4, yz, yz, 2);
    expect(plan.kind === 'add' && plan.marker.name).toBe('marker 5 mirrored');
    expect(() => planMirror(start, 2, yz, yz, 2)).toThrow(/nose sits on the target's symmetry plane/);
    expect(() => planMirror(start, 3, yz, null, 2)).toThrow(/source body has no symmetry plane/);
    expect(() => planMirror(start, 9, yz, yz, 2)).toThrow(RangeError);
  });
});

describe('planLoopMirror', () => {
  // a waist loop round x = 0 (the normal +x: the body's left), its right side off by a little
  const loop: Vec3[] = [
    [1, 0, 0.1],
    [0.7, 0, 0.8],
    [0, 0, 1],
    [-0.6, 0.1, 0.9],
    [-1.2, 0, 0],
    [0.01, 0, -1],
  ];

  it("moves each left point's nearest right partner onto its mirror; points on the plane stay; one undo step", () => {
    const moves = planLoopMirror(loop, yz, 'left', 0.05);
    expect(moves).toEqual([
      { at: 4, from: [-1.2, 0, 0], to: [-1, 0, 0.1] },
      { at: 3, from: [-0.6, 0.1, 0.9], to: [-0.7, 0, 0.8] },
    ]);
    const start = emptyJob({ uri: 'h.obj' }, [{ uri: 's.obj' }], { uri: 'c.obj' });
    start.loops.push({ name: 'waist', source: [[0, 0, 0], [1, 1, 1]], target: loop });
    const history = new JobHistory(start);
    history.execute(loopMirrorCommand(0, 'waist', moves));
    expect(history.job.loops[0]?.target).toEqual([loop[0], loop[1], loop[2], [-0.7, 0, 0.8], [-1, 0, 0.1], loop[5]]);
    expect(history.undoLabel).toBe('mirror loop "waist"');
    history.undo();
    expect(history.job).toEqual(start);
  });

  it('mirrors the other way, and does nothing where a side is empty', () => {
    const back = planLoopMirror(loop, yz, 'right', 0.05);
    expect(back.map((m) => m.at)).toEqual([1, 0]);
    close(back[0]?.to as Vec3, [0.6, 0.1, 0.9]);
    expect(planLoopMirror([[1, 0, 0], [0.5, 0, 1], [0, 0, -1]], yz, 'left', 0.05)).toEqual([]);
  });
});
