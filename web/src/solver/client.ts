// The solver client: the one module that talks to the solver worker (which owns the wasm instance).
// A promise per request; worker errors come back as the typed errors of errors.ts. A fatal error (a
// trapped wasm instance) or a crashed worker replaces the worker: meshes it held are gone, and the
// `onReset` callback tells the app so.
import { SolverInternalError, fromWire } from './errors';
import type {
  Envelope,
  FileSource,
  LoadedMesh,
  LoopMeasurement,
  NamedFile,
  Reply,
  Request,
  SurfacePoint,
} from './protocol';

/** The part of `Worker` the client uses (a fake one in the unit tests). */
export interface WorkerLike {
  onmessage: ((event: MessageEvent<Reply>) => void) | null;
  onerror: ((event: ErrorEvent) => void) | null;
  postMessage(message: Envelope, transfer: Transferable[]): void;
  terminate(): void;
}

export type WorkerFactory = () => WorkerLike;

export const defaultWorkerFactory: WorkerFactory = () =>
  new Worker(new URL('./worker.ts', import.meta.url), { type: 'module', name: 'solver' }) as unknown as WorkerLike;

interface Pending {
  resolve(result: unknown): void;
  reject(error: Error): void;
}

export class SolverClient {
  /** Called when the worker was replaced after a crash (its mesh ids are no longer valid). */
  onReset: (() => void) | null = null;

  private worker: WorkerLike | null = null;
  private readonly pending = new Map<number, Pending>();
  private nextSeq = 1;

  constructor(private readonly createWorker: WorkerFactory = defaultWorkerFactory) {}

  /** Loads a mesh from bytes; `sideFiles` are the files it refers to (a .gltf's .bin, an .obj's .mtl). */
  loadMesh(name: string, bytes: Uint8Array, sideFiles: Record<string, Uint8Array> = {}): Promise<LoadedMesh> {
    const sides: NamedFile[] = Object.entries(sideFiles).map(([sideName, sideBytes]) => ({
      name: sideName,
      source: { kind: 'bytes', bytes: sideBytes },
    }));
    return this.loadFile({ name, source: { kind: 'bytes', bytes } }, sides);
  }

  /** Loads a mesh the worker fetches itself, with the side files the mesh names next to it. */
  loadMeshFromUrl(url: string, name = fileNameFromUrl(url)): Promise<LoadedMesh> {
    return this.loadFile({ name, source: { kind: 'url', url } }, []);
  }

  /** The surface point of mesh `id` nearest to `point`. */
  closestPoint(id: number, point: [number, number, number]): Promise<SurfacePoint> {
    return this.request({ op: 'closestPoint', id, point }) as Promise<SurfacePoint>;
  }

  /** Measures the closed loop through `points` on mesh `id`; it becomes the loop `moveLoopPoint` edits. */
  measureLoop(id: number, name: string, points: [number, number, number][], measure: 'geodesic' | 'tape' = 'geodesic'): Promise<LoopMeasurement> {
    return this.request({ op: 'measureLoop', id, name, points, measure }) as Promise<LoopMeasurement>;
  }

  /** Moves point `index` of the loop last measured on mesh `id` and re-measures it. */
  moveLoopPoint(id: number, index: number, point: [number, number, number]): Promise<LoopMeasurement> {
    return this.request({ op: 'moveLoopPoint', id, index, point }) as Promise<LoopMeasurement>;
  }

  async freeMesh(id: number): Promise<void> {
    await this.request({ op: 'free', id });
  }

  /** Stops the worker; pending requests fail. */
  dispose(): void {
    this.replaceWorker(new SolverInternalError('the solver was shut down'), false);
  }

  private loadFile(file: NamedFile, sideFiles: NamedFile[]): Promise<LoadedMesh> {
    // Bytes handed over are transferred, not copied: the caller must not use them afterwards.
    const transfer = [file, ...sideFiles]
      .map((named) => named.source)
      .filter((source): source is Extract<FileSource, { kind: 'bytes' }> => source.kind === 'bytes')
      .map((source) => source.bytes.buffer);
    return this.request({ op: 'load', file, sideFiles }, [...new Set(transfer)]) as Promise<LoadedMesh>;
  }

  private request(request: Request, transfer: Transferable[] = []): Promise<unknown> {
    const seq = this.nextSeq++;
    const worker = this.ensureWorker();
    return new Promise((resolve, reject) => {
      this.pending.set(seq, { resolve, reject });
      worker.postMessage({ seq, ...request }, transfer);
    });
  }

  private ensureWorker(): WorkerLike {
    if (this.worker) return this.worker;
    const worker = this.createWorker();
    worker.onmessage = (event) => this.receive(event.data);
    worker.onerror = (event) => {
      event.preventDefault?.();
      this.replaceWorker(new SolverInternalError(`the solver worker failed: ${event.message || 'unknown error'}`));
    };
    this.worker = worker;
    return worker;
  }

  private receive(reply: Reply): void {
    const pending = this.pending.get(reply.seq);
    if (!pending) return; // a reply to a request that a reset already failed
    this.pending.delete(reply.seq);
    if (reply.ok) {
      pending.resolve(reply.result);
      return;
    }
    const error = fromWire(reply.error);
    pending.reject(error);
    if (reply.error.fatal) this.replaceWorker(error);
  }

  /** Fails every pending request with `error` and drops the worker; the next request starts a new one. */
  private replaceWorker(error: Error, notify = true): void {
    const hadWorker = this.worker !== null;
    this.worker?.terminate();
    this.worker = null;
    const pending = [...this.pending.values()];
    this.pending.clear();
    for (const request of pending) request.reject(error);
    if (notify && hadWorker) this.onReset?.();
  }
}

function fileNameFromUrl(url: string): string {
  const path = new URL(url, 'file:///').pathname;
  return decodeURIComponent(path.slice(path.lastIndexOf('/') + 1));
}
