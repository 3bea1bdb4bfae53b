// The solver client: the one module that talks to the solver worker (which owns the wasm instance).
// A promise per request; worker errors come back as the typed errors of errors.ts. A fatal error (a
// trapped wasm instance) or a crashed worker replaces the worker: meshes it held are gone, and the
// `onReset` callback tells the app so, and the app loads its meshes again from the job and its files
// (nothing the user made lives in the worker). A request the worker does not answer within
// `SESSION_WATCHDOG_MS` is taken for a hang: the worker is replaced the same way.
import type { WeightDab } from '../job/job';
import { MeshInputError, SolverInternalError, fromWire } from './errors';
import type {
  Envelope,
  FileSource,
  LoadedMesh,
  LoopMeasurement,
  NamedFile,
  Paper,
  Pattern,
  PatternSettings,
  Reply,
  Request,
  SurfacePoint,
} from './protocol';
import type { DebugFault } from './worker-common';

/** How long a request to the session worker may take before the worker is taken for hung. */
export const SESSION_WATCHDOG_MS = 180_000;

/**
 * The solver's limits on a mesh file (solver-wasm/src/import.rs `MAX_FILE_BYTES`, `MAX_TRIANGLES`;
 * tests/node/robustness.test.mjs checks they agree), stated in the page before loading.
 */
export const MESH_LIMITS = { maxFileBytes: 512 * 1024 * 1024, maxTriangles: 2_000_000 } as const;

/** The refusal of a file over the size limit, or null: checked on the size, before it is read. */
export function oversizeMessage(name: string, bytes: number): string | null {
  if (bytes <= MESH_LIMITS.maxFileBytes) return null;
  const mb = (n: number) => Math.floor(n / (1024 * 1024));
  return `${name}: the file is ${mb(bytes)} MB; the limit is ${mb(MESH_LIMITS.maxFileBytes)} MB: decimate the mesh or split it`;
}

/** Test-only faults are sent only by a page opened with `?debug-faults` (issue 8's e2e tests). */
export function debugFaultsAllowed(): boolean {
  return typeof location !== 'undefined' && new URLSearchParams(location.search).has('debug-faults');
}

/** The part of `Worker` the client uses (a fake one in the unit tests). */
export interface WorkerLike {
  onmessage: ((event: MessageEvent<Reply>) => void) | null;
  onerror: ((event: ErrorEvent) => void) | null;
  postMessage(message: Envelope | DebugFault, transfer: Transferable[]): void;
  terminate(): void;
}

export type WorkerFactory = () => WorkerLike;

export const defaultWorkerFactory: WorkerFactory = () =>
  new Worker(new URL('./worker.ts', import.meta.url), { type: 'module', name: 'solver' }) as unknown as WorkerLike;

interface Pending {
  resolve(result: unknown): void;
  reject(error: Error): void;
  watchdog: ReturnType<typeof setTimeout>;
}

export class SolverClient {
  /** Called when the worker was replaced after a crash (its mesh ids are no longer valid). */
  onReset: (() => void) | null = null;

  private worker: WorkerLike | null = null;
  private readonly pending = new Map<number, Pending>();
  private nextSeq = 1;
  /** A request unanswered this long replaces the worker (tests shorten it). */
  watchdogMs = SESSION_WATCHDOG_MS;
  private readonly faultsAllowed = debugFaultsAllowed();

  constructor(private readonly createWorker: WorkerFactory = defaultWorkerFactory) {}

  /** Test-only (`?debug-faults`): makes the worker panic inside wasm or hang; see worker-common.ts. */
  debugFault(kind: DebugFault['debugFault']): Promise<unknown> {
    if (!this.faultsAllowed) return Promise.reject(new Error('debug faults need ?debug-faults in the page URL'));
    return this.send((seq) => ({ debugFault: kind, seq }), [], `debug ${kind}`);
  }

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

  /** The sewing pattern of mesh `id` (a transferred garment, with UVs): its SVG sheet and figures. */
  pattern(id: number, settings: PatternSettings): Promise<Pattern> {
    return this.request({ op: 'pattern', id, settings }) as Promise<Pattern>;
  }

  /** The sewing pattern of mesh `id` tiled on `paper` at true scale, as PDF bytes. */
  patternPdf(id: number, settings: PatternSettings, paper: Paper): Promise<Uint8Array> {
    return this.request({ op: 'patternPdf', id, settings, paper }) as Promise<Uint8Array>;
  }

  /** The built-in print `name` (checker, stripes, logo) for mesh `id` as PNG bytes, as the export embeds it. */
  builtInTexture(id: number, name: string, dab: WeightDab | null): Promise<Uint8Array> {
    return this.request({ op: 'builtInTexture', id, name, dab }) as Promise<Uint8Array>;
  }

  async freeMesh(id: number): Promise<void> {
    await this.request({ op: 'free', id });
  }

  /** Stops the worker; pending requests fail. */
  dispose(): void {
    this.replaceWorker(new SolverInternalError('the solver was shut down'), false);
  }

  private loadFile(file: NamedFile, sideFiles: NamedFile[]): Promise<LoadedMesh> {
    const tooBig = file.source.kind === 'bytes' ? oversizeMessage(file.name, file.source.bytes.length) : null;
    if (tooBig) return Promise.reject(new MeshInputError(tooBig, file.name));
    // Bytes handed over are transferred, not copied: the caller must not use them afterwards.
    const transfer = [file, ...sideFiles]
      .map((named) => named.source)
      .filter((source): source is Extract<FileSource, { kind: 'bytes' }> => source.kind === 'bytes')
      .map((source) => source.bytes.buffer);
    return this.request({ op: 'load', file, sideFiles }, [...new Set(transfer)]) as Promise<LoadedMesh>;
  }

  private request(request: Request, transfer: Transferable[] = []): Promise<unknown> {
    const what = request.op === 'load' ? `load ${request.file.name}` : request.op;
    return this.send((seq) => ({ seq, ...request }), transfer, what);
  }

  private send(message: (seq: number) => Envelope | DebugFault, transfer: Transferable[], what: string): Promise<unknown> {
    const seq = this.nextSeq++;
    const worker = this.ensureWorker();
    return new Promise((resolve, reject) => {
      const watchdog = setTimeout(() => {
        if (!this.pending.has(seq)) return;
        const seconds = Math.round(this.watchdogMs / 1000);
        this.replaceWorker(new SolverInternalError(`the solver did not answer (${what}) within ${seconds} s and was restarted; your job and files are kept`));
      }, this.watchdogMs);
      this.pending.set(seq, { resolve, reject, watchdog });
      worker.postMessage(message(seq), transfer);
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
    clearTimeout(pending.watchdog);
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
    for (const request of pending) {
      clearTimeout(request.watchdog);
      request.reject(error);
    }
    if (notify && hadWorker) this.onReset?.();
  }
}

function fileNameFromUrl(url: string): string {
  const path = new URL(url, 'file:///').pathname;
  return decodeURIComponent(path.slice(path.lastIndexOf('/') + 1));
}
