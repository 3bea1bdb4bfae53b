import { describe, expect, it } from 'vitest';
import { Tool, type ToolPointer } from './tool';

class RecordingTool extends Tool {
  readonly id = 'recording';
  readonly events: string[] = [];
  protected override onClick(p: ToolPointer): void {
    this.events.push(`click ${p.x},${p.y}`);
  }
  protected override onDragStart(p: ToolPointer): void {
    this.events.push(`start ${p.x},${p.y}`);
  }
  protected override onDrag(p: ToolPointer): void {
    this.events.push(`drag ${p.x},${p.y}`);
  }
  protected override onDragEnd(p: ToolPointer): void {
    this.events.push(`end ${p.x},${p.y}`);
  }
  protected override onDragCancel(): void {
    this.events.push('cancel');
  }
}

describe('Tool', () => {
  it('takes a press that stays put as a click', () => {
    const tool = new RecordingTool();
    tool.pointerDown({ x: 10, y: 10 });
    tool.pointerMove({ x: 12, y: 11 });
    expect(tool.phase).toBe('pointing');
    tool.pointerUp({ x: 12, y: 11 });
    expect(tool.events).toEqual(['click 12,11']);
    expect(tool.phase).toBe('idle');
  });

  it('takes a press that moves as a drag, and never as a click', () => {
    const tool = new RecordingTool();
    tool.pointerDown({ x: 0, y: 0 });
    tool.pointerMove({ x: 5, y: 0 });
    expect(tool.phase).toBe('dragging');
    tool.pointerMove({ x: 2, y: 0 });
    tool.pointerUp({ x: 2, y: 0 });
    expect(tool.events).toEqual(['start 0,0', 'drag 5,0', 'drag 2,0', 'end 2,0']);
  });

  it('cancels a drag without ending it, and ignores moves when idle', () => {
    const tool = new RecordingTool();
    tool.pointerMove({ x: 50, y: 50 });
    tool.pointerDown({ x: 0, y: 0 });
    tool.pointerMove({ x: 0, y: 9 });
    tool.cancel();
    tool.pointerUp({ x: 0, y: 9 });
    expect(tool.events).toEqual(['start 0,0', 'drag 0,9', 'cancel']);
  });
});
