// The base of the viewport tools to come (markers, loops, brushing): a small state machine,
// idle -> pointing -> dragging, as tldraw's tools are. A press that ends within `clickTolerancePx` of
// where it began is a click (so orbiting the camera never drops a marker); one that moves further is a
// drag. Subclasses override the hooks they need.

export type ToolPhase = 'idle' | 'pointing' | 'dragging';

export interface ToolPointer {
  /** Pointer position in CSS pixels, relative to the viewport. */
  x: number;
  y: number;
}

export abstract class Tool {
  abstract readonly id: string;
  readonly clickTolerancePx: number = 3;
  private currentPhase: ToolPhase = 'idle';
  private origin: ToolPointer | null = null;

  get phase(): ToolPhase {
    return this.currentPhase;
  }

  pointerDown(pointer: ToolPointer): void {
    this.currentPhase = 'pointing';
    this.origin = { ...pointer };
  }

  pointerMove(pointer: ToolPointer): void {
    if (this.currentPhase === 'pointing' && this.origin && distance(this.origin, pointer) > this.clickTolerancePx) {
      this.currentPhase = 'dragging';
      this.onDragStart(this.origin);
    }
    if (this.currentPhase === 'dragging') this.onDrag(pointer);
  }

  pointerUp(pointer: ToolPointer): void {
    const phase = this.currentPhase;
    this.currentPhase = 'idle';
    this.origin = null;
    if (phase === 'pointing') this.onClick(pointer);
    else if (phase === 'dragging') this.onDragEnd(pointer);
  }

  /** Abandons a press (Escape, pointer lost): no click, and a drag ends without committing. */
  cancel(): void {
    const phase = this.currentPhase;
    this.currentPhase = 'idle';
    this.origin = null;
    if (phase === 'dragging') this.onDragCancel();
  }

  protected onClick(_pointer: ToolPointer): void {}
  protected onDragStart(_origin: ToolPointer): void {}
  protected onDrag(_pointer: ToolPointer): void {}
  protected onDragEnd(_pointer: ToolPointer): void {}
  protected onDragCancel(): void {}
}

function distance(a: ToolPointer, b: ToolPointer): number {
  return Math.hypot(a.x - b.x, a.y - b.y);
}
