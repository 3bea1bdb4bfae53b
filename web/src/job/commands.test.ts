import { describe, expect, it } from 'vitest';
import { type Command, applyCommand, clearAnnotations, inverse } from './commands';
import { JobHistory } from './history';
import { type Job, emptyJob } from './job';

function job(): Job {
  const j = emptyJob({ uri: 'body.obj' }, [{ uri: 'shirt.obj', texture: 'checker' }], { uri: 'cow.obj' });
  j.markers.push({ source: [0, 0, 0], target: [1, 1, 1] });
  j.loops.push({ name: 'waist', source: [[0, 0, 0], [1, 0, 0]], target: [[2, 0, 0]] });
  return j;
}

const commands: Command[] = [
  { type: 'marker.add', index: 1, marker: { source: [3, 3, 3], target: [4, 4, 4] } },
  { type: 'marker.delete', index: 0, marker: { source: [0, 0, 0], target: [1, 1, 1] } },
  { type: 'marker.move', index: 0, side: 'target', from: [1, 1, 1], to: [9, 9, 9] },
  { type: 'loop.add', index: 1, loop: { name: 'hips', source: [], target: [] } },
  { type: 'loop.rename', index: 0, from: 'waist', to: 'belly' },
  { type: 'loop.measure', index: 0, from: undefined, to: 'tape' },
  { type: 'loop.point.add', index: 0, side: 'target', at: 1, point: [5, 5, 5] },
  { type: 'loop.point.move', index: 0, side: 'source', at: 1, from: [1, 0, 0], to: [1, 2, 0] },
  { type: 'mesh.set', slot: 'target_body', from: { uri: 'cow.obj' }, to: { uri: 'fox.glb' } },
  { type: 'garments.set', from: [{ uri: 'shirt.obj', texture: 'checker' }], to: [{ uri: 'pants.obj' }] },
  { type: 'marker.rename', index: 0, from: undefined, to: 'left elbow' },
  { type: 'seam.add', garment: 0, index: 0, seam: [[0, 0, 0], [1, 0, 0], [1, 1, 0]] },
];

describe('clearAnnotations', () => {
  it('removes every marker and loop in one undo step, and undo brings them back in order', () => {
    const start = job();
    start.markers.push({ source: [5, 5, 5], target: [6, 6, 6], name: 'nose' }, { source: [7, 7, 7], target: [8, 8, 8] });
    start.loops.push({ name: 'hips', source: [[1, 1, 1], [2, 2, 2]], target: [[3, 3, 3], [4, 4, 4]] });
    const history = new JobHistory(start);
    const clear = clearAnnotations(history.job);
    expect(clear).not.toBeNull();
    history.execute(clear as Command);
    expect(history.job.markers).toEqual([]);
    expect(history.job.loops).toEqual([]);
    history.undo();
    expect(history.job).toEqual(start);
    expect(history.canUndo).toBe(false);
    expect(clearAnnotations(applyCommand(start, clear as Command))).toBeNull();
  });
});

describe('commands', () => {
  it('each is undone by its inverse and leaves the job it was given alone', () => {
    for (const command of commands) {
      const before = job();
      const snapshot = structuredClone(before);
      const after = applyCommand(before, command);
      expect(after).not.toEqual(before);
      expect(before).toEqual(snapshot);
      expect(applyCommand(after, inverse(command))).toEqual(snapshot);
    }
  });

  it('a batch is one step, undone in reverse order', () => {
    const batch: Command = { type: 'batch', label: 'open files', commands: commands.slice(8, 10) };
    const after = applyCommand(job(), batch);
    expect(after.target_body.uri).toBe('fox.glb');
    expect(after.garments).toEqual([{ uri: 'pants.obj' }]);
    expect(applyCommand(after, inverse(batch))).toEqual(job());
  });

  it('refuses a command about a marker the job does not have', () => {
    expect(() => applyCommand(job(), { type: 'marker.move', index: 5, side: 'source', from: [0, 0, 0], to: [1, 1, 1] })).toThrow(
      /no marker 6/,
    );
  });

  it('serialise as plain JSON', () => {
    for (const command of commands) expect(JSON.parse(JSON.stringify(command))).toEqual(command);
  });
});

describe('JobHistory', () => {
  it('undoes and redoes one command at a time; a new command drops the redo stack', () => {
    const history = new JobHistory(job());
    const seen: (string | null)[] = [];
    history.subscribe((_, command) => seen.push(command?.type ?? null));
    history.execute(commands[2] as Command);
    history.execute(commands[4] as Command);
    expect(history.job.loops[0]?.name).toBe('belly');
    expect(history.undo()).toBe(true);
    expect(history.job.loops[0]?.name).toBe('waist');
    expect(history.job.markers[0]?.target).toEqual([9, 9, 9]);
    expect(history.redo()).toBe(true);
    expect(history.job.loops[0]?.name).toBe('belly');
    history.undo();
    history.execute(commands[0] as Command);
    expect(history.canRedo).toBe(false);
    expect(history.undoLabel).toBe('add marker 2');
    history.reset(job());
    expect(history.canUndo).toBe(false);
    expect(seen).toEqual(['marker.move', 'loop.rename', 'loop.rename', 'loop.rename', 'loop.rename', 'marker.add', null]);
  });
});

describe('seams', () => {
  it('a seam is added to its garment and deleted again, the garment as it was', () => {
    const start = job();
    const seam: [number, number, number][] = [[0, 0, 0], [1, 0, 0]];
    const added = applyCommand(start, { type: 'seam.add', garment: 0, index: 0, seam });
    expect(added.garments[0]?.seams).toEqual([seam]);
    const second = applyCommand(added, { type: 'seam.add', garment: 0, index: 1, seam: [[2, 2, 2], [3, 3, 3]] });
    const deleted = applyCommand(second, { type: 'seam.delete', garment: 0, index: 0, seam });
    expect(deleted.garments[0]?.seams).toEqual([[[2, 2, 2], [3, 3, 3]]]);
    expect(applyCommand(added, { type: 'seam.delete', garment: 0, index: 0, seam })).toEqual(start);
    expect(() => applyCommand(start, { type: 'seam.delete', garment: 0, index: 0, seam })).toThrow(RangeError);
    expect(() => applyCommand(start, { type: 'seam.add', garment: 3, index: 0, seam })).toThrow(RangeError);
  });
});
