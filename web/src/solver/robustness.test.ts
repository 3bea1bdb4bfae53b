// The watchdogs of the two solver clients (issue 8), with fake workers and fake timers: a request or
// a run that hears nothing for the timeout replaces its worker and fails with a message that says so.
import { afterEach, beforeEach, describe, expect, it, vi } from 'vitest';
import { MESH_LIMITS, SESSION_WATCHDOG_MS, SolverClient, type WorkerLike, oversizeMessage } from './client';
import { SolverInternalError } from './errors';
import type { Reply, TransferReply } from './protocol';
import { TRANSFER_WATCHDOG_MS, TransferClient, type TransferWorkerLike } from './transfer-client';

/** A worker that never answers. */
class Silent {
  onerror: ((event: ErrorEvent) => void) | null = null;
  terminated = false;
  postMessage(): void {}
  terminate(): void {
    this.terminated = true;
  }
}

class SilentWorker extends Silent implements WorkerLike {
  onmessage: ((event: MessageEvent<Reply>) => void) | null = null;
}

class SilentTransferWorker extends Silent implements TransferWorkerLike {
  onmessage: ((event: MessageEvent<TransferReply>) => void) | null = null;
  say(reply: TransferReply): void {
    this.onmessage?.({ data: reply } as MessageEvent<TransferReply>);
  }
}

describe('watchdogs', () => {
  beforeEach(() => {
    vi.useFakeTimers();
  });
  afterEach(() => {
    vi.useRealTimers();
  });

  it('replaces a session worker that does not answer within SESSION_WATCHDOG_MS', async () => {
    const workers: SilentWorker[] = [];
    const client = new SolverClient(() => {
      const worker = new SilentWorker();
      workers.push(worker);
      return worker;
    });
    let resets = 0;
    client.onReset = () => resets++;
    const pick = client.closestPoint(0, [0, 0, 0]);
    const outcome = pick.catch((error: unknown) => error);
    vi.advanceTimersByTime(SESSION_WATCHDOG_MS - 1);
    expect(workers[0]?.terminated).toBe(false);
    vi.advanceTimersByTime(1);
    const error = await outcome;
    expect(error).toBeInstanceOf(SolverInternalError);
    expect((error as Error).message).toBe('the solver did not answer (closestPoint) within 180 s and was restarted; your job and files are kept');
    expect(workers[0]?.terminated).toBe(true);
    expect(resets).toBe(1);
    void client.closestPoint(0, [0, 0, 0]).catch(() => {});
    expect(workers).toHaveLength(2);
    client.dispose();
  });

  it('stops a transfer that is silent for TRANSFER_WATCHDOG_MS; progress lines keep it alive', async () => {
    const workers: SilentTransferWorker[] = [];
    const client = new TransferClient(() => {
      const worker = new SilentTransferWorker();
      workers.push(worker);
      return worker;
    });
    const run = client.run({ jobText: '{}', jobName: 'job.json', baseUri: 'http://host/', localFiles: {} }, () => {});
    const outcome = run.catch((error: unknown) => error);
    vi.advanceTimersByTime(TRANSFER_WATCHDOG_MS - 1000);
    workers[0]?.say({ type: 'progress', line: 'scale: measuring loops', atMs: 1 });
    vi.advanceTimersByTime(TRANSFER_WATCHDOG_MS - 1000);
    expect(client.running).toBe(true);
    vi.advanceTimersByTime(1000);
    const error = await outcome;
    expect((error as Error).message).toMatch(/^the transfer stopped answering: nothing for 300 s after 'scale: measuring loops'; it was stopped/);
    expect(workers[0]?.terminated).toBe(true);
    expect(client.running).toBe(false);
  });
});

describe('size limits', () => {
  it('refuses a file over the limit by its size', () => {
    expect(oversizeMessage('a.obj', MESH_LIMITS.maxFileBytes)).toBeNull();
    expect(oversizeMessage('a.obj', MESH_LIMITS.maxFileBytes + 1)).toBe('a.obj: the file is 512 MB; the limit is 512 MB: decimate the mesh or split it');
  });

  it('a load of too many bytes fails before the worker sees it', async () => {
    const workers: SilentWorker[] = [];
    const client = new SolverClient(() => {
      const worker = new SilentWorker();
      workers.push(worker);
      return worker;
    });
    const big = { length: MESH_LIMITS.maxFileBytes + 1, buffer: new ArrayBuffer(0) } as unknown as Uint8Array;
    await expect(client.loadMesh('big.glb', big)).rejects.toThrow('big.glb: the file is 512 MB');
    expect(workers).toHaveLength(0);
  });
});
