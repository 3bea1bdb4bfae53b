import { describe, expect, it } from 'vitest';
import type { Command } from './commands';
import { JobHistory, MAX_UNDO_STEPS } from './history';
import type { Job, MarkerPair } from './job';

const job: Job = {
  version: 1,
  source_body: { uri: 'a.obj' },
  garments: [{ uri: 'g.obj' }],
  target_body: { uri: 'b.obj' },
  markers: [],
  loops: [],
  texture_weights: [],
} as unknown as Job;

const marker = (k: number): MarkerPair => ({ source: [k, 0, 0], target: [0, k, 0] });
const add = (k: number): Command => ({ type: 'marker.add', index: k, marker: marker(k) });

describe('JobHistory', () => {
  it(`keeps at most ${MAX_UNDO_STEPS} undo steps, dropping the oldest`, () => {
    const history = new JobHistory(job);
    for (let k = 0; k < MAX_UNDO_STEPS + 5; k++) history.execute(add(k));
    expect(history.steps().done.length).toBe(MAX_UNDO_STEPS);
    while (history.undo());
    expect(history.job.markers.length).toBe(5);
  });

  it("adopts saved steps that are the job's, so undo and redo go on after a reload", () => {
    const before = new JobHistory(job);
    for (let k = 0; k < 3; k++) before.execute(add(k));
    before.undo();
    const reloaded = new JobHistory(before.job);
    expect(reloaded.adoptSteps(JSON.parse(JSON.stringify(before.steps())))).toBe(true);
    expect(reloaded.canUndo && reloaded.canRedo).toBe(true);
    reloaded.redo();
    expect(reloaded.job.markers.length).toBe(3);
    while (reloaded.undo());
    expect(reloaded.job.markers.length).toBe(0);
  });

  it("refuses steps that are not the job's and keeps its own", () => {
    const history = new JobHistory(job);
    history.execute(add(0));
    // steps that say marker 2 was added, on a job with one marker
    expect(history.adoptSteps({ done: [add(0), add(1)], undone: [] })).toBe(false);
    expect(history.steps().done.length).toBe(1);
    // a redo that cannot apply
    expect(history.adoptSteps({ done: [add(0)], undone: [{ type: 'marker.delete', index: 7, marker: marker(7) }] })).toBe(false);
  });
});
