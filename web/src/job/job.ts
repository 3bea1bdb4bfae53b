// The job (SPEC section 2, version 1) as the app holds it: plain, immutable data that serialises to
// the `*.job.json` the command line reads. URIs are relative to the app's URL (presets, public/
// files), https URLs, or the bare name of a file the user dropped.

export type Vec3 = [number, number, number];

export interface MeshRef {
  uri: string;
  /** A body's texture (a file, a data URI or a built-in name) for a mesh file that brings none:
   * shown on the body and exported with it (+body). */
  texture?: string;
}

export interface GarmentRef {
  uri: string;
  texture?: string;
  /** Seams the user marked (extra cut lines for the sewing pattern): each a polyline of garment
   * vertices' positions in the garment's own coordinates, 2 points or more. */
  seams?: Vec3[][];
}

/** Fewest points of a seam (the core's `user_seams`). */
export const MIN_SEAM_POINTS = 2;

export interface MarkerPair {
  source: Vec3;
  target: Vec3;
  name?: string;
}

export type LoopMeasure = 'geodesic' | 'tape';

export interface LoopPair {
  name: string;
  source: Vec3[];
  target: Vec3[];
  measure?: LoopMeasure;
}

export interface WeightDab {
  garment: number;
  center: Vec3;
  radius: number;
  weight: number;
}

export interface Job {
  version: 1;
  source_body: MeshRef;
  garments: GarmentRef[];
  target_body: MeshRef;
  markers: MarkerPair[];
  loops: LoopPair[];
  texture_weights: WeightDab[];
  options: Record<string, unknown>;
}

export const JOB_KEYS = [
  'version',
  'source_body',
  'garments',
  'target_body',
  'markers',
  'loops',
  'texture_weights',
  'options',
] as const;

/** The side of a job a point belongs to. */
export type JobSide = 'source' | 'target';

/** A refused job file: the message names the file and what is wrong. */
export class JobFormatError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'JobFormatError';
  }
}

/**
 * Reads a job file's text, checking what the app relies on (the solver checks the rest when the job
 * runs): version 1, the three mesh slots, points as finite 3-vectors, no unknown keys.
 *
 * @throws JobFormatError naming `fileName` and the key at fault.
 */
export function parseJob(text: string, fileName: string): Job {
  let raw: unknown;
  try {
    raw = JSON.parse(text);
  } catch (error) {
    throw new JobFormatError(`${fileName}: not valid JSON: ${(error as Error).message}`);
  }
  return checkJob(raw, fileName);
}

/** `parseJob` for already-parsed JSON. */
export function checkJob(raw: unknown, fileName: string): Job {
  const fail = (what: string): never => {
    throw new JobFormatError(`${fileName}: ${what}`);
  };
  if (!isObject(raw)) fail('a job is a JSON object');
  const json = raw as Record<string, unknown>;
  const unknown = Object.keys(json).filter((key) => !(JOB_KEYS as readonly string[]).includes(key));
  if (unknown.length > 0) fail(`unknown key ${unknown.map((key) => `"${key}"`).join(', ')}`);
  if (json.version !== 1) fail(`job version ${String(json.version)} is not supported (this app reads version 1)`);
  const meshRef = (value: unknown, key: string): MeshRef => {
    if (!isObject(value) || typeof value.uri !== 'string' || value.uri === '') fail(`"${key}" needs a "uri"`);
    return { uri: (value as { uri: string }).uri };
  };
  const bodyRef = (value: unknown, key: string): MeshRef => {
    const ref = meshRef(value, key);
    const body = value as Record<string, unknown>;
    const unknownKeys = Object.keys(body).filter((k) => k !== 'uri' && k !== 'texture');
    if (unknownKeys.length > 0) fail(`unknown key ${unknownKeys.map((k) => `"${key}.${k}"`).join(', ')}`);
    if (body.texture !== undefined) {
      if (typeof body.texture !== 'string' || body.texture === '') fail(`${key}.texture is not a file name, a data URI or a built-in texture's name`);
      ref.texture = body.texture as string;
    }
    return ref;
  };
  const point = (value: unknown, where: string): Vec3 => {
    if (!Array.isArray(value) || value.length !== 3 || !value.every((v) => typeof v === 'number' && Number.isFinite(v))) {
      fail(`${where} is not a point [x, y, z] of finite numbers`);
    }
    return [...(value as number[])] as Vec3;
  };
  const list = (key: string): unknown[] => {
    const value = json[key];
    if (value === undefined) return [];
    if (!Array.isArray(value)) fail(`"${key}" is not a list`);
    return value as unknown[];
  };
  if (!Array.isArray(json.garments) || json.garments.length === 0) fail('"garments" needs at least one garment');
  const garments = (json.garments as unknown[]).map((value, k) => {
    const ref: GarmentRef = meshRef(value, `garments[${k}]`);
    const texture = (value as { texture?: unknown }).texture;
    if (texture !== undefined) {
      if (typeof texture !== 'string') fail(`garments[${k}].texture is not a string`);
      ref.texture = texture as string;
    }
    const seams = (value as { seams?: unknown }).seams;
    if (seams !== undefined) {
      if (!Array.isArray(seams)) fail(`garments[${k}].seams is not a list`);
      ref.seams = (seams as unknown[]).map((seam, s) => {
        if (!Array.isArray(seam) || seam.length < MIN_SEAM_POINTS) fail(`garments[${k}].seams[${s}] needs at least ${MIN_SEAM_POINTS} points`);
        return (seam as unknown[]).map((p, i) => point(p, `garments[${k}].seams[${s}][${i}]`));
      });
    }
    return ref;
  });
  const markers = list('markers').map((value, k) => {
    if (!isObject(value)) fail(`markers[${k}] is not an object`);
    const marker = value as Record<string, unknown>;
    const pair: MarkerPair = { source: point(marker.source, `markers[${k}].source`), target: point(marker.target, `markers[${k}].target`) };
    if (typeof marker.name === 'string') pair.name = marker.name;
    return pair;
  });
  const loops = list('loops').map((value, k) => {
    if (!isObject(value)) fail(`loops[${k}] is not an object`);
    const loop = value as Record<string, unknown>;
    if (typeof loop.name !== 'string') fail(`loops[${k}] needs a "name"`);
    const points = (side: JobSide): Vec3[] => {
      const list = loop[side] ?? [];
      if (!Array.isArray(list)) fail(`loops[${k}].${side} is not a list of points`);
      return (list as unknown[]).map((p, i) => point(p, `loops[${k}].${side}[${i}]`));
    };
    const pair: LoopPair = { name: loop.name as string, source: points('source'), target: points('target') };
    if (loop.measure !== undefined) {
      if (loop.measure !== 'geodesic' && loop.measure !== 'tape') fail(`loops[${k}].measure is "geodesic" or "tape"`);
      pair.measure = loop.measure as LoopMeasure;
    }
    return pair;
  });
  const texture_weights = list('texture_weights').map((value, k) => {
    if (!isObject(value)) fail(`texture_weights[${k}] is not an object`);
    const dab = value as Record<string, unknown>;
    return {
      garment: Number(dab.garment),
      center: point(dab.center, `texture_weights[${k}].center`),
      radius: Number(dab.radius),
      weight: Number(dab.weight),
    };
  });
  const options = json.options === undefined ? {} : json.options;
  if (!isObject(options)) fail('"options" is not an object');
  return {
    version: 1,
    source_body: bodyRef(json.source_body, 'source_body'),
    garments,
    target_body: bodyRef(json.target_body, 'target_body'),
    markers,
    loops,
    texture_weights,
    options: structuredClone(options as Record<string, unknown>),
  };
}

/** The job file's text: keys in SPEC order, two-space indent, a final newline. */
export function serialiseJob(job: Job): string {
  const ordered: Record<string, unknown> = {};
  for (const key of JOB_KEYS) ordered[key] = job[key];
  return `${JSON.stringify(ordered, null, 2)}\n`;
}

/**
 * The job with each mesh and texture URI that is relative to `jobUrl` rewritten relative to
 * `appBase` (a preset's job file lives in presets/, the app's URIs are relative to the app).
 * Absolute URLs, data URIs and built-in texture names stay as they are.
 */
export function rebaseJob(job: Job, jobUrl: string, appBase: string, builtinTextures: readonly string[]): Job {
  const rebase = (uri: string): string => {
    if (/^[a-z][a-z0-9+.-]*:/i.test(uri)) return uri;
    const absolute = new URL(uri, jobUrl);
    const base = new URL(appBase);
    if (absolute.origin !== base.origin) return absolute.href;
    const baseDir = base.pathname.slice(0, base.pathname.lastIndexOf('/') + 1);
    if (!absolute.pathname.startsWith(baseDir)) return absolute.href;
    return decodeURIComponent(absolute.pathname.slice(baseDir.length));
  };
  const rebaseTexture = (texture: string): string => (builtinTextures.includes(texture) ? texture : rebase(texture));
  const rebaseBody = (body: MeshRef): MeshRef => ({ uri: rebase(body.uri), ...(body.texture !== undefined ? { texture: rebaseTexture(body.texture) } : {}) });
  return {
    ...job,
    source_body: rebaseBody(job.source_body),
    target_body: rebaseBody(job.target_body),
    garments: job.garments.map((garment) => {
      const out: GarmentRef = { uri: rebase(garment.uri) };
      if (garment.texture !== undefined) out.texture = rebaseTexture(garment.texture);
      if (garment.seams !== undefined) out.seams = structuredClone(garment.seams);
      return out;
    }),
  };
}

/** A job with the given meshes and nothing drawn yet. */
export function emptyJob(source: MeshRef, garments: GarmentRef[], target: MeshRef): Job {
  return {
    version: 1,
    source_body: { ...source },
    garments: garments.map((garment) => ({ ...garment })),
    target_body: { ...target },
    markers: [],
    loops: [],
    texture_weights: [],
    options: {},
  };
}

/** Why the job cannot run yet (an unfinished loop), or null. */
export function jobProblem(job: Job): string | null {
  if (job.markers.length < 3) {
    return `place at least 3 marker pairs (Markers, M: a point on the source, then its partner on the target); the job has ${job.markers.length}`;
  }
  for (const loop of job.loops) {
    for (const side of ['source', 'target'] as const) {
      if (loop.source.length + loop.target.length > 0 && loop[side].length < 2) {
        return `loop "${loop.name}" has ${loop[side].length} point(s) on the ${side} body: it needs at least 2 (3 or more go round)`;
      }
    }
  }
  return null;
}

function isObject(value: unknown): value is Record<string, unknown> {
  return typeof value === 'object' && value !== null && !Array.isArray(value);
}
