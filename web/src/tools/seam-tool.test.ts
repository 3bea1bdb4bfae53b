import { describe, expect, it } from 'vitest';
import { type Command, applyCommand } from '../job/commands';
import { JobHistory } from '../job/history';
import { type Job, type Vec3, emptyJob } from '../job/job';
import { type GarmentVertexPick, type SeamHost, SeamTool } from './seam-tool';
import type { ToolPointer } from './tool';

/** Two garments: a click left of x = 100 is on garment 0, else on garment 1; vertices on a 10 px grid. */
class FakeHost implements SeamHost {
  readonly history = new JobHistory(emptyJob({ uri: 'a.obj' }, [{ uri: 'shirt.obj' }, { uri: 'coat.obj' }], { uri: 'b.obj' }));
  readonly commands: Command[] = [];
  previews: (Vec3[] | null)[] = [];
  hints: string[] = [];
  get job(): Job {
    return this.history.job;
  }
  execute(command: Command): void {
    this.commands.push(command);
    this.history.execute(command);
  }
  pickGarmentVertex(pointer: ToolPointer): GarmentVertexPick | null {
    if (pointer.y < 0) return null;
    return { garment: pointer.x < 100 ? 0 : 1, position: [Math.round(pointer.x / 10), Math.round(pointer.y / 10), 0] };
  }
  previewSeam(_garment: number, points: Vec3[] | null): void {
    this.previews.push(points);
  }
  hint(message: string): void {
    this.hints.push(message);
  }
}

function click(tool: SeamTool, x: number, y: number): void {
  tool.press('source', { x, y });
  tool.release({ x, y });
}

describe('SeamTool', () => {
  it('clicks snap to vertices and Enter ends the seam as one command, which one undo removes', () => {
    const host = new FakeHost();
    const tool = new SeamTool(host);
    click(tool, 11, 9);
    click(tool, 31, 10);
    click(tool, 52, 28);
    expect(host.commands).toEqual([]);
    expect(tool.drawing?.points).toEqual([[1, 1, 0], [3, 1, 0], [5, 3, 0]]);
    tool.finish();
    expect(host.commands).toEqual([{ type: 'seam.add', garment: 0, index: 0, seam: [[1, 1, 0], [3, 1, 0], [5, 3, 0]] }]);
    expect(host.job.garments[0]?.seams).toEqual([[[1, 1, 0], [3, 1, 0], [5, 3, 0]]]);
    expect(tool.drawing).toBeNull();
    expect(host.previews.at(-1)).toBeNull();
    host.history.undo();
    expect(host.job.garments[0]?.seams).toBeUndefined();
  });

  it('a second click on the last point (a double click) ends the seam; a drag adds nothing', () => {
    const host = new FakeHost();
    const tool = new SeamTool(host);
    click(tool, 10, 10);
    tool.pointerDown({ x: 20, y: 20 });
    tool.pointerMove({ x: 60, y: 60 });
    tool.pointerUp({ x: 60, y: 60 });
    click(tool, 40, 10);
    click(tool, 41, 11);
    expect(host.commands).toEqual([{ type: 'seam.add', garment: 0, index: 0, seam: [[1, 1, 0], [4, 1, 0]] }]);
    // the next seam goes after it
    click(tool, 10, 50);
    click(tool, 50, 50);
    tool.finish();
    expect((host.commands[1] as { index: number }).index).toBe(1);
  });

  it('a click on the target view marks nothing', () => {
    const host = new FakeHost();
    const tool = new SeamTool(host);
    tool.press('target', { x: 10, y: 10 });
    tool.release({ x: 10, y: 10 });
    expect(tool.drawing).toBeNull();
  });

  it('a seam of one point is not committed; Escape drops the points; a seam stays on one garment', () => {
    const host = new FakeHost();
    const tool = new SeamTool(host);
    click(tool, 10, 10);
    tool.finish();
    expect(host.commands).toEqual([]);
    expect(host.hints.at(-1)).toContain('two points');
    click(tool, 10, 10);
    click(tool, 150, 10);
    expect(tool.drawing?.points).toEqual([[1, 1, 0]]);
    expect(host.hints.at(-1)).toContain('one garment');
    click(tool, 10, -5);
    expect(tool.drawing?.points).toHaveLength(1);
    tool.reset();
    expect(tool.drawing).toBeNull();
    tool.finish();
    expect(host.commands).toEqual([]);
  });

  it('deletes a seam as one undo step', () => {
    const host = new FakeHost();
    const tool = new SeamTool(host);
    for (const y of [10, 50]) {
      click(tool, 10, y);
      click(tool, 90, y);
      tool.finish();
    }
    tool.deleteSeam(0, 0);
    expect(host.job.garments[0]?.seams).toEqual([[[1, 5, 0], [9, 5, 0]]]);
    host.history.undo();
    expect(host.job.garments[0]?.seams).toHaveLength(2);
    tool.deleteSeam(1, 0);
    expect(host.commands).toHaveLength(3);
    expect(applyCommand(host.job, { type: 'seam.delete', garment: 0, index: 1, seam: [] }).garments[0]?.seams).toHaveLength(1);
  });
});
