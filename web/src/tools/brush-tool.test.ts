import { describe, expect, it } from 'vitest';
import { type Command, applyCommand, inverse } from '../job/commands';
import { type Job, type Vec3, emptyJob } from '../job/job';
import { BrushTool, type BrushHost, vertexWeights } from './brush-tool';

/** A host whose garment is the plane z = 0, diagonal 10: pointer (x, y) picks (x / 100, y / 100, 0). */
function fakeHost(job: Job) {
  const host = {
    job,
    commands: [] as Command[],
    previews: 0,
    orbit: true,
    execute(command: Command) {
      host.commands.push(command);
      host.job = applyCommand(host.job, command);
    },
    pickGarment: ({ x, y }: { x: number; y: number }): Vec3 | null => (x < 0 ? null : [x / 100, y / 100, 0]),
    garmentDiagonal: () => 10,
    setOrbit: (_side: 'source' | 'target', enabled: boolean) => {
      host.orbit = enabled;
    },
    previewWeights: () => {
      host.previews++;
    },
    hint: () => {},
  } satisfies BrushHost & Record<string, unknown>;
  return host;
}

const job = () => emptyJob({ uri: 'a.obj' }, [{ uri: 'shirt.obj', texture: 'logo' }], { uri: 'b.obj' });

function stroke(tool: BrushTool, points: [number, number][]) {
  const [first, ...rest] = points as [[number, number], ...[number, number][]];
  tool.press('target', { x: first[0], y: first[1] });
  for (const [x, y] of rest) tool.pointerMove({ x, y });
  const last = points[points.length - 1] as [number, number];
  tool.release({ x: last[0], y: last[1] });
}

describe('BrushTool', () => {
  it('lays dabs half a radius apart along a stroke, as one undoable command', () => {
    const host = fakeHost(job());
    const tool = new BrushTool(host);
    tool.settings = { mode: 'paint', radiusShare: 0.05, strength: 6 }; // radius 0.5
    stroke(tool, [[0, 0], [10, 0], [20, 0], [30, 0], [40, 0], [50, 0], [60, 0]]);
    expect(host.commands).toHaveLength(1);
    const dabs = host.job.texture_weights;
    expect(dabs.map((d) => d.center[0])).toEqual([0, 0.3, 0.6]);
    expect(dabs.every((d) => d.radius === 0.5 && d.weight === 6 && d.garment === 0)).toBe(true);
    expect(host.orbit).toBe(true);
    const undone = applyCommand(host.job, inverse(host.commands[0] as Command));
    expect(undone.texture_weights).toEqual([]);
  });

  it('erases the dabs it passes over, moves the logo dab, and leaves the camera alone off the garment', () => {
    const host = fakeHost(job());
    const tool = new BrushTool(host);
    tool.settings = { mode: 'paint', radiusShare: 0.05, strength: 6 };
    stroke(tool, [[0, 0]]);
    stroke(tool, [[200, 0]]);
    expect(host.job.texture_weights).toHaveLength(2);
    tool.settings.mode = 'erase';
    stroke(tool, [[190, 10], [195, 5]]);
    expect(host.job.texture_weights.map((d) => d.center)).toEqual([[0, 0, 0]]);
    tool.settings.mode = 'logo';
    stroke(tool, [[100, 100], [120, 130], [150, 150]]);
    expect(host.job.texture_weights.map((d) => d.center)).toEqual([[1.5, 1.5, 0]]);
    expect(host.commands.map((c) => (c.type === 'weights.set' ? c.label : c.type))).toEqual(['paint weights', 'paint weights', 'erase weights', 'move the logo']);
    const before = host.commands.length;
    tool.press('target', { x: -5, y: 0 });
    expect(host.orbit).toBe(true);
    tool.release({ x: -5, y: 0 });
    tool.press('source', { x: 5, y: 0 });
    tool.release({ x: 5, y: 0 });
    expect(host.commands).toHaveLength(before);
  });
});

describe('vertexWeights', () => {
  it('is 1 plus the dabs of the garment that reach each vertex', () => {
    const positions = new Float32Array([0, 0, 0, 1, 0, 0, 5, 0, 0]);
    const weights = vertexWeights(
      positions,
      [
        { garment: 0, center: [0, 0, 0], radius: 1, weight: 4 },
        { garment: 0, center: [0.5, 0, 0], radius: 0.6, weight: 2 },
        { garment: 1, center: [5, 0, 0], radius: 1, weight: 9 },
      ],
      0,
    );
    expect([...weights]).toEqual([7, 7, 1]);
  });
});
