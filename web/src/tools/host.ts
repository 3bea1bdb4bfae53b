// What a tool may do to the app: read the job, run commands, pick on a body, find a handle under the
// pointer, and show a preview while it drags. The app implements it; unit tests use a fake.
import type { Command } from '../job/commands';
import type { Job, JobSide, Vec3 } from '../job/job';
import type { Handle } from '../viewport/annotations';
import type { SurfacePick } from '../viewport/picking';
import type { ToolPointer } from './tool';

export interface ToolHost {
  readonly job: Job;
  execute(command: Command): void;
  /** The body surface under the pointer on `side`, or null. */
  pickBody(side: JobSide, pointer: ToolPointer): SurfacePick | null;
  /** The marker or loop point under the pointer on `side`, or null. */
  handleAt(side: JobSide, pointer: ToolPointer): Handle | null;
  /** Stops (false) or restores (true) camera orbiting on `side` while a handle is dragged. */
  setOrbit(side: JobSide, enabled: boolean): void;
  /** Draws the tool's transient state again (pending marker, selection). */
  redraw(): void;
  /** A one-line hint in the status bar. */
  hint(message: string): void;
  /** Shows marker `index` at `position` on `side` while it is dragged. */
  previewMarker(index: number, side: JobSide, position: Vec3): void;
  /** Shows loop `index`'s point `at` on `side` at `position` while it is dragged, re-measuring live. */
  previewLoopPoint(index: number, side: JobSide, at: number, position: Vec3): void;
  /** Drops what the previews showed (a drag was cancelled): the job is drawn as it is. */
  endPreview(): void;
}
