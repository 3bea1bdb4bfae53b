// The seam tool: click points on a source garment (each snapped to the nearest garment vertex) to mark
// an extra cut line for the sewing pattern; Enter, or a second click on the last point (a double
// click), ends the seam: one `seam.add` command, one undo step a seam. Escape drops the seam being
// drawn. The points so far are the tool's own state (drawn by the host as a preview), not the job's:
// only a whole seam enters the history. The pattern joins consecutive points by the garment's
// shortest edge path (`pattern/user_seams.rs`).
import type { Command } from '../job/commands';
import { type Job, type JobSide, MIN_SEAM_POINTS, type Vec3 } from '../job/job';
import { Tool, type ToolPointer } from './tool';

/** A point on a source garment: which garment (job order) and the vertex's position. */
export interface GarmentVertexPick {
  garment: number;
  position: Vec3;
}

export interface SeamHost {
  readonly job: Job;
  execute(command: Command): void;
  /** The source garment vertex nearest the surface point under the pointer, or null. */
  pickGarmentVertex(pointer: ToolPointer): GarmentVertexPick | null;
  /** Shows the seam being drawn on `garment` (null: none). */
  previewSeam(garment: number, points: Vec3[] | null): void;
  hint(message: string): void;
}

function same(a: Vec3, b: Vec3): boolean {
  return a[0] === b[0] && a[1] === b[1] && a[2] === b[2];
}

export class SeamTool extends Tool {
  readonly id = 'seam';
  private pending: { garment: number; points: Vec3[] } | null = null;

  constructor(private readonly host: SeamHost) {
    super();
  }

  /** The seam being drawn: its garment and points so far, or null. */
  get drawing(): { garment: number; points: readonly Vec3[] } | null {
    return this.pending;
  }

  /** A press in a view: seams are marked on the source garments, so a press on the target is none. */
  press(side: JobSide, pointer: ToolPointer): void {
    if (side === 'source') this.pointerDown(pointer);
  }

  release(pointer: ToolPointer): void {
    this.pointerUp(pointer);
  }

  /** Ends the seam being drawn: committed as one command when it has 2 points or more. */
  finish(): void {
    const pending = this.pending;
    this.pending = null;
    this.cancel();
    if (!pending) return;
    this.host.previewSeam(pending.garment, null);
    if (pending.points.length < MIN_SEAM_POINTS) {
      this.host.hint('Seam: a seam needs two points or more; click on the garment to start again');
      return;
    }
    const index = this.host.job.garments[pending.garment]?.seams?.length ?? 0;
    this.host.execute({ type: 'seam.add', garment: pending.garment, index, seam: pending.points });
    this.host.hint(`Seam ${index + 1} marked (${pending.points.length} points): the sewing pattern cuts along it`);
  }

  /** Drops the seam being drawn (Escape, another tool). */
  reset(): void {
    const pending = this.pending;
    this.pending = null;
    this.cancel();
    if (pending) this.host.previewSeam(pending.garment, null);
  }

  /** Deletes seam `index` of `garment`: one undo step. */
  deleteSeam(garment: number, index: number): void {
    const seam = this.host.job.garments[garment]?.seams?.[index];
    if (!seam) return;
    this.host.execute({ type: 'seam.delete', garment, index, seam });
  }

  protected override onClick(pointer: ToolPointer): void {
    const pick = this.host.pickGarmentVertex(pointer);
    if (!pick) return;
    const pending = this.pending;
    if (pending && pending.garment !== pick.garment) {
      this.host.hint('Seam: a seam stays on one garment; press Enter to end this one first');
      return;
    }
    if (!pending) {
      this.pending = { garment: pick.garment, points: [pick.position] };
      this.host.hint('Seam: click more points along the cut; Enter or a double click ends it, Esc drops it');
    } else {
      const last = pending.points[pending.points.length - 1] as Vec3;
      // the same vertex again: a double click, which ends the seam
      if (same(last, pick.position)) {
        this.finish();
        return;
      }
      this.pending = { ...pending, points: [...pending.points, pick.position] };
    }
    this.host.previewSeam(pick.garment, (this.pending as { points: Vec3[] }).points);
  }
}
