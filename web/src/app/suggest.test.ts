// The Suggest and Mirror controller with a fake worker: what it asks, the one command it runs, the
// template moved onto another source first, its errors said with nothing changed.
import { afterEach, beforeEach, describe, expect, it, vi } from 'vitest';
import { type Command, applyCommand } from '../job/commands';
import { type Job, type Vec3, emptyJob } from '../job/job';
import { MeshInputError } from '../solver/errors';
import type { SuggestRequest } from '../solver/protocol';
import { type SuggestHost, SuggestController, TEMPLATE_JOB } from './suggest';

const HUMAN = 'assets/human/makehuman_base.obj';
/** The template preset as the app fetches it: two named markers, one loop, on the demo human. */
const TEMPLATE = {
  version: 1,
  source_body: { uri: '../assets/human/makehuman_base.obj' },
  garments: [{ uri: '../assets/garments/shirt.obj' }],
  target_body: { uri: '../assets/quadrupeds/fox/Fox.glb' },
  markers: [
    { name: 'knee l', source: [0.1, 0.5, 0], target: [1, 1, 1] },
    { name: 'knee r', source: [-0.1, 0.5, 0], target: [1, 1, 1] },
  ],
  loops: [{ name: 'waist', source: [[0.1, 1, 0], [0, 1, 0.1], [-0.1, 1, 0]], target: [[1, 1, 1], [2, 2, 2]] }],
};

/** The worker: each `targets` request gets marker k at (k + 1, shift, 0) and loop k's points at (j, shift, 1). */
function fakeWorker(shifts: number[], frames?: unknown) {
  const asked: { suggest: string; job: Record<string, unknown> }[] = [];
  return {
    asked,
    suggest: vi.fn(async (request: SuggestRequest) => {
      const job = JSON.parse(request.jobText) as { markers: { name: string }[]; loops: { name: string; source: Vec3[] }[] };
      asked.push({ suggest: request.suggest, job });
      if (request.suggest === 'frames') return { text: JSON.stringify(frames), ms: 3, coreMs: 2 };
      const shift = shifts[asked.filter((a) => a.suggest === 'targets').length - 1];
      if (shift === undefined) throw new MeshInputError('job.json: the target body is in 2 pieces (the largest holds 50% of the area)', 'job.json');
      const suggested = {
        markers_suggested: job.markers.map((m, k) => ({ index: k, name: m.name, target: [k + 1, shift, 0], confidence: k === 0 ? 0.3 : 0.9, low_confidence: k === 0, rule: 'quadruped' })),
        loops_suggested: job.loops.map((l, k) => ({ index: k, name: l.name, target: l.source.map((_, j) => [j, shift, 1]), confidence: 0.8, low_confidence: false, rule: 'quadruped' })),
        body_plan: 'quadruped',
      };
      return { text: JSON.stringify({ job: '{}', suggested }), ms: 40, coreMs: 30 };
    }),
  };
}

function host(start: Job, overrides: Partial<SuggestHost> = {}) {
  const state = { job: start, executed: [] as Command[], errors: [] as string[] };
  const h: SuggestHost = {
    job: () => state.job,
    baseUri: 'http://app/',
    transferring: () => false,
    execute: (command) => {
      state.executed.push(command);
      state.job = applyCommand(state.job, command);
    },
    localFiles: () => ({}),
    snap: async (_side, p) => [p[0], p[1], p[2] + 0.5],
    diagonal: () => 2,
    showError: (error) => state.errors.push(error instanceof Error ? error.message : String(error)),
    changed: () => {},
    ...overrides,
  };
  return { h, state };
}

const jobOn = (source: string) => emptyJob({ uri: source }, [{ uri: 'assets/garments/shirt.obj' }], { uri: 'lion.obj' });

beforeEach(() => {
  vi.stubGlobal(
    'fetch',
    vi.fn(async (url: string) => {
      expect(url).toBe(new URL(TEMPLATE_JOB, 'http://app/').href);
      return { ok: true, status: 200, text: async () => JSON.stringify(TEMPLATE) };
    }),
  );
});
afterEach(() => {
  vi.unstubAllGlobals();
});

describe('SuggestController.suggest', () => {
  it('asks for what the job lacks and runs the answer as one command, flagging the low ones', async () => {
    const start = jobOn(HUMAN);
    start.markers.push({ name: 'knee r', source: [-0.1, 0.5, 0], target: [7, 7, 7] });
    const worker = fakeWorker([0]);
    const { h, state } = host(start);
    const controller = new SuggestController(h, worker);
    expect(await controller.suggest()).toBe(true);
    expect(worker.asked.map((a) => (a.job.markers as { name: string }[]).map((m) => m.name))).toEqual([['knee l']]);
    expect(state.executed).toHaveLength(1);
    expect(state.job.markers.map((m) => [m.name, m.target])).toEqual([['knee r', [7, 7, 7]], ['knee l', [1, 0, 0]]]);
    expect(controller.marks.toCheck(state.job).map((e) => e.name)).toEqual(['knee l']);
    expect(controller.state).toBe('done');
    expect(controller.note).toMatch(/^Suggested 1 marker and 1 loop on the target \(quadruped rule\) in 0\.0 s; 1 to check \(below 0\.5\)\. Your own markers and loops were kept\.$/);
    expect(await controller.suggest()).toBe(true);
    expect(controller.note).toMatch(/^Nothing to suggest/);
    expect(state.executed).toHaveLength(1);
  });

  it("moves the demo human's set onto another source body first, and uses it from there", async () => {
    const worker = fakeWorker([5, 0]);
    const { h, state } = host(jobOn('my-human.obj'));
    expect(await new SuggestController(h, worker).suggest()).toBe(true);
    const [first, second] = worker.asked;
    expect(first?.job.source_body).toEqual({ uri: HUMAN });
    expect(first?.job.target_body).toEqual({ uri: 'my-human.obj' });
    expect(second?.job.source_body).toEqual({ uri: 'my-human.obj' });
    expect(second?.job.target_body).toEqual({ uri: 'lion.obj' });
    // the sources are where the first suggestion put the template on the user's body
    expect((second?.job.markers as { source: Vec3 }[]).map((m) => m.source)).toEqual([[1, 5, 0], [2, 5, 0]]);
    expect(state.job.markers.map((m) => [m.source, m.target])).toEqual([[[1, 5, 0], [1, 0, 0]], [[2, 5, 0], [2, 0, 0]]]);
    expect(state.job.loops[0]?.source).toEqual([[0, 5, 1], [1, 5, 1], [2, 5, 1]]);
  });

  it('says what failed, naming the body, and changes nothing', async () => {
    const onOther = host(jobOn('my-human.obj'));
    expect(await new SuggestController(onOther.h, fakeWorker([])).suggest()).toBe(false);
    expect(onOther.state.errors).toEqual([
      "Cannot suggest: the demo human's markers could not be placed on your source body my-human.obj first (the target body is in 2 pieces (the largest holds 50% of the area))",
    ]);
    expect(onOther.state.executed).toEqual([]);
    const onDemo = host(jobOn(HUMAN));
    const controller = new SuggestController(onDemo.h, fakeWorker([]));
    expect(await controller.suggest()).toBe(false);
    expect(onDemo.state.errors).toEqual(['Cannot suggest: the target body is in 2 pieces (the largest holds 50% of the area)']);
    expect(controller.state).toBe('failed');
  });

  it('replace: clears the old markers and loops and suggests the whole set, in one undo step', async () => {
    const start = jobOn(HUMAN);
    start.markers.push({ name: 'knee l', source: [0.1, 0.5, 0], target: [7, 7, 7] }, { name: 'marker 2', source: [0, 0, 0], target: [1, 1, 1] });
    const { h, state } = host(start);
    expect(await new SuggestController(h, fakeWorker([0])).suggest(true)).toBe(true);
    expect(state.executed).toHaveLength(1);
    expect(state.job.markers.map((m) => m.name)).toEqual(['knee l', 'knee r']);
    expect(state.job.markers[0]?.target).toEqual([1, 0, 0]);
    const command = state.executed[0] as Command & { label: string };
    expect(command.label).toBe('replace the markers and loops: suggest 2 markers and 1 loop');
  });

  it('does not start during a transfer (it would cancel it)', async () => {
    const worker = fakeWorker([0]);
    const { h, state } = host(jobOn(HUMAN), { transferring: () => true });
    expect(await new SuggestController(h, worker).suggest()).toBe(false);
    expect(worker.suggest).not.toHaveBeenCalled();
    expect(state.errors).toEqual(['Cannot suggest while the transfer runs: wait for it or cancel it']);
  });
});

describe('SuggestController.mirror', () => {
  const frames = {
    source: { plan: 'biped', origin: [0, 0, 0], left: [1, 0, 0], up: [0, 1, 0], forward: [0, 0, 1], symmetry_error: 0.001, confidence: 1 },
    target: { plan: 'quadruped', origin: [0.5, 0, 0], left: [1, 0, 0], up: [0, 1, 0], forward: [0, 0, 1], symmetry_error: 0.001, confidence: 1 },
  };

  it("moves the partner's target to the snapped mirror, and asks for the planes once", async () => {
    const start = jobOn(HUMAN);
    start.markers.push({ name: 'knee l', source: [0.1, 0.5, 0], target: [2, 1, 1] }, { name: 'knee r', source: [-0.1, 0.5, 0], target: [0, 0, 0] });
    const worker = fakeWorker([], frames);
    const { h, state } = host(start);
    const controller = new SuggestController(h, worker);
    expect(await controller.mirror(0)).toBe(true);
    expect(state.executed).toEqual([{ type: 'marker.move', index: 1, side: 'target', from: [0, 0, 0], to: [-1, 1, 1.5] }]);
    expect(controller.note).toBe('Mirrored knee l onto knee r');
    expect(await controller.mirror(1)).toBe(true);
    expect(worker.asked.filter((a) => a.suggest === 'frames')).toHaveLength(1);
  });

  it("mirrors a loop's left points onto its right partners, snapped, as one undo step", async () => {
    const start = jobOn(HUMAN);
    start.loops.push({ name: 'waist', source: [[0, 0, 0], [1, 1, 1]], target: [[2, 0, 0], [0.5, 0, 1], [-0.4, 0, 0.1], [0.5, 0, -1]] });
    const { h, state } = host(start);
    const controller = new SuggestController(h, fakeWorker([], frames));
    expect(await controller.mirrorLoop(0, 'left')).toBe(true);
    expect(state.executed).toEqual([
      { type: 'batch', label: 'mirror loop "waist"', commands: [{ type: 'loop.point.move', index: 0, side: 'target', at: 2, from: [-0.4, 0, 0.1], to: [-1, 0, 0.5] }] },
    ]);
    expect(controller.note).toBe("Mirrored loop waist: 1 point on the body's right moved onto the mirror images of the left");
    expect(await controller.mirrorLoop(0, 'right')).toBe(true);
    expect(state.errors).toEqual([]);
    const lopsided = host({ ...start, loops: [{ name: 'hips', source: [], target: [[2, 0, 0], [1, 0, 1]] }] });
    expect(await new SuggestController(lopsided.h, fakeWorker([], frames)).mirrorLoop(0, 'left')).toBe(false);
    expect(lopsided.state.errors).toEqual(["Cannot mirror: loop \"hips\" has no target points on both the body's left and its right: nothing to mirror onto"]);
  });

  it('refuses a target without a plane, naming why', async () => {
    const start = jobOn(HUMAN);
    start.markers.push({ name: 'knee l', source: [0.1, 0.5, 0], target: [2, 1, 1] });
    const { h, state } = host(start);
    const why = 'the target body is in 2 pieces (the largest holds 50% of the area): suggestion needs one connected body';
    const controller = new SuggestController(h, fakeWorker([], { source: frames.source, target: { error: why } }));
    expect(await controller.mirror(0)).toBe(false);
    expect(state.errors).toEqual([`Cannot mirror: ${why}`]);
    expect(state.executed).toEqual([]);
  });
});
