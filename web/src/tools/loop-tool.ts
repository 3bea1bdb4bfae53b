// The loop tool: click points around a body part; the first click starts a loop (named as chosen in
// the panel), the next ones add points to it on whichever side is clicked, so its partner is drawn on
// the target the same way. Drag a loop point to move it: the loop is re-measured live by the solver
// while it moves, and the move is one command when the drag ends.
import type { JobSide, Vec3 } from '../job/job';
import type { ToolHost } from './host';
import { Tool, type ToolPointer } from './tool';

export const LOOP_NAMES = ['bust', 'chest', 'waist', 'hips', 'neck', 'upper arm', 'thigh'] as const;

export class LoopTool extends Tool {
  readonly id = 'loop';
  /** The loop clicks add points to, or null: the next click starts a new loop. */
  active: number | null = null;
  /** The name the next new loop gets (made unique). */
  nextName = 'waist';
  private side: JobSide = 'source';
  private grab: { index: number; at: number; from: Vec3; to: Vec3 | null } | null = null;

  constructor(private readonly host: ToolHost) {
    super();
  }

  press(side: JobSide, pointer: ToolPointer): void {
    this.side = side;
    const handle = this.host.handleAt(side, pointer);
    const loop = handle?.kind === 'loop-point' ? this.host.job.loops[handle.index] : undefined;
    const point = handle?.kind === 'loop-point' ? loop?.[side][handle.at] : undefined;
    if (handle?.kind === 'loop-point' && point) {
      this.grab = { index: handle.index, at: handle.at, from: point, to: null };
      this.host.setOrbit(side, false);
    } else {
      this.grab = null;
    }
    this.pointerDown(pointer);
  }

  release(pointer: ToolPointer): void {
    this.pointerUp(pointer);
    this.host.setOrbit(this.side, true);
    this.grab = null;
  }

  /** Ends the loop being drawn: the next click starts a new one. */
  finish(): void {
    this.cancel();
    this.active = null;
    this.host.redraw();
  }

  protected override onClick(pointer: ToolPointer): void {
    if (this.grab) {
      this.active = this.grab.index;
      this.host.redraw();
      return;
    }
    const pick = this.host.pickBody(this.side, pointer);
    if (!pick) return;
    const job = this.host.job;
    const loop = this.active === null ? undefined : job.loops[this.active];
    if (this.active === null || !loop) {
      const index = job.loops.length;
      const name = uniqueName(this.nextName, job.loops.map((l) => l.name));
      this.active = index;
      this.host.execute({
        type: 'loop.add',
        index,
        loop: { name, source: this.side === 'source' ? [pick.position] : [], target: this.side === 'target' ? [pick.position] : [] },
      });
      this.host.hint(`loop "${name}": click more points around the body, then its partner on the other side`);
      return;
    }
    this.host.execute({ type: 'loop.point.add', index: this.active, side: this.side, at: loop[this.side].length, point: pick.position });
  }

  protected override onDrag(pointer: ToolPointer): void {
    if (!this.grab) return;
    const pick = this.host.pickBody(this.side, pointer);
    if (!pick) return;
    this.grab.to = pick.position;
    this.host.previewLoopPoint(this.grab.index, this.side, this.grab.at, pick.position);
  }

  protected override onDragEnd(): void {
    const grab = this.grab;
    this.grab = null;
    if (!grab?.to) return;
    this.host.execute({ type: 'loop.point.move', index: grab.index, side: this.side, at: grab.at, from: grab.from, to: grab.to });
  }

  protected override onDragCancel(): void {
    this.grab = null;
    this.host.endPreview();
  }
}

/** `name`, or `name 2`, `name 3`… whichever is not taken. */
export function uniqueName(name: string, taken: readonly string[]): string {
  if (!taken.includes(name)) return name;
  for (let k = 2; ; k++) if (!taken.includes(`${name} ${k}`)) return `${name} ${k}`;
}
