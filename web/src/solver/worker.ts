// The solver worker: owns the one wasm `Session`, fetches files, and answers the client's requests
// (protocol.ts). Render buffers go back as transferables, so nothing is copied twice.
import init, { Session } from '../../../solver-wasm/pkg/garment_solver.js';
import wasmUrl from '../../../solver-wasm/pkg/garment_solver_bg.wasm?url';
import { extensionOf, fileNameOf, referencedFiles } from './dependencies';
import type { Envelope, LoadedMesh, MeshInfo, NamedFile, Reply, SurfacePoint, WireError } from './protocol';

interface WorkerScope {
  onmessage: ((event: MessageEvent<Envelope>) => void) | null;
  postMessage(message: Reply, transfer: Transferable[]): void;
}
const scope = self as unknown as WorkerScope;

/** Thrown inside the worker; becomes a `WireError` of the same kind. */
class WorkerError extends Error {
  constructor(
    readonly kind: WireError['kind'],
    message: string,
    readonly file?: string,
    readonly fatal = false,
  ) {
    super(message);
  }
}

let sessionPromise: Promise<Session> | null = null;

function session(): Promise<Session> {
  sessionPromise ??= init({ module_or_path: wasmUrl }).then(
    () => new Session(),
    (error: unknown) => {
      sessionPromise = null;
      throw new WorkerError('init', `cannot instantiate the solver's wasm module: ${messageOf(error)}`);
    },
  );
  return sessionPromise;
}

scope.onmessage = (event) => {
  void handle(event.data);
};

async function handle(envelope: Envelope): Promise<void> {
  const { seq } = envelope;
  try {
    const transfer: Transferable[] = [];
    let result: unknown = null;
    switch (envelope.op) {
      case 'load':
        result = await load(envelope.file, envelope.sideFiles, transfer);
        break;
      case 'free':
        (await session()).free_mesh(envelope.id);
        break;
      case 'closestPoint': {
        const [x, y, z] = envelope.point;
        const json = callCore(await session(), (s) => s.closest_point(envelope.id, x, y, z), 'input');
        result = JSON.parse(json) as SurfacePoint;
        break;
      }
    }
    scope.postMessage({ seq, ok: true, result }, transfer);
  } catch (error) {
    scope.postMessage({ seq, ok: false, error: toWire(error) }, []);
  }
}

async function load(file: NamedFile, sideFiles: NamedFile[], transfer: Transferable[]): Promise<LoadedMesh> {
  const s = await session();
  const bytes = await bytesOf(file);
  const sides = await collectSideFiles(file, bytes, sideFiles);
  let id: number;
  try {
    for (const side of sides) callCore(s, (core) => core.add_file(side.name, side.bytes), 'input', side.name);
    id = callCore(s, (core) => core.load_mesh(file.name, bytes), 'input', file.name);
  } finally {
    // Side files are looked up by name: never let one mesh's files answer for the next one's.
    s.clear_files();
  }
  try {
    const info = JSON.parse(callCore(s, (core) => core.inspect(id), 'internal', file.name)) as MeshInfo;
    const buffers = {
      positions: callCore(s, (core) => core.render_positions(id), 'internal', file.name),
      normals: callCore(s, (core) => core.render_normals(id), 'internal', file.name),
      uvs: callCore(s, (core) => core.render_uvs(id), 'internal', file.name),
      indices: callCore(s, (core) => core.render_indices(id), 'internal', file.name),
      renderToVertex: callCore(s, (core) => core.render_vertex_to_vertex(id), 'internal', file.name),
    };
    const textureBytes = callCore(s, (core) => core.texture_bytes(id), 'internal', file.name);
    const texture =
      textureBytes.length > 0
        ? { bytes: textureBytes, mime: callCore(s, (core) => core.texture_mime(id), 'internal', file.name) }
        : null;
    for (const array of Object.values(buffers)) transfer.push(array.buffer);
    if (texture) transfer.push(texture.bytes.buffer);
    return { id, info, buffers, texture };
  } catch (error) {
    s.free_mesh(id);
    throw error;
  }
}

/**
 * The side files to hand the core before the mesh: those given explicitly (a drop), and for a fetched
 * file those it names (fetched next to it). A named file that cannot be fetched is left to the core,
 * which reports what it misses in its own words.
 */
async function collectSideFiles(
  file: NamedFile,
  bytes: Uint8Array,
  given: NamedFile[],
): Promise<{ name: string; bytes: Uint8Array }[]> {
  const out = await Promise.all(given.map(async (side) => ({ name: side.name, bytes: await bytesOf(side) })));
  if (file.source.kind !== 'url') return out;
  const known = new Set(out.map((side) => side.name));
  const queue: { parentUrl: string; name: string; bytes: Uint8Array }[] = [
    { parentUrl: file.source.url, name: file.name, bytes },
  ];
  while (queue.length > 0) {
    const parent = queue.shift() as (typeof queue)[number];
    for (const reference of referencedFiles(parent.name, parent.bytes)) {
      const name = fileNameOf(reference);
      if (known.has(name)) continue;
      known.add(name);
      const url = new URL(reference, parent.parentUrl).href;
      const fetched = await fetchBytes(url, name).catch(() => null);
      if (!fetched) continue;
      out.push({ name, bytes: fetched });
      if (extensionOf(name) === 'mtl') queue.push({ parentUrl: url, name, bytes: fetched });
    }
  }
  return out;
}

async function bytesOf(file: NamedFile): Promise<Uint8Array> {
  return file.source.kind === 'bytes' ? file.source.bytes : fetchBytes(file.source.url, file.name);
}

async function fetchBytes(url: string, name: string): Promise<Uint8Array> {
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
 * Calls the core. Its thrown `Error`s carry the core's message and are of `kind`; a wasm trap (a panic)
 * is always internal and fatal: the instance's memory can no longer be trusted, so the client replaces
 * this worker.
 */
function callCore<T>(s: Session, call: (core: Session) => T, kind: WireError['kind'], file?: string): T {
  try {
    return call(s);
  } catch (error) {
    if (error instanceof WebAssembly.RuntimeError) {
      throw new WorkerError('internal', `the solver crashed: ${error.message}`, file, true);
    }
    throw new WorkerError(kind, messageOf(error), file);
  }
}

function toWire(error: unknown): WireError {
  if (error instanceof WorkerError) {
    const wire: WireError = { kind: error.kind, message: error.message };
    if (error.file !== undefined) wire.file = error.file;
    if (error.fatal) wire.fatal = true;
    return wire;
  }
  return { kind: 'internal', message: messageOf(error) };
}

function messageOf(error: unknown): string {
  return error instanceof Error ? error.message : String(error);
}
