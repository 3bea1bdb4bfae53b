import { describe, expect, it } from 'vitest';
import { inverse } from './commands';
import { JobHistory } from './history';
import { type Job, emptyJob } from './job';
import { type SuggestTemplate, type SuggestedReport, SuggestionMarks, checkLine, planSuggestion, suggestionCommand } from './suggestions';

const template: SuggestTemplate = {
  sourceUri: 'human.obj',
  markers: [
    { name: 'nose', source: [0, 1, 0.1] },
    { name: 'knee l', source: [0.1, 0.5, 0] },
    { name: 'knee r', source: [-0.1, 0.5, 0] },
  ],
  loops: [
    { name: 'waist', source: [[0.1, 1, 0], [0, 1, 0.1], [-0.1, 1, 0]] },
    { name: 'neck', source: [[0.05, 1.5, 0], [0, 1.5, 0.05], [-0.05, 1.5, 0]] },
  ],
};

function job(): Job {
  return emptyJob({ uri: 'human.obj' }, [{ uri: 'shirt.obj', texture: 'checker' }], { uri: 'zoo.obj' });
}

/** The solver's answer to `plan`: marker k at (k, 0, 0), loop k's points at (k, j, 0), confidences given. */
function answer(markers: number, loops: number[], confidences: number[]): SuggestedReport {
  let c = 0;
  const entry = (index: number, name: string, target: unknown) => {
    const confidence = confidences[c++] ?? 1;
    return { index, name, target: target as [number, number, number], confidence, low_confidence: confidence < 0.5, rule: 'quadruped' };
  };
  return {
    markers_suggested: Array.from({ length: markers }, (_, k) => entry(k, `m${k}`, [k, 0, 0])),
    loops_suggested: loops.map((points, k) => entry(k, `l${k}`, Array.from({ length: points }, (_, j) => [k, j, 0]))),
    body_plan: 'quadruped',
  };
}

describe('planSuggestion', () => {
  it('asks for every template marker and loop of an empty job, with no target, and only the meshes beside them', () => {
    const plan = planSuggestion(job(), template);
    expect(plan).not.toBeNull();
    expect(plan?.markers.map((m) => m.name)).toEqual(['nose', 'knee l', 'knee r']);
    expect(plan?.loops.map((l) => [l.name, l.fill])).toEqual([['waist', null], ['neck', null]]);
    const request = plan?.request as { markers: Record<string, unknown>[]; loops: Record<string, unknown>[]; target_body: unknown };
    expect(request.target_body).toEqual({ uri: 'zoo.obj' });
    for (const entry of [...request.markers, ...request.loops]) expect(entry).not.toHaveProperty('target');
    expect(Object.keys(plan?.request ?? {})).toEqual(['version', 'source_body', 'garments', 'target_body', 'markers', 'loops']);
  });

  it('keeps what the user placed: a named marker is not asked for again, a drawn loop neither, a source-only loop is filled', () => {
    const start = job();
    start.markers.push({ name: 'knee l', source: [0.1, 0.5, 0], target: [5, 5, 5] }, { name: 'marker 2', source: [1, 1, 1], target: [2, 2, 2] });
    start.loops.push(
      { name: 'neck', source: [[0, 1.5, 0], [0, 1.5, 1]], target: [[9, 9, 9], [8, 8, 8]] },
      { name: 'chest', source: [[0, 1.2, 0], [0, 1.2, 1], [1, 1.2, 0]], target: [] },
      { name: 'calf', source: [[0, 0.2, 0], [0, 0.2, 1]], target: [] },
    );
    const plan = planSuggestion(start, template);
    expect(plan?.markers.map((m) => m.name)).toEqual(['nose', 'knee r']);
    expect(plan?.loops.map((l) => [l.name, l.fill])).toEqual([['chest', 1], ['waist', null]]);
    expect(plan?.skipped).toEqual([expect.stringContaining('loop "calf"')]);
  });

  it('is null when the job lacks nothing', () => {
    const full = job();
    for (const m of template.markers) full.markers.push({ ...m, target: [0, 0, 0] });
    for (const l of template.loops) full.loops.push({ ...l, target: [[0, 0, 0], [1, 1, 1]] });
    expect(planSuggestion(full, template)).toBeNull();
  });
});

describe('suggestionCommand', () => {
  it('adds the suggestions as one undo step that leaves the hand-placed ones alone; undo restores the job', () => {
    const start = job();
    start.markers.push({ name: 'knee l', source: [0.1, 0.5, 0], target: [5, 5, 5] });
    start.loops.push({ name: 'chest', source: [[0, 1.2, 0], [0, 1.2, 1]], target: [] });
    const plan = planSuggestion(start, template);
    if (!plan) throw new Error('a plan');
    const { command, placed } = suggestionCommand(start, plan, answer(2, [4, 3, 3], [0.9, 0.31, 0.8, 0.2, 0.7]));
    const history = new JobHistory(start);
    history.execute(command);
    const after = history.job;
    expect(after.markers.map((m) => m.name)).toEqual(['knee l', 'nose', 'knee r']);
    expect(after.markers[0]).toEqual(start.markers[0]);
    expect(after.markers[1]).toEqual({ name: 'nose', source: [0, 1, 0.1], target: [0, 0, 0] });
    expect(after.markers[2]?.target).toEqual([1, 0, 0]);
    expect(after.loops.map((l) => [l.name, l.source.length, l.target.length])).toEqual([['chest', 2, 4], ['waist', 3, 3], ['neck', 3, 3]]);
    expect(placed.map((p) => [p.kind, p.name, p.low])).toEqual([
      ['marker', 'nose', false],
      ['marker', 'knee r', true],
      ['loop', 'chest', false],
      ['loop', 'waist', true],
      ['loop', 'neck', false],
    ]);
    expect(history.undoLabel).toBe('suggest 2 markers and 3 loops');
    history.undo();
    expect(history.job).toEqual(start);
    expect(history.canUndo).toBe(false);
    expect(inverse(inverse(command))).toEqual(command);
  });

  it('refuses an answer that does not match the question', () => {
    const plan = planSuggestion(job(), template);
    if (!plan) throw new Error('a plan');
    expect(() => suggestionCommand(job(), plan, answer(2, [3, 3], []))).toThrow(/suggested 2 markers and 2 loops for the 3 and 2 asked/);
    const bad = answer(3, [3, 3], []);
    (bad.loops_suggested as { target: unknown }[])[0] = { ...(bad.loops_suggested?.[0] as object), target: [[0, 0, Number.NaN], [1, 1, 1]] } as never;
    expect(() => suggestionCommand(job(), plan, bad)).toThrow(/loop 0/);
  });
});

describe('SuggestionMarks', () => {
  it('flags low-confidence suggestions until moved by hand; an undo of the move flags them again', () => {
    const start = job();
    const plan = planSuggestion(start, template);
    if (!plan) throw new Error('a plan');
    const { command, placed } = suggestionCommand(start, plan, answer(3, [3, 3], [0.9, 0.31, 0.45, 0.8, 0.2]));
    const marks = new SuggestionMarks();
    marks.add(placed);
    const history = new JobHistory(start);
    history.execute(command);
    const toCheck = marks.toCheck(history.job);
    expect(toCheck.map((e) => [e.kind, e.name])).toEqual([['loop', 'neck'], ['marker', 'knee l'], ['marker', 'knee r']]);
    expect(checkLine(toCheck[1] as (typeof toCheck)[number])).toBe('check: knee l (confidence 0.31)');
    expect(checkLine(toCheck[0] as (typeof toCheck)[number])).toBe('check: loop neck (confidence 0.20)');
    expect(marks.ofMarker(history.job.markers[0] as Job['markers'][number])?.confidence).toBe(0.9);
    history.execute({ type: 'marker.move', index: 1, side: 'target', from: [1, 0, 0], to: [1, 0.5, 0] });
    expect(marks.ofMarker(history.job.markers[1] as Job['markers'][number])).toBeNull();
    expect(marks.toCheck(history.job).map((e) => e.name)).toEqual(['neck', 'knee r']);
    history.undo();
    expect(marks.toCheck(history.job).map((e) => e.name)).toEqual(['neck', 'knee l', 'knee r']);
  });
});
