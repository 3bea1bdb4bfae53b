// The transfer client's second kind of run (issue 17): a suggestion in the same worker. It settles on
// its own reply only, a fatal error replaces the worker, and a transfer started meanwhile cancels it.
import { describe, expect, it } from 'vitest';
import { MeshInputError, SolverInternalError } from './errors';
import type { SuggestRequest, TransferReply, TransferRequest } from './protocol';
import { TransferCancelled, TransferClient, type TransferWorkerLike } from './transfer-client';

class FakeWorker implements TransferWorkerLike {
  onmessage: ((event: MessageEvent<TransferReply>) => void) | null = null;
  onerror: ((event: ErrorEvent) => void) | null = null;
  terminated = false;
  posted: unknown[] = [];
  postMessage(message: unknown): void {
    this.posted.push(message);
  }
  terminate(): void {
    this.terminated = true;
  }
  say(reply: TransferReply): void {
    this.onmessage?.({ data: reply } as MessageEvent<TransferReply>);
  }
}

const job: TransferRequest = { jobText: '{}', jobName: 'job.json', baseUri: 'http://host/', localFiles: {} };
const targets: SuggestRequest = { ...job, suggest: 'targets' };

function client(): { client: TransferClient; workers: FakeWorker[] } {
  const workers: FakeWorker[] = [];
  return {
    workers,
    client: new TransferClient(() => {
      const worker = new FakeWorker();
      workers.push(worker);
      return worker;
    }),
  };
}

describe('TransferClient.suggest', () => {
  it("posts the request and resolves with the worker's text, ignoring other replies", async () => {
    const { client: c, workers } = client();
    const answer = c.suggest(targets);
    expect(workers[0]?.posted).toEqual([targets]);
    workers[0]?.say({ type: 'progress', line: 'load: fetching the meshes', atMs: 1 });
    expect(c.running).toBe(true);
    workers[0]?.say({ type: 'suggest', ok: true, text: '{"job":"{}"}', ms: 12, coreMs: 9 });
    await expect(answer).resolves.toEqual({ text: '{"job":"{}"}', ms: 12, coreMs: 9 });
    expect(c.running).toBe(false);
    expect(workers[0]?.terminated).toBe(false);
  });

  it('rejects with the typed error; a fatal one replaces the worker, an input error keeps it', async () => {
    const { client: c, workers } = client();
    const refused = c.suggest(targets);
    workers[0]?.say({ type: 'suggest', ok: false, error: { kind: 'input', message: 'the target body is in 2 pieces' } });
    await expect(refused).rejects.toBeInstanceOf(MeshInputError);
    expect(workers[0]?.terminated).toBe(false);
    const trapped = c.suggest(targets);
    workers[0]?.say({ type: 'suggest', ok: false, error: { kind: 'internal', message: 'unreachable', fatal: true } });
    await expect(trapped).rejects.toBeInstanceOf(SolverInternalError);
    expect(workers[0]?.terminated).toBe(true);
    void c.suggest(targets).catch(() => {});
    expect(workers).toHaveLength(2);
  });

  it('is cancelled by a transfer, which does not settle on a suggestion reply', async () => {
    const { client: c, workers } = client();
    const suggestion = c.suggest(targets).catch((error: unknown) => error);
    const run = c.run(job, () => {});
    expect(await suggestion).toBeInstanceOf(TransferCancelled);
    const second = workers[1] as FakeWorker;
    second.say({ type: 'suggest', ok: true, text: 'late', ms: 1, coreMs: 1 });
    expect(c.running).toBe(true);
    second.say({ type: 'done', glb: new Uint8Array(1), report: '{"timings_ms":{}}', deformedBodyGlb: new Uint8Array(0), totalMs: 5 });
    await expect(run).resolves.toMatchObject({ report: { timings_ms: {} }, totalMs: 5 });
  });
});
