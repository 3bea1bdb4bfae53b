// The transfer worker: runs jobs through the solver's `Transferer` and posts their progress lines.
// It holds no state the app cannot rebuild, so Cancel simply terminates it (the session worker, with
// the loaded meshes, is another worker and carries on). The `Transferer` keeps the correspondence of
// the last body pair, so a second garment on the same pair skips it while this worker lives.
// `transfer` asks for files synchronously, so every file the job names is fetched first (meshes, then
// the side files each one names).
//
// After a transfer the worker keeps the first garment's `TextureEditor`, and its `Transferer` keeps
// what previews of a marker's move need (issue 18: `keep_for_marker_edits`): a brush stroke
// re-solves the UVs there, warm-started, and a dragged marker's garments are previewed, without
// running the transfer again. A cancelled (terminated) worker loses both, and the app then runs the
// whole transfer instead.
import { type TextureEditor, Transferer, body_frames, memory_stats, suggest_job } from '../../../solver-wasm/pkg/garment_solver.js';
import { extensionOf } from './dependencies';
import { withoutNode } from './glb';
import type { HeapFigures, MarkerPreviewReply, MarkerPreviewRequest, SuggestRequest, TextureEditReply, TextureEditRequest, TransferReply, TransferRequest, TransferWarmUp } from './protocol';
import { WorkerError, callCore, fetchBytes, fetchSideFiles, initSolver, toWire } from './worker-common';

interface TransferScope {
  onmessage: ((event: MessageEvent<TransferRequest | SuggestRequest | TransferWarmUp | TextureEditRequest | MarkerPreviewRequest>) => void) | null;
  postMessage(message: TransferReply | TextureEditReply | MarkerPreviewReply, transfer?: Transferable[]): void;
}

const scope = self as unknown as TransferScope;
let editor: TextureEditor | null = null;
let transferer: Transferer | null = null;

scope.onmessage = (event) => {
  const message = event.data;
  if ('warmUp' in message) void initSolver().catch(() => {}); // a failure shows on the first run
  else if ('textureEdit' in message) editTexture(message);
  else if ('markerPreview' in message) previewMarkers(message);
  else if ('suggest' in message) void suggest(message);
  else void run(message);
};

/** Issue 17: the job's missing targets suggested, or its bodies' frames; the transferer is not touched. */
async function suggest(request: SuggestRequest): Promise<void> {
  const started = performance.now();
  try {
    await initSolver();
    const files = await jobFiles(request);
    const call = request.suggest === 'targets' ? suggest_job : body_frames;
    const called = performance.now();
    const text = callCore(() => call(request.jobText, request.jobName, (uri: string) => files.get(uri)), 'input', request.jobName);
    const done = performance.now();
    scope.postMessage({ type: 'suggest', ok: true, text, ms: done - started, coreMs: done - called });
  } catch (error) {
    scope.postMessage({ type: 'suggest', ok: false, error: toWire(error) });
  }
}

function editTexture(request: TextureEditRequest): void {
  const current = editor;
  if (!current) {
    scope.postMessage({ type: 'texture', id: request.id, ok: false, error: { kind: 'internal', message: 'no texture editor: run the transfer first' } });
    return;
  }
  try {
    const figures = callCore(() => {
      current.set_dabs(request.dabsJson);
      return current.solve();
    }, 'input');
    const uvs = new Float32Array(current.uvs());
    scope.postMessage({ type: 'texture', id: request.id, ok: true, uvs, figures }, [uvs.buffer]);
  } catch (error) {
    scope.postMessage({ type: 'texture', id: request.id, ok: false, error: toWire(error) });
  }
}

/** Issue 18: a dragged marker's garments from the last transfer's kept stages (see `Transferer.preview`). */
function previewMarkers(request: MarkerPreviewRequest): void {
  const started = performance.now();
  const current = transferer;
  if (!current) {
    scope.postMessage({ type: 'preview', id: request.id, ok: false, error: { kind: 'input', message: 'no transfer to preview from: transfer first' } });
    return;
  }
  try {
    const output = callCore(() => current.preview(request.jobText, request.jobName), 'input', request.jobName);
    const garments = Array.from({ length: output.count() }, (_, k) => ({ positions: output.positions(k), normals: output.normals(k) }));
    const report = output.report();
    output.free();
    const buffers = garments.flatMap((g) => [g.positions.buffer, g.normals.buffer]);
    scope.postMessage({ type: 'preview', id: request.id, ok: true, garments, report, ms: performance.now() - started }, buffers);
  } catch (error) {
    scope.postMessage({ type: 'preview', id: request.id, ok: false, error: toWire(error) });
  }
}

/** The worker's transferer, made at its first run, keeping what marker previews need. */
function session(): Transferer {
  if (!transferer) {
    transferer = new Transferer();
    transferer.keep_for_marker_edits();
  }
  return transferer;
}

async function run(request: TransferRequest): Promise<void> {
  const started = performance.now();
  const post = (reply: TransferReply, transfer: Transferable[] = []) => scope.postMessage(reply, transfer);
  try {
    post({ type: 'progress', line: 'load: fetching the meshes', atMs: 0 });
    await initSolver();
    const files = await jobFiles(request);
    const output = callCore(
      () =>
        session().transfer(
          request.jobText,
          request.jobName,
          (uri: string) => files.get(uri),
          (line: string) => post({ type: 'progress', line, atMs: performance.now() - started, memory: heapFigures() }),
          true,
        ),
      'input',
      request.jobName,
    );
    // Exported once, with the target body (SPEC 3: its last node); the garments alone are that file
    // without the node, so both downloads share one export.
    const glbWithBody = output.glb();
    const glb = callCore(() => withoutNode(glbWithBody, 'target_body'), 'internal');
    // The source body in the target's shape, for the Body ↓ download (issue 20): the pipeline exports it
    // anyway; it crosses as a transferred buffer, not a copy.
    const deformedBodyGlb = output.deformed_body_glb();
    const report = output.report();
    editor?.free();
    editor = null;
    try {
      editor = output.texture_editor(0);
    } catch {
      // a first garment without UVs has no texture to edit; strokes then run the whole transfer
    }
    output.free();
    post({ type: 'done', glb, glbWithBody, report, deformedBodyGlb, totalMs: performance.now() - started }, [glb.buffer, glbWithBody.buffer, deformedBodyGlb.buffer]);
  } catch (error) {
    post({ type: 'error', error: toWire(error) });
  }
}

/**
 * Large meshes (issue 7): the wasm heap at a progress line (the peak since the last line, what is
 * held, the linear memory), for scripts/bench-large-browser.mjs; the peak restarts at each line.
 */
function heapFigures(): HeapFigures | undefined {
  try {
    return JSON.parse(memory_stats(true)) as HeapFigures;
  } catch {
    return undefined;
  }
}

/** Every file the job names, by the path `Transferer.transfer` will ask for. */
async function jobFiles(request: TransferRequest): Promise<Map<string, Uint8Array>> {
  type BodyRef = { uri?: unknown; texture?: unknown };
  let job: { source_body?: BodyRef; target_body?: BodyRef; garments?: { uri?: unknown }[] };
  try {
    job = JSON.parse(request.jobText);
  } catch {
    return new Map(); // the solver refuses the text with its own message
  }
  const uris = [job.source_body?.uri, job.target_body?.uri, ...(job.garments ?? []).map((g) => g?.uri)].filter(
    (uri): uri is string => typeof uri === 'string',
  );
  const files = new Map<string, Uint8Array>();
  for (const [name, bytes] of Object.entries(request.localFiles)) files.set(name, bytes);
  await Promise.all(
    [...new Set(uris)].map(async (uri) => {
      if (files.has(uri)) return;
      if (!['obj', 'glb', 'gltf'].includes(extensionOf(uri))) {
        throw new WorkerError('input', `${uri}: not a mesh file (.obj, .glb or .gltf)`, uri);
      }
      const url = new URL(uri, request.baseUri).href;
      const bytes = await fetchBytes(url, uri);
      files.set(uri, bytes);
      const folder = uri.includes('/') ? uri.slice(0, uri.lastIndexOf('/') + 1) : '';
      for (const side of await fetchSideFiles(url, uri, bytes)) files.set(folder + side.reference, side.bytes);
    }),
  );
  // a body's own image (target_body.texture, issue 23), where it is a file: a data URI or a built-in
  // name goes as it is
  const textures = [job.source_body?.texture, job.target_body?.texture].filter(
    (uri): uri is string => typeof uri === 'string' && ['png', 'jpg', 'jpeg'].includes(extensionOf(uri)) && !uri.startsWith('data:'),
  );
  await Promise.all([...new Set(textures)].filter((uri) => !files.has(uri)).map(async (uri) => files.set(uri, await fetchBytes(new URL(uri, request.baseUri).href, uri))));
  return files;
}
