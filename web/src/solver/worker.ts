// The solver worker: owns the one wasm `Session`, fetches files, and answers the client's requests
// (protocol.ts). Render buffers go back as transferables, so nothing is copied twice.
import { type LoopEditor, Session } from '../../../solver-wasm/pkg/garment_solver.js';
import type { Envelope, LoadedMesh, LoopMeasurement, MeshInfo, NamedFile, Pattern, Reply, SurfacePoint, WireError } from './protocol';
import { bytesOf, callCore as callCoreChecked, fetchSideFiles, initSolver, toWire } from './worker-common';

interface WorkerScope {
  onmessage: ((event: MessageEvent<Envelope>) => void) | null;
  postMessage(message: Reply, transfer: Transferable[]): void;
}

const scope = self as unknown as WorkerScope;

let sessionPromise: Promise<Session> | null = null;

function session(): Promise<Session> {
  sessionPromise ??= initSolver().then(
    () => new Session(),
    (error: unknown) => {
      sessionPromise = null;
      throw error;
    },
  );
  return sessionPromise;
}

/** One loop editor per body mesh, built on first use (the geodesic data costs a few milliseconds). */
const loopEditors = new Map<number, LoopEditor>();

function loopEditor(s: Session, id: number): LoopEditor {
  let editor = loopEditors.get(id);
  if (!editor) {
    editor = callCoreChecked(() => s.loop_editor(id), 'input');
    loopEditors.set(id, editor);
  }
  return editor;
}

function callCore<T>(s: Session, call: (core: Session) => T, kind: WireError['kind'], file?: string): T {
  return callCoreChecked(() => call(s), kind, file);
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
        loopEditors.get(envelope.id)?.free();
        loopEditors.delete(envelope.id);
        (await session()).free_mesh(envelope.id);
        break;
      case 'measureLoop': {
        const editor = loopEditor(await session(), envelope.id);
        const points = Float64Array.from(envelope.points.flat());
        result = JSON.parse(callCoreChecked(() => editor.measure(envelope.name, points, envelope.measure), 'input')) as LoopMeasurement;
        break;
      }
      case 'moveLoopPoint': {
        const editor = loopEditor(await session(), envelope.id);
        const [x, y, z] = envelope.point;
        result = JSON.parse(callCoreChecked(() => editor.move_point(envelope.index, x, y, z), 'input')) as LoopMeasurement;
        break;
      }
      case 'pattern': {
        const { metresPerUnit, seamAllowanceM, cutDepth, seams } = envelope.settings;
        const request = seams ? JSON.stringify(seams) : '';
        result = JSON.parse(callCore(await session(), (s) => s.pattern(envelope.id, metresPerUnit, seamAllowanceM, cutDepth, request), 'input')) as Pattern;
        break;
      }
      case 'patternPdf': {
        const { metresPerUnit, seamAllowanceM, cutDepth, seams } = envelope.settings;
        const request = seams ? JSON.stringify(seams) : '';
        const pdf = callCore(await session(), (s) => s.pattern_pdf(envelope.id, metresPerUnit, seamAllowanceM, cutDepth, request, envelope.paper), 'input');
        transfer.push(pdf.buffer);
        result = pdf;
        break;
      }
      case 'builtInTexture': {
        const png = callCore(await session(), (s) => s.built_in_texture(envelope.id, envelope.name, envelope.dab ? JSON.stringify(envelope.dab) : ''), 'input');
        transfer.push(png.buffer);
        result = png;
        break;
      }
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
 * file those it names (fetched next to it).
 */
async function collectSideFiles(
  file: NamedFile,
  bytes: Uint8Array,
  given: NamedFile[],
): Promise<{ name: string; bytes: Uint8Array }[]> {
  const out = await Promise.all(given.map(async (side) => ({ name: side.name, bytes: await bytesOf(side) })));
  if (file.source.kind !== 'url') return out;
  const fetched = await fetchSideFiles(file.source.url, file.name, bytes, new Set(out.map((side) => side.name)));
  const names = new Set(out.map((side) => side.name));
  for (const side of fetched) {
    if (names.has(side.name)) continue;
    names.add(side.name);
    out.push({ name: side.name, bytes: side.bytes });
  }
  return out;
}
