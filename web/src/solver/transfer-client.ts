// Runs transfers in their own worker, one at a time. A run can be cancelled: its worker is terminated
// (a solve in wasm cannot be interrupted otherwise) and the next run starts a fresh one. The session
// worker, which holds the loaded meshes, is not touched, so nothing the user loaded is lost. A run
// that posts nothing (no progress line, no result) for `TRANSFER_WATCHDOG_MS` is taken for a hang
// and stopped the same way, with an error that says so.
import { debugFaultsAllowed } from './client';
import { SolverInternalError, fromWire } from './errors';
import type { TransferReply, TransferRequest, TransferWarmUp } from './protocol';
import type { DebugFault } from './worker-common';

/** Longest silence (no progress line) of a transfer before its worker is taken for hung. */
export const TRANSFER_WATCHDOG_MS = 300_000;

export interface TransferWorkerLike {
  onmessage: ((event: MessageEvent<TransferReply>) => void) | null;
  onerror: ((event: ErrorEvent) => void) | null;
  postMessage(message: TransferRequest | TransferWarmUp | DebugFault, transfer: Transferable[]): void;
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
    this.cancel();
    const worker = (this.worker ??= this.createWorker());
    return new Promise<TransferResult>((resolve, reject) => {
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
              `the transfer stopped answering: nothing for ${seconds} s after '${lastLine}'; it was stopped and your job is as before. Try again; if it hangs again, check the meshes' warnings (degenerate or huge meshes)`,
            ),
          );
        }, this.watchdogMs);
      };
      arm();
      worker.onmessage = (event) => {
        if (this.active !== active) return;
        const reply = event.data;
        arm();
        if (reply.type === 'progress') {
          lastLine = reply.line;
          onProgress(reply.line, reply.atMs);
          return;
        }
        finish();
        if (reply.type === 'error') {
          const error = fromWire(reply.error);
          if (reply.error.fatal) this.dropWorker();
          reject(error);
          return;
        }
        let report: Record<string, unknown>;
        try {
          report = JSON.parse(reply.report) as Record<string, unknown>;
        } catch (error) {
          reject(new SolverInternalError(`the transfer report is not JSON: ${String(error)}`));
          return;
        }
        resolve({ glb: reply.glb, report, deformedBodyGlb: reply.deformedBodyGlb, totalMs: reply.totalMs });
      };
      worker.onerror = (event) => {
        event.preventDefault?.();
        if (this.active !== active) return;
        finish();
        this.dropWorker();
        reject(new SolverInternalError(`the transfer worker failed: ${event.message || 'unknown error'}`));
      };
      const fault = this.faultsAllowed ? this.debugFaultNextRun : null;
      this.debugFaultNextRun = null;
      if (fault) worker.postMessage({ debugFault: fault }, []);
      // Local files are copied, not transferred: the app keeps them for the next run.
      worker.postMessage(request, []);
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
