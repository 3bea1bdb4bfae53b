import { describe, expect, it } from 'vitest';
import type { Command } from '../job/commands';
import { applyCommand } from '../job/commands';
import { type Job, type JobSide, type Vec3, emptyJob } from '../job/job';
import type { Handle } from '../viewport/annotations';
import type { ToolHost } from './host';
import { LoopTool } from './loop-tool';
import { MarkerTool, nextMarkerName } from './marker-tool';
import type { ToolPointer } from './tool';

/** A host whose bodies are the plane z = 0 (a pick at pixel (x, y) is the point (x, y, 0)). */
class FakeHost implements ToolHost {
  job: Job = emptyJob({ uri: 'a.obj' }, [{ uri: 'g.obj' }], { uri: 'b.obj' });
  readonly commands: Command[] = [];
  handles: { side: JobSide; at: ToolPointer; handle: Handle }[] = [];
  orbit = true;
  previews: Vec3[] = [];
  execute(command: Command): void {
    this.commands.push(command);
    this.job = applyCommand(this.job, command);
  }
  pickBody(_side: JobSide, pointer: ToolPointer) {
    return { face: 0, barycentric: [1, 0, 0] as [number, number, number], position: [pointer.x, pointer.y, 0] as Vec3 };
  }
  handleAt(side: JobSide, pointer: ToolPointer): Handle | null {
    return this.handles.find((h) => h.side === side && h.at.x === pointer.x && h.at.y === pointer.y)?.handle ?? null;
  }
  setOrbit(_side: JobSide, enabled: boolean): void {
    this.orbit = enabled;
  }
  redraw(): void {}
  endPreview(): void {}
  hint(): void {}
  previewMarker(_index: number, _side: JobSide, position: Vec3): void {
    this.previews.push(position);
  }
  previewLoopPoint(_index: number, _side: JobSide, _at: number, position: Vec3): void {
    this.previews.push(position);
  }
}

const clickAt = (tool: MarkerTool | LoopTool, side: JobSide, x: number, y: number) => {
  tool.press(side, { x, y });
  tool.release({ x, y });
};

describe('MarkerTool', () => {
  it('places a pair with a click on each side: one command', () => {
    const host = new FakeHost();
    const tool = new MarkerTool(host);
    clickAt(tool, 'source', 10, 20);
    expect(host.commands).toHaveLength(0);
    expect(tool.pending).toEqual([10, 20, 0]);
    clickAt(tool, 'target', 30, 40);
    expect(host.commands).toEqual([{ type: 'marker.add', index: 0, marker: { source: [10, 20, 0], target: [30, 40, 0], name: 'marker 1' } }]);
    expect(tool.pending).toBeNull();
  });

  it('names a new marker with a number no marker has, so its name and colour never repeat', () => {
    expect(nextMarkerName([])).toBe('marker 1');
    expect(nextMarkerName([{ name: 'nose' }, {}])).toBe('marker 3');
    expect(nextMarkerName([{ name: 'marker 7' }, { name: 'chin' }])).toBe('marker 8');
  });

  it('drags a marker as one move, with the camera held still meanwhile', () => {
    const host = new FakeHost();
    const tool = new MarkerTool(host);
    clickAt(tool, 'source', 10, 20);
    clickAt(tool, 'target', 30, 40);
    host.handles.push({ side: 'target', at: { x: 30, y: 40 }, handle: { kind: 'marker', index: 0 } });
    tool.press('target', { x: 30, y: 40 });
    expect(host.orbit).toBe(false);
    tool.pointerMove({ x: 35, y: 40 });
    tool.pointerMove({ x: 50, y: 60 });
    tool.release({ x: 50, y: 60 });
    expect(host.orbit).toBe(true);
    expect(host.commands.at(-1)).toEqual({ type: 'marker.move', index: 0, side: 'target', from: [30, 40, 0], to: [50, 60, 0] });
    expect(host.commands).toHaveLength(2);
    expect(host.previews.length).toBeGreaterThan(0);
  });

  it('a press that moves is not a click: orbiting drops no marker', () => {
    const host = new FakeHost();
    const tool = new MarkerTool(host);
    tool.press('source', { x: 0, y: 0 });
    tool.pointerMove({ x: 40, y: 0 });
    tool.release({ x: 40, y: 0 });
    expect(tool.pending).toBeNull();
    expect(host.commands).toHaveLength(0);
  });
});

describe('LoopTool', () => {
  it('starts a loop with its first click and adds a point per click, on either side', () => {
    const host = new FakeHost();
    const tool = new LoopTool(host);
    tool.nextName = 'waist';
    clickAt(tool, 'source', 1, 1);
    clickAt(tool, 'source', 2, 1);
    clickAt(tool, 'target', 5, 5);
    expect(host.commands.map((c) => c.type)).toEqual(['loop.add', 'loop.point.add', 'loop.point.add']);
    expect(host.job.loops).toEqual([{ name: 'waist', source: [[1, 1, 0], [2, 1, 0]], target: [[5, 5, 0]] }]);
    tool.finish();
    clickAt(tool, 'source', 9, 9);
    expect(host.job.loops[1]?.name).toBe('waist 2');
  });
});
