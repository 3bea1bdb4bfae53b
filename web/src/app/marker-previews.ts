// Live marker editing (issue 18): while a target marker is dragged over a transferred result, its
// garments are previewed from the last transfer's kept stages (the transfer worker's
// `Transferer.preview`, a small factored solve for the body and the garments' own solves), one
// preview in flight at a time, the latest pointer position next; when the drag ends the whole
// transfer runs (the final result, the same as the saved job gives), and a cancelled drag puts the
// result back. A preview that cannot be made (the result is from an older job, the worker is gone)
// says why once and the drag goes on without previews. Source-side drags are not previewed: a new
// source vertex changes the factored system, so only the final transfer follows them.
import type { Job, JobSide, Vec3 } from '../job/job';
import type { MarkerPreview } from '../solver/result-edits';
import { NoTextureEditor } from '../solver/result-edits';

/** What the previews read from and do to the app. */
export interface MarkerPreviewHost {
  /** The job as it is now (the dragged marker not moved yet). */
  job(): Job;
  /** Whether a finished result is shown that a preview can be drawn on (and nothing is running). */
  available(): boolean;
  /** The worker's preview of `job`. */
  preview(job: Job): Promise<MarkerPreview>;
  /** Draws the preview's garments; false when the shown result cannot take them. */
  show(garments: MarkerPreview['garments']): boolean;
  /** Puts the transfer's own result back. */
  restore(): void;
  hint(message: string): void;
  /** A preview was drawn (for the status line and the tests). */
  shown(preview: MarkerPreview, count: number): void;
}

export class MarkerPreviews {
  /** Previews drawn since the page opened (the e2e tests wait on it). */
  count = 0;
  private inFlight: Promise<void> | null = null;
  private pending: { index: number; position: Vec3 } | null = null;
  /** A drag over a result is going on (it ends in the final transfer). */
  private dragging = false;
  /** This drag's previews stopped (one failed): the drag goes on without them. */
  private stopped = false;

  constructor(private readonly host: MarkerPreviewHost) {}

  /** Marker `index` dragged to `position` on `side`. */
  moved(index: number, side: JobSide, position: Vec3): void {
    if (side !== 'target' || !this.host.available()) return;
    this.dragging = true;
    if (this.stopped) return;
    this.pending = { index, position };
    if (!this.inFlight) this.inFlight = this.pump();
  }

  /**
   * The drag ended with its move committed: whether it was a drag over a result (whose final
   * transfer the caller runs once `settled` resolves).
   */
  ended(): boolean {
    const was = this.dragging;
    this.reset();
    return was;
  }

  /** The drag was cancelled: the result goes back to the transfer's. */
  async cancelled(): Promise<void> {
    const was = this.dragging;
    this.reset();
    await this.settled();
    if (was) this.host.restore();
  }

  /** Resolves when no preview is in flight. */
  async settled(): Promise<void> {
    while (this.inFlight) await this.inFlight;
  }

  private reset(): void {
    this.dragging = false;
    this.stopped = false;
    this.pending = null;
  }

  private async pump(): Promise<void> {
    try {
      while (this.pending && this.dragging && !this.stopped) {
        const { index, position } = this.pending;
        this.pending = null;
        const job = this.host.job();
        const markers = job.markers.map((m, k) => (k === index ? { ...m, target: position } : m));
        let preview: MarkerPreview;
        try {
          preview = await this.host.preview({ ...job, markers });
        } catch (error) {
          this.stopped = true;
          const why = error instanceof NoTextureEditor ? 'the last transfer is gone (it was cancelled)' : error instanceof Error ? error.message : String(error);
          this.host.hint(`No live preview for this drag: ${why}. The result updates when the drag ends.`);
          return;
        }
        // a drag that ended or was cancelled meanwhile: its final transfer (or the restore) decides
        if (!this.dragging) return;
        if (!this.host.show(preview.garments)) {
          this.stopped = true;
          this.host.hint('No live preview for this drag: the shown result does not match the job\'s garments. The result updates when the drag ends.');
          return;
        }
        this.count++;
        this.host.shown(preview, this.count);
      }
    } finally {
      this.inFlight = null;
    }
  }
}
