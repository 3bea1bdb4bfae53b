import { describe, expect, it } from 'vitest';
import { SolverClient, type WorkerLike } from './client';
import { FetchError, MeshInputError, SolverError, SolverInitError, SolverInternalError, describeError } from './errors';
import type { Envelope, Reply } from './protocol';

class FakeWorker implements WorkerLike {
  onmessage: ((event: MessageEvent<Reply>) => void) | null = null;
  onerror: ((event: ErrorEvent) => void) | null = null;
  readonly sent: { message: Envelope; transfer: Transferable[] }[] = [];
  terminated = false;

  postMessage(message: Envelope, transfer: Transferable[]): void {
    this.sent.push({ message, transfer });
  }

  terminate(): void {
    this.terminated = true;
  }

  reply(reply: Reply): void {
    this.onmessage?.({ data: reply } as MessageEvent<Reply>);
  }

  crash(message: string): void {
    this.onerror?.({ message, preventDefault() {} } as ErrorEvent);
  }
}

function clientWithFakes(): { client: SolverClient; workers: FakeWorker[] } {
  const workers: FakeWorker[] = [];
  const client = new SolverClient(() => {
    const worker = new FakeWorker();
    workers.push(worker);
    return worker;
  });
  return { client, workers };
}

describe('SolverClient', () => {
  it('sends a load and resolves with the reply to it', async () => {
    const { client, workers } = clientWithFakes();
    const loading = client.loadMeshFromUrl('http://host/app/assets/human/makehuman_base.obj');
    const worker = workers[0] as FakeWorker;
    const sent = worker.sent[0]?.message;
    expect(sent).toMatchObject({
      op: 'load',
      file: { name: 'makehuman_base.obj', source: { kind: 'url', url: 'http://host/app/assets/human/makehuman_base.obj' } },
      sideFiles: [],
    });
    const result = { id: 7, info: { name: 'makehuman_base' }, buffers: {}, texture: null };
    worker.reply({ seq: sent?.seq ?? -1, ok: true, result });
    await expect(loading).resolves.toEqual(result);
  });

  it('transfers the bytes it is handed, side files included', () => {
    const { client, workers } = clientWithFakes();
    const gltf = new Uint8Array([1, 2, 3]);
    const bin = new Uint8Array([4, 5]);
    void client.loadMesh('scene.gltf', gltf, { 'scene.bin': bin });
    const { message, transfer } = workers[0]?.sent[0] ?? {};
    expect(message).toMatchObject({ op: 'load', sideFiles: [{ name: 'scene.bin', source: { kind: 'bytes' } }] });
    expect(transfer).toEqual([gltf.buffer, bin.buffer]);
  });

  it('matches replies to requests by sequence number', async () => {
    const { client, workers } = clientWithFakes();
    const first = client.closestPoint(1, [0, 0, 0]);
    const second = client.closestPoint(2, [1, 1, 1]);
    const worker = workers[0] as FakeWorker;
    const [a, b] = worker.sent.map((entry) => entry.message.seq);
    worker.reply({ seq: b as number, ok: true, result: 'second' });
    worker.reply({ seq: a as number, ok: true, result: 'first' });
    await expect(first).resolves.toBe('first');
    await expect(second).resolves.toBe('second');
    expect(workers).toHaveLength(1);
  });

  it('turns wire errors into typed errors', async () => {
    const { client, workers } = clientWithFakes();
    const kinds = [
      ['input', MeshInputError],
      ['fetch', FetchError],
      ['init', SolverInitError],
      ['internal', SolverInternalError],
    ] as const;
    for (const [kind, type] of kinds) {
      const request = client.freeMesh(3);
      const worker = workers[0] as FakeWorker;
      const seq = worker.sent.at(-1)?.message.seq as number;
      worker.reply({ seq, ok: false, error: { kind, message: `the ${kind} message`, file: 'spot.obj' } });
      const error = await request.catch((e: unknown) => e);
      expect(error).toBeInstanceOf(type);
      expect(error).toBeInstanceOf(SolverError);
      expect((error as SolverError).kind).toBe(kind);
      // starting the solver is about no file
      expect((error as SolverError).file).toBe(kind === 'init' ? undefined : 'spot.obj');
    }
  });

  it('replaces the worker after a fatal error, failing what was pending', async () => {
    const { client, workers } = clientWithFakes();
    let resets = 0;
    client.onReset = () => resets++;
    const crashing = client.freeMesh(1);
    const pending = client.freeMesh(2);
    const worker = workers[0] as FakeWorker;
    const seq = worker.sent[0]?.message.seq as number;
    worker.reply({ seq, ok: false, error: { kind: 'internal', message: 'the solver crashed: unreachable', fatal: true } });
    await expect(crashing).rejects.toThrow(/unreachable/);
    await expect(pending).rejects.toBeInstanceOf(SolverInternalError);
    expect(worker.terminated).toBe(true);
    expect(resets).toBe(1);
    void client.freeMesh(3);
    expect(workers).toHaveLength(2);
  });

  it('fails pending requests when the worker itself dies', async () => {
    const { client, workers } = clientWithFakes();
    const pending = client.loadMeshFromUrl('http://host/a.obj');
    workers[0]?.crash('SyntaxError in worker');
    await expect(pending).rejects.toThrow(/the solver worker failed: SyntaxError in worker/);
  });
});

describe('describeError', () => {
  it('says what failed and in which file', () => {
    expect(describeError(new MeshInputError('face 3 names vertex 99 of 8', 'cube.obj'))).toBe(
      'Cannot load: cube.obj: face 3 names vertex 99 of 8',
    );
    expect(describeError(new FetchError('http://x/a.obj: HTTP 404'))).toBe('Cannot fetch: http://x/a.obj: HTTP 404');
    expect(describeError(new MeshInputError("spot.obj, line 2: face corner '2' refers to vertex 2", 'spot.obj'))).toBe(
      "Cannot load: spot.obj, line 2: face corner '2' refers to vertex 2",
    );
    expect(describeError(new Error('plain'))).toBe('plain');
  });
});
