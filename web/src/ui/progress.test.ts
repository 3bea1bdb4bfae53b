import { describe, expect, it } from 'vitest';
import { advanceStages, plannedStages, stageOfLine } from './progress';

describe('transfer progress', () => {
  it("reads the solver's progress lines", () => {
    expect(stageOfLine('scale: measuring loops')).toBe('scale');
    expect(stageOfLine("correspondence: deforming the source body into the target's shape")).toBe('correspondence');
    expect(stageOfLine('garment 2 of 3 (pants): fitting')).toBe('garment 2 fitting');
    expect(stageOfLine('done')).toBe('done');
    expect(stageOfLine('something new')).toBeNull();
  });

  it('runs one stage at a time and times each one', () => {
    let stages = plannedStages(['shirt']);
    expect(stages.map((s) => s.key)).toEqual(['load', 'scale', 'correspondence', 'garment 1 shape transfer', 'garment 1 fitting']);
    stages = advanceStages(stages, 'load: fetching', 0);
    stages = advanceStages(stages, 'scale: measuring loops', 120);
    stages = advanceStages(stages, 'correspondence: deforming', 300);
    expect(stages.map((s) => s.state)).toEqual(['done', 'done', 'running', 'pending', 'pending']);
    expect(stages[1]?.durationMs).toBe(180);
    stages = advanceStages(stages, 'unknown line', 310);
    stages = advanceStages(stages, 'done', 4000);
    expect(stages.every((s) => s.state === 'done')).toBe(true);
    expect(stages[2]?.durationMs).toBe(3700);
  });
});
