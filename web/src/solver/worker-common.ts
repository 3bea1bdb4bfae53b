// What both workers (the session worker and the transfer worker) share: the wasm module's start, the
// error type thrown inside a worker, calls into the core, and fetching a file with the side files it
// names (a .gltf's buffers, an .obj's .mtl and its texture).
import * as core from '../../../solver-wasm/pkg/garment_solver.js';
import init from '../../../solver-wasm/pkg/garment_solver.js';
import wasmUrl from '../../../solver-wasm/pkg/garment_solver_bg.wasm?url';
import { extensionOf, fileNameOf, referencedFiles } from './dependencies';
import { coreKind } from './errors';
import type { NamedFile, WireError } from './protocol';

/**
 * A test-only fault (issue 8), sent only by a page opened with `?debug-faults`: `panic` panics inside
 * the wasm module (a real trap, reported as a fatal error: the session worker answers `seq`, the
 * transfer worker an error reply), `hang` blocks the worker for good (the watchdog's case).
 */
export interface DebugFault {
  debugFault: 'panic' | 'hang';
  seq?: number;
}

export function isDebugFault(message: unknown): message is DebugFault {
  return typeof message === 'object' && message !== null && 'debugFault' in message;
}

// Listened to before the worker's own `onmessage` (this module is imported first), which never sees
// a fault message.
(self as unknown as EventTarget).addEventListener('message', (event) => {
  const data = (event as MessageEvent<unknown>).data;
  if (!isDebugFault(data)) return;
  event.stopImmediatePropagation();
  if (data.debugFault === 'hang') {
    for (;;) {
      // a solve that never returns
    }
  }
  const post = (message: unknown) => (self as unknown as { postMessage(message: unknown): void }).postMessage(message);
  void initSolver()
    .then(() => {
      // Looked up by a name the bundler does not resolve: only the solver's test build has the hook
      // (feature debug-faults, solver-wasm/pkg-test); the shipped package has none, and still loads.
      const panic = Reflect.get(core, 'debug_panic') as ((why: string) => void) | undefined;
      if (!panic) throw new WorkerError('internal', 'this solver build has no debug_panic: only the test build has it (node scripts/setup.mjs --test, then build the app with GARMENT_SOLVER_PKG=pkg-test)');
      callCore(() => panic('a test asked for it (?debug-faults)'), 'internal');
    })
    .catch((error: unknown) => {
      const wire = toWire(error);
      post(data.seq === undefined ? { type: 'error', error: wire } : { seq: data.seq, ok: false, error: wire });
    });
});

/** Thrown inside a worker; becomes a `WireError` of the same kind. */
export class WorkerError extends Error {
  constructor(
    readonly kind: WireError['kind'],
    message: string,
    readonly file?: string,
    readonly fatal = false,
  ) {
    super(message);
  }
}

let initPromise: Promise<void> | null = null;

/** Instantiates the wasm module once per worker. */
export function initSolver(): Promise<void> {
  initPromise ??= init({ module_or_path: wasmUrl }).then(
    () => undefined,
    (error: unknown) => {
      initPromise = null;
      throw new WorkerError('init', `cannot instantiate the solver's wasm module: ${messageOf(error)}`);
    },
  );
  return initPromise;
}

/**
 * Calls the core. Its thrown `Error`s carry the core's message and are of `kind`, unless the core says
 * otherwise (`coreKind`: a solve that did not converge, a NaN, a broken invariant are internal, never the
 * user's input to fix). A wasm trap (a panic) is always internal and fatal: the instance's memory can
 * no longer be trusted, so the worker goes.
 */
export function callCore<T>(call: () => T, kind: WireError['kind'], file?: string): T {
  try {
    return call();
  } catch (error) {
    if (error instanceof WebAssembly.RuntimeError) {
      throw new WorkerError('internal', `the solver crashed: ${error.message}`, file, true);
    }
    throw new WorkerError(coreKind(error) ?? kind, messageOf(error), file);
  }
}

export async function bytesOf(file: NamedFile): Promise<Uint8Array> {
  return file.source.kind === 'bytes' ? file.source.bytes : fetchBytes(file.source.url, file.name);
}

export async function fetchBytes(url: string, name: string): Promise<Uint8Array> {
  let response: Response;
  try {
    response = await fetch(url);
  } catch (error) {
    throw new WorkerError('fetch', `${url}: ${messageOf(error)}`, name);
  }
  if (!response.ok) throw new WorkerError('fetch', `${url}: HTTP ${response.status}`, name);
  return new Uint8Array(await response.arrayBuffer());
}

/**
 * The side files of a file fetched from `url` (its `bytes` already in hand): those it names, fetched
 * next to it, recursively through .mtl files. Each comes with the reference as written (relative to
 * the file) and its bare name. A named file that cannot be fetched is left out: the core reports
 * what it misses in its own words.
 */
export async function fetchSideFiles(
  url: string,
  name: string,
  bytes: Uint8Array,
  known: Set<string> = new Set(),
): Promise<{ reference: string; name: string; bytes: Uint8Array }[]> {
  const out: { reference: string; name: string; bytes: Uint8Array }[] = [];
  const queue = [{ parentUrl: url, prefix: '', name, bytes }];
  while (queue.length > 0) {
    const parent = queue.shift() as (typeof queue)[number];
    for (const reference of referencedFiles(parent.name, parent.bytes)) {
      const sideName = fileNameOf(reference);
      const relative = parent.prefix + reference;
      if (known.has(relative)) continue;
      known.add(relative);
      const sideUrl = new URL(reference, parent.parentUrl).href;
      const fetched = await fetchBytes(sideUrl, sideName).catch(() => null);
      if (!fetched) continue;
      out.push({ reference: relative, name: sideName, bytes: fetched });
      if (extensionOf(sideName) === 'mtl') {
        const folder = reference.includes('/') ? reference.slice(0, reference.lastIndexOf('/') + 1) : '';
        queue.push({ parentUrl: sideUrl, prefix: parent.prefix + folder, name: sideName, bytes: fetched });
      }
    }
  }
  return out;
}

export function toWire(error: unknown): WireError {
  if (error instanceof WorkerError) {
    const wire: WireError = { kind: error.kind, message: error.message };
    if (error.file !== undefined) wire.file = error.file;
    if (error.fatal) wire.fatal = true;
    return wire;
  }
  return { kind: 'internal', message: messageOf(error) };
}

export function messageOf(error: unknown): string {
  return error instanceof Error ? error.message : String(error);
}
