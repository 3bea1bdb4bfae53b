import { describe, expect, it } from 'vitest';
import { advanceStages, plannedStages, progressSummary, stageOfLine } from './progress';

describe('transfer progress', () => {
  it("reads the solver's progress lines", () => {
    expect(stageOfLine('scale: measuring loops')).toEqual({ key: 'scale', label: 'scale' });
    expect(stageOfLine("correspondence: deforming the source body into the target's shape")).toMatchObject({ key: 'correspondence' });
    expect(stageOfLine('garment 2 of 3 (pants): fitting')).toEqual({ key: 'garment 2 fitting', label: 'pants: fitting' });
    expect(stageOfLine('done')).toBe('done');
    expect(stageOfLine('something without a stage')).toBeNull();
  });

  it('runs one stage at a time and times each one', () => {
    let stages = plannedStages(['shirt']);
    expect(stages.map((s) => s.key)).toEqual(['load', 'scale', 'correspondence', 'garment 1 shape transfer', 'garment 1 fitting']);
    stages = advanceStages(stages, 'load: fetching', 0);
    stages = advanceStages(stages, 'scale: measuring loops', 120);
    stages = advanceStages(stages, 'correspondence: deforming', 300);
    expect(stages.map((s) => s.state)).toEqual(['done', 'done', 'running', 'pending', 'pending']);
    expect(stages[1]?.durationMs).toBe(180);
    stages = advanceStages(stages, 'no stage here', 310);
    expect(stages).toHaveLength(5);
    stages = advanceStages(stages, 'garment 1 of 1 (shirt): shape transfer', 3900);
    stages = advanceStages(stages, 'garment 1 of 1 (shirt): fitting', 3950);
    // a stage the plan does not know is shown where it happens
    stages = advanceStages(stages, 'garment 1 of 1 (shirt): texture', 3980);
    expect(stages.map((s) => s.key).at(-1)).toBe('garment 1 texture');
    expect(stages.at(-1)?.state).toBe('running');
    stages = advanceStages(stages, 'done', 4000);
    expect(stages.every((s) => s.state === 'done')).toBe(true);
    expect(stages[2]?.durationMs).toBe(3600);
  });
});

describe('progressSummary', () => {
  it('names the stage under way, k of n, and the share of stages done', () => {
    let stages = plannedStages(['shirt']);
    expect(progressSummary(stages)).toEqual({ text: 'Transferring: starting', share: 0 });
    stages = advanceStages(stages, 'load: fetching the meshes', 0);
    stages = advanceStages(stages, 'scale: measuring', 10);
    stages = advanceStages(stages, 'correspondence: step 1', 20);
    expect(progressSummary(stages)).toEqual({ text: 'Transferring: correspondence (3 of 5)', share: 2 / 5 });
    expect(progressSummary(advanceStages(stages, 'done', 30))).toEqual({ text: 'Transferring: showing the result', share: 1 });
  });
});
