// What the transfer client does not know of its worker: edits of its last result. Brush strokes
// re-solve the UVs in the transfer worker, on the `TextureEditor` its last transfer kept, and a
// dragged marker's garments are previewed from the stages that transfer kept (issue 18; see
// transfer-worker.ts). The transfer client owns that worker and knows only transfers, so the app
// hands it this module's factory: each worker it makes is wrapped, the wrapper passes the transfer's
// messages through untouched and answers the edits itself. When the worker that holds the result is
// gone (a cancelled run terminates it), an edit fails with `NoTextureEditor` and the app runs the
// whole transfer instead. The wrapper also keeps the with-body export of the last transfer, which
// the client does not pass on.
import type { WeightDab } from '../job/job';
import { fromWire } from './errors';
import type { GarmentShape, MarkerPreviewReply, MarkerPreviewRequest, SuggestRequest, TextureEditReply, TextureEditRequest, TransferReply, TransferRequest, TransferWarmUp } from './protocol';
import type { TransferWorkerLike } from './transfer-client';

export interface TextureSolve {
  /** #R x 2 UVs in the render-vertex order of the exported glb's first primitive. */
  uvs: Float32Array;
  /** The editor's figures (`before`, `after`, `iterations`, `ms`, ...), parsed. */
  figures: Record<string, unknown>;
}

export class NoTextureEditor extends Error {
  constructor(reason: string) {
    super(reason);
    this.name = 'NoTextureEditor';
  }
}

/** A marker move's preview (issue 18): per garment (job order) positions and normals in the result glb's vertex order. */
export interface MarkerPreview {
  garments: GarmentShape[];
  /** What the preview did (`markers_moved`, `body`, `timings_ms`), parsed. */
  report: Record<string, unknown>;
  /** The worker's time for it. */
  ms: number;
}

type Pending = { resolve(result: TextureSolve): void; reject(error: Error): void };
type PendingPreview = { resolve(result: MarkerPreview): void; reject(error: Error): void };

class EditableTransferWorker implements TransferWorkerLike {
  onmessage: ((event: MessageEvent<TransferReply>) => void) | null = null;
  onerror: ((event: ErrorEvent) => void) | null = null;
  /** A transfer finished here, so the worker holds an editor. */
  hasEditor = false;
  terminated = false;
  /** The last transfer's garments with the target body (the client passes on only the garments). */
  glbWithBody: Uint8Array | null = null;
  private readonly worker: Worker;
  private readonly pending = new Map<number, Pending>();
  private readonly previews = new Map<number, PendingPreview>();
  private nextId = 1;

  constructor() {
    this.worker = new Worker(new URL('./transfer-worker.ts', import.meta.url), { type: 'module', name: 'transfer' });
    this.worker.onmessage = (event: MessageEvent<TransferReply | TextureEditReply | MarkerPreviewReply>) => {
      const reply = event.data;
      if (reply.type === 'preview') {
        this.settlePreview(reply);
        return;
      }
      if (reply.type !== 'texture') {
        if (reply.type === 'done') {
          this.hasEditor = true;
          this.glbWithBody = reply.glbWithBody ?? null;
        }
        if (reply.type === 'error') this.hasEditor = false;
        this.onmessage?.(event as MessageEvent<TransferReply>);
        return;
      }
      const waiting = this.pending.get(reply.id);
      this.pending.delete(reply.id);
      if (!waiting) return;
      if (reply.ok) {
        try {
          waiting.resolve({ uvs: reply.uvs, figures: JSON.parse(reply.figures) as Record<string, unknown> });
        } catch (error) {
          waiting.reject(new Error(`the texture editor's figures are not JSON: ${String(error)}`));
        }
      } else {
        waiting.reject(fromWire(reply.error));
      }
    };
    this.worker.onerror = (event) => this.onerror?.(event);
  }

  postMessage(message: TransferRequest | SuggestRequest | TransferWarmUp, transfer: Transferable[]): void {
    if (!('warmUp' in message) && !('suggest' in message)) this.hasEditor = false; // a new run replaces the editor (a suggestion does not)
    this.worker.postMessage(message, transfer);
  }

  solve(dabs: readonly WeightDab[]): Promise<TextureSolve> {
    const id = this.nextId++;
    const request: TextureEditRequest = { textureEdit: true, id, dabsJson: JSON.stringify(dabs) };
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject });
      this.worker.postMessage(request);
    });
  }

  preview(jobText: string, jobName: string): Promise<MarkerPreview> {
    const id = this.nextId++;
    const request: MarkerPreviewRequest = { markerPreview: true, id, jobText, jobName };
    return new Promise((resolve, reject) => {
      this.previews.set(id, { resolve, reject });
      this.worker.postMessage(request);
    });
  }

  terminate(): void {
    this.terminated = true;
    this.worker.terminate();
    for (const waiting of [...this.pending.values(), ...this.previews.values()]) waiting.reject(new NoTextureEditor('the transfer worker was stopped'));
    this.pending.clear();
    this.previews.clear();
  }

  private settlePreview(reply: MarkerPreviewReply): void {
    const waiting = this.previews.get(reply.id);
    this.previews.delete(reply.id);
    if (!waiting) return;
    if (!reply.ok) {
      waiting.reject(fromWire(reply.error));
      return;
    }
    try {
      waiting.resolve({ garments: reply.garments, report: JSON.parse(reply.report) as Record<string, unknown>, ms: reply.ms });
    } catch (error) {
      waiting.reject(new Error(`the marker preview's report is not JSON: ${String(error)}`));
    }
  }
}

export class ResultEdits {
  private current: EditableTransferWorker | null = null;

  /** The transfer client's worker factory. */
  readonly createWorker = (): TransferWorkerLike => {
    const worker = new EditableTransferWorker();
    this.current = worker;
    return worker;
  };

  /** The garments with the target body from the last finished transfer, or null. */
  get lastGlbWithBody(): Uint8Array | null {
    return this.current?.glbWithBody ?? null;
  }

  /** True when the worker of the last finished transfer is still there with its editor. */
  get available(): boolean {
    return this.finished() !== null;
  }

  /**
   * Re-solves the first garment's UVs with `dabs` (the job's whole `texture_weights`).
   * @throws NoTextureEditor when no finished transfer's worker is left; the solver's typed errors
   * for a refused dab.
   */
  solve(dabs: readonly WeightDab[]): Promise<TextureSolve> {
    const worker = this.finished();
    if (!worker) return Promise.reject(new NoTextureEditor('no finished transfer to edit'));
    return worker.solve(dabs);
  }

  /**
   * Issue 18: the garments of `jobText` (the last transfer's job with markers' targets moved),
   * previewed in the worker that ran that transfer.
   * @throws NoTextureEditor when no finished transfer's worker is left; the solver's typed errors
   * for a job that changed in more than its markers' targets.
   */
  preview(jobText: string, jobName: string): Promise<MarkerPreview> {
    const worker = this.finished();
    if (!worker) return Promise.reject(new NoTextureEditor('no finished transfer to preview from'));
    return worker.preview(jobText, jobName);
  }

  /** The worker of the last finished transfer, while it still holds that transfer's state. */
  private finished(): EditableTransferWorker | null {
    const worker = this.current;
    return worker && !worker.terminated && worker.hasEditor ? worker : null;
  }
}
