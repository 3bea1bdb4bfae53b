// Runs transfers in their own worker, one at a time (and, in the same worker, the suggestion of a
// job's missing targets and its bodies' frames, issue 17: a run of another kind, cancelled the same way). A run can be cancelled: its worker is terminated
// (a solve in wasm cannot be interrupted otherwise) and the next run starts a fresh one. The session
// worker, which holds the loaded meshes, is not touched, so nothing the user loaded is lost. A run
// that posts nothing (no progress line, no result) for `TRANSFER_WATCHDOG_MS` is taken for a hang
// and stopped the same way, with an error that says so.
import { debugFaultsAllowed } from './client';
import { SolverInternalError, fromWire } from './errors';
import type { SuggestReply, SuggestRequest, TransferReply, TransferRequest, TransferWarmUp } from './protocol';
import type { DebugFault } from './worker-common';

/** Longest silence (no progress line) of a transfer before its worker is taken for hung. */
export const TRANSFER_WATCHDOG_MS = 300_000;

export interface TransferWorkerLike {
  onmessage: ((event: MessageEvent<TransferReply>) => void) | null;
  onerror: ((event: ErrorEvent) => void) | null;
  postMessage(message: TransferRequest | SuggestRequest | TransferWarmUp | DebugFault, transfer: Transferable[]): void;
  terminate(): void;
}

export const defaultTransferWorkerFactory = (): TransferWorkerLike =>
  new Worker(new URL('./transfer-worker.ts', import.meta.url), { type: 'module', name: 'transfer' }) as unknown as TransferWorkerLike;

export interface TransferResult {
  glb: Uint8Array;
  /** The report (SPEC section 4), parsed. */
  report: Record<string, unknown>;
  deformedBodyGlb: Uint8Array;
  totalMs: number;
}

/** A suggestion's JSON and its times in the worker (`SuggestReply`). */
export interface SuggestAnswer {
  text: string;
  ms: number;
  coreMs: number;
}

/** Thrown by a run that was cancelled. */
export class TransferCancelled extends Error {
  constructor() {
    super('the transfer was cancelled');
    this.name = 'TransferCancelled';
  }
}

export class TransferClient {
  private worker: TransferWorkerLike | null = null;
  private active: { reject(error: Error): void } | null = null;
  private watchdog: ReturnType<typeof setTimeout> | undefined;
  /** Silence that stops a run (tests shorten it). */
  watchdogMs = TRANSFER_WATCHDOG_MS;
  /** Test-only (`?debug-faults`): the next run's worker panics inside wasm or hangs first. */
  debugFaultNextRun: DebugFault['debugFault'] | null = null;
  private readonly faultsAllowed = debugFaultsAllowed();

  constructor(private readonly createWorker: () => TransferWorkerLike = defaultTransferWorkerFactory) {}

  get running(): boolean {
    return this.active !== null;
  }

  /**
   * Runs `request`; `onProgress` hears each stage line. A run started while another is going cancels
   * that one first.
   */
  run(request: TransferRequest, onProgress: (line: string, atMs: number) => void): Promise<TransferResult> {
    return this.exchange<TransferResult>(request, 'the transfer', (reply, resolve, reject) => {
      if (reply.type === 'progress') {
        onProgress(reply.line, reply.atMs);
        return false;
      }
      if (reply.type === 'suggest') return false;
      if (reply.type === 'error') {
        reject(fromWire(reply.error), reply.error.fatal === true);
        return true;
      }
      let report: Record<string, unknown>;
      try {
        report = JSON.parse(reply.report) as Record<string, unknown>;
      } catch (error) {
        reject(new SolverInternalError(`the transfer report is not JSON: ${String(error)}`), false);
        return true;
      }
      resolve({ glb: reply.glb, report, deformedBodyGlb: reply.deformedBodyGlb, totalMs: reply.totalMs });
      return true;
    });
  }

  /**
   * Issue 17: `request.suggest` `targets` suggests the job's missing targets (`suggest_job`'s JSON),
   * `frames` gives its bodies' frames (`body_frames`' JSON), with the worker's time in ms. Like a
   * transfer it cancels a run going, and a transfer started meanwhile cancels it.
   */
  suggest(request: SuggestRequest): Promise<SuggestAnswer> {
    return this.exchange<SuggestAnswer>(request, 'the suggestion', (reply: TransferReply, resolve, reject) => {
      if (reply.type !== 'suggest') return false;
      const answer = reply as SuggestReply;
      if (answer.ok) resolve({ text: answer.text, ms: answer.ms, coreMs: answer.coreMs });
      else reject(fromWire(answer.error), answer.error.fatal === true);
      return true;
    });
  }

  /**
   * Posts `message` to the worker (made when there is none) and hands each reply to `onReply` until
   * it returns true (it settled the promise; a fatal rejection replaces the worker). Silence for
   * `watchdogMs` stops the worker; a run started while another is going cancels that one first.
   */
  private exchange<T>(
    message: TransferRequest | SuggestRequest,
    what: string,
    onReply: (reply: TransferReply, resolve: (value: T) => void, reject: (error: Error, fatal: boolean) => void) => boolean,
  ): Promise<T> {
    this.cancel();
    const worker = (this.worker ??= this.createWorker());
    return new Promise<T>((resolve, reject) => {
      const active = { reject };
      this.active = active;
      let lastLine = 'starting';
      const finish = () => {
        if (this.active === active) this.active = null;
        clearTimeout(this.watchdog);
      };
      const arm = () => {
        clearTimeout(this.watchdog);
        this.watchdog = setTimeout(() => {
          if (this.active !== active) return;
          finish();
          this.dropWorker();
          const seconds = Math.round(this.watchdogMs / 1000);
          reject(
            new SolverInternalError(
              `${what} stopped answering: nothing for ${seconds} s after '${lastLine}'; it was stopped and your job is as before. Try again; if it hangs again, check the meshes' warnings (degenerate or huge meshes)`,
            ),
          );
        }, this.watchdogMs);
      };
      arm();
      worker.onmessage = (event) => {
        if (this.active !== active) return;
        const reply = event.data;
        arm();
        if (reply.type === 'progress') lastLine = reply.line;
        const settled = onReply(reply, (value) => {
          finish();
          resolve(value);
        }, (error, fatal) => {
          finish();
          if (fatal) this.dropWorker();
          reject(error);
        });
        if (settled) finish();
      };
      worker.onerror = (event) => {
        event.preventDefault?.();
        if (this.active !== active) return;
        finish();
        this.dropWorker();
        reject(new SolverInternalError(`${what === 'the transfer' ? 'the transfer worker' : `the worker running ${what}`} failed: ${event.message || 'unknown error'}`));
      };
      const fault = this.faultsAllowed ? this.debugFaultNextRun : null;
      this.debugFaultNextRun = null;
      if (fault) worker.postMessage({ debugFault: fault }, []);
      // Local files are copied, not transferred: the app keeps them for the next run.
      worker.postMessage(message, []);
    });
  }

  /**
   * Starts the worker and its wasm now, while the page is idle: starting a worker costs the main
   * thread a few hundred milliseconds in a software-rendered browser, which must not land mid-run.
   */
  warmUp(): void {
    if (this.worker) return;
    this.worker = this.createWorker();
    this.worker.postMessage({ warmUp: true }, []);
  }

  /** Stops the run in progress, if any (its promise rejects with `TransferCancelled`). */
  cancel(): boolean {
    const active = this.active;
    if (!active) return false;
    this.active = null;
    clearTimeout(this.watchdog);
    this.dropWorker();
    active.reject(new TransferCancelled());
    return true;
  }

  dispose(): void {
    this.cancel();
    this.dropWorker();
  }

  private dropWorker(): void {
    this.worker?.terminate();
    this.worker = null;
  }
}

export function isCancelled(error: unknown): boolean {
  return error instanceof TransferCancelled;
}
