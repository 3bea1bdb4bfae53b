// Messages between the solver client (main thread) and the solver worker. Plain data only: typed arrays
// travel as transferables, errors as `WireError` (the client turns them back into typed errors).
import type { WeightDab } from '../job/job';

/** A mesh's figures, as the core's `inspect` reports them. */
export interface MeshInfo {
  name: string;
  /** Welded vertices. */
  vertices: number;
  triangles: number;
  components: number;
  boundary_loops: number;
  boundary_edges: number;
  non_manifold_edges: number;
  /** Every edge has exactly two faces. */
  closed: boolean;
  degenerate_triangles: number;
  has_uvs: boolean;
  /** UV wedges (render vertices); 0 without UVs. */
  uv_wedges: number;
  has_texture: boolean;
  bbox_min: [number, number, number];
  bbox_max: [number, number, number];
  diagonal: number;
  /** What the import let through but the user should know (e.g. faces without UVs). */
  warnings: string[];
}

/** What the viewer draws: one render vertex per (solver vertex, UV wedge). */
export interface RenderBuffers {
  /** #R x 3 positions. */
  positions: Float32Array;
  /** #R x 3 area-weighted vertex normals. */
  normals: Float32Array;
  /** #R x 2 texture coordinates in glTF's convention (v = 0 at the image's top), or empty. */
  uvs: Float32Array;
  /** #F x 3 render-vertex indices; render triangle k is solver triangle k. */
  indices: Uint32Array;
  /** #R render vertex -> solver vertex. */
  renderToVertex: Uint32Array;
}

/** An encoded base-colour image, as the file brought it. */
export interface EncodedImage {
  bytes: Uint8Array;
  mime: string;
}

/** A point on a mesh surface: a face and barycentric coordinates (plus what follows from them). */
export interface SurfacePoint {
  face: number;
  barycentric: [number, number, number];
  position: [number, number, number];
  /** The solver vertex nearest to the point. */
  vertex: number;
  distance: number;
}

/** Where a file's bytes come from: fetched by the worker, or handed over (drag and drop). */
export type FileSource = { kind: 'url'; url: string } | { kind: 'bytes'; bytes: Uint8Array };

export interface NamedFile {
  name: string;
  source: FileSource;
}

export interface LoadedMesh {
  id: number;
  info: MeshInfo;
  buffers: RenderBuffers;
  /** The texture the file itself carries, or null. */
  texture: EncodedImage | null;
}

export type Request =
  | { op: 'load'; file: NamedFile; sideFiles: NamedFile[] }
  | { op: 'free'; id: number }
  | { op: 'closestPoint'; id: number; point: [number, number, number] }
  /** Measures a closed loop on mesh `id` and keeps it as the one `moveLoopPoint` edits. */
  | { op: 'measureLoop'; id: number; name: string; points: [number, number, number][]; measure: 'geodesic' | 'tape' }
  /** Moves one point of the loop last measured on mesh `id` (re-solving its two segments). */
  | { op: 'moveLoopPoint'; id: number; index: number; point: [number, number, number] }
  /** The sewing pattern of mesh `id` (a transferred garment): the SVG sheet and its figures. */
  | { op: 'pattern'; id: number; settings: PatternSettings }
  /** The same pattern tiled on `paper` as PDF bytes. */
  | { op: 'patternPdf'; id: number; settings: PatternSettings; paper: Paper }
  /** The built-in print `name` for mesh `id` as PNG bytes: the image its export embeds (the logo placed by `dab`). */
  | { op: 'builtInTexture'; id: number; name: string; dab: WeightDab | null };

/** How a pattern is made (issue 22; the core's `PatternOptions`). */
export interface PatternSettings {
  /** Metres per model unit (0.01 for a model in centimetres), > 0. */
  metresPerUnit: number;
  /** Seam allowance outside the sewing line, metres, >= 0. */
  seamAllowanceM: number;
  /** How many times a badly flattening panel may be cut in two (0: the UV charts as they are). */
  cutDepth: number;
  /** The user's seams (the job's `garments[i].seams`) and the worker's ids of the source garments they
   * were marked on, in job order (the core's `user_seams::SeamRequest`); none where left out. */
  seams?: SeamRequest;
}

/** User seams with the garments they are on: per garment (job order) its mesh id and its seams. */
export interface SeamRequest {
  garments: number[];
  seams: [number, number, number][][][];
}

export type Paper = 'a4' | 'letter';

/** The core's pattern figures (`pattern::figures`), lengths in metres. */
export interface PatternFigures {
  garment: string;
  sheet_m: [number, number];
  panels: { name: string; triangles: number; area_log_mean: number; edge_error_p95: number; flipped: number; width_m: number; height_m: number }[];
  seams: { label: string; panels: [string, string]; lengths_m: [number, number]; ease: number }[];
  openings: { panel: string; length_m: number }[];
}

/** A pattern as the solver made it: one SVG sheet (millimetres) and its figures. */
export interface Pattern {
  svg: string;
  figures: PatternFigures;
}

/** A loop as the solver measured it. */
export interface LoopMeasurement {
  /** In mesh units. */
  length: number;
  /** #Q x 3 positions of the closed polyline on the surface (first point not repeated). */
  path: number[];
  /** #P x 3 the loop's points, snapped to the surface. */
  points: number[];
}

/** What the transfer worker is asked: a job and the local (dropped) files it may name. */
export interface TransferRequest {
  jobText: string;
  jobName: string;
  /** URIs in the job are relative to this URL. */
  baseUri: string;
  /** Dropped files by the name the job uses for them. */
  localFiles: Record<string, Uint8Array>;
}

/** Starts the transfer worker's wasm ahead of the first run. */
export interface TransferWarmUp {
  warmUp: true;
}

/**
 * Re-solves the UVs of the first garment of the worker's last transfer with new dabs (its texture
 * editor, kept from that transfer): `dabsJson` is the job's whole `texture_weights` list.
 */
export interface TextureEditRequest {
  textureEdit: true;
  id: number;
  dabsJson: string;
}

export type TextureEditReply =
  | { type: 'texture'; id: number; ok: true; uvs: Float32Array; figures: string }
  | { type: 'texture'; id: number; ok: false; error: WireError };

/**
 * Issue 18: the garments of `jobText`, which differs from the worker's last transfer in its markers'
 * targets only, previewed from that transfer's kept stages (`Transferer.preview`).
 */
export interface MarkerPreviewRequest {
  markerPreview: true;
  id: number;
  jobText: string;
  jobName: string;
}

/** A garment's shape in a marker preview: positions and normals (3 per vertex) in its result glb's vertex order. */
export interface GarmentShape {
  positions: Float32Array;
  normals: Float32Array;
}

/** Per garment (job order) its shape; `report`: what the preview did (JSON). */
export type MarkerPreviewReply =
  | { type: 'preview'; id: number; ok: true; garments: GarmentShape[]; report: string; ms: number }
  | { type: 'preview'; id: number; ok: false; error: WireError };

/**
 * Asks the transfer worker about the job's bodies instead of transferring it (issue 17): `targets`
 * runs `suggest_job` (the targets the job leaves out, suggested), `frames` runs `body_frames` (the
 * bodies' symmetry planes, for the mirror). The job and its files travel as for a transfer.
 */
export interface SuggestRequest extends TransferRequest {
  suggest: 'targets' | 'frames';
}

/** `ms`: the whole run in the worker (fetching the files too); `coreMs`: the solver's call alone (reading the meshes, analysing the bodies, placing). */
export type SuggestReply = { type: 'suggest'; ok: true; text: string; ms: number; coreMs: number } | { type: 'suggest'; ok: false; error: WireError };

export type TransferReply =
  | SuggestReply
  | { type: 'progress'; line: string; atMs: number; memory?: HeapFigures }
  /** `glb`: the garments; `glbWithBody`: the same with the target body as a last node (the download's option). */
  | { type: 'done'; glb: Uint8Array; glbWithBody?: Uint8Array; report: string; deformedBodyGlb: Uint8Array; totalMs: number }
  | { type: 'error'; error: WireError };

/** The wasm heap at a progress line, in bytes (the solver's `memory_stats`; issue 7). */
export interface HeapFigures {
  /** The most the heap held since the previous line. */
  peak_bytes: number;
  /** Held now. */
  live_bytes: number;
  /** The wasm linear memory's size (it never shrinks). */
  linear_memory_bytes: number;
}

export type ResultOf<R extends Request> = R['op'] extends 'load'
  ? LoadedMesh
  : R['op'] extends 'closestPoint'
    ? SurfacePoint
    : R['op'] extends 'pattern'
      ? Pattern
      : R['op'] extends 'patternPdf' | 'builtInTexture'
        ? Uint8Array
        : null;

export type ErrorKind = 'input' | 'fetch' | 'init' | 'internal';

export interface WireError {
  kind: ErrorKind;
  message: string;
  /** The file at fault, where there is one. */
  file?: string;
  /** The worker cannot go on (the wasm instance trapped): the client replaces it. */
  fatal?: boolean;
}

export type Envelope = { seq: number } & Request;

export type Reply = { seq: number; ok: true; result: unknown } | { seq: number; ok: false; error: WireError };
