// The demo scenes: which files go on which side. URIs are relative to the app's own URL (the build is
// served from any path), like the job file's `uri`s (SPEC section 2).

/** A mesh file, and the texture to show when the file brings none. */
export interface AssetRef {
  uri: string;
  /** A texture file's URI, or the name of a built-in procedural texture ("checker"). */
  texture?: string;
}

/** A side's first view: the direction from the model's centre towards the camera (Y up). */
export type ViewDirection = readonly [number, number, number];

export interface Preset {
  id: string;
  label: string;
  /** The preset's job file (markers and loops), relative to the app; without one the job has none. */
  job?: string;
  source: { body: AssetRef; garments: AssetRef[]; view?: ViewDirection };
  target: { body: AssetRef; view?: ViewDirection };
}

export const BUILTIN_TEXTURES = ['checker', 'stripes', 'logo'] as const;
export type BuiltinTexture = (typeof BUILTIN_TEXTURES)[number];

const VIEW_DIRECTION: ViewDirection = [-0.55, 0.3, -1];

const HUMAN = { uri: 'assets/human/makehuman_base.obj' };
const SHIRT = { uri: 'assets/garments/shirt.obj', texture: 'checker' };
const PANTS = { uri: 'assets/garments/pants.obj', texture: 'stripes' };
const HUMAN_WITH_SHIRT: Preset['source'] = { body: HUMAN, garments: [SHIRT] };
// spot.obj names no material library: its texture comes from the preset.
const COW: Preset['target'] = {
  body: { uri: 'assets/quadrupeds/spot/spot.obj', texture: 'assets/quadrupeds/spot/spot.png' },
  view: VIEW_DIRECTION,
};

/**
 * Every job in public/presets/, each with its markers and loops (a unit test checks that none is
 * left out and that each one's meshes are the ones its job file names).
 */
export const PRESETS: readonly Preset[] = [
  { id: 'cow', label: 'Shirt: human to cow', job: 'presets/shirt-human-to-cow.job.json', source: HUMAN_WITH_SHIRT, target: COW },
  { id: 'fox', label: 'Shirt: human to fox', job: 'presets/shirt-human-to-fox.job.json', source: HUMAN_WITH_SHIRT, target: { body: { uri: 'assets/quadrupeds/fox/Fox.glb' } } },
  { id: 'pants-cow', label: 'Trousers: human to cow', job: 'presets/pants-human-to-cow.job.json', source: { body: HUMAN, garments: [PANTS] }, target: COW },
  {
    id: 'layered-cow',
    label: 'Trousers + shirt: human to cow',
    job: 'presets/shirt-and-pants-human-to-cow.job.json',
    source: { body: HUMAN, garments: [PANTS, SHIRT] },
    target: COW,
  },
  {
    id: 'layered-female',
    label: 'Trousers + shirt: human to female',
    job: 'presets/shirt-and-pants-human-to-female.job.json',
    source: { body: HUMAN, garments: [PANTS, SHIRT] },
    target: { body: { uri: 'assets/human/makehuman_female.obj' } },
  },
];

export const DEFAULT_PRESET_ID = 'cow';

/** The preset named `id`, or the default one when there is none by that name. */
export function presetById(id: string | null | undefined): Preset {
  const found = PRESETS.find((preset) => preset.id === id);
  return found ?? (PRESETS.find((preset) => preset.id === DEFAULT_PRESET_ID) as Preset);
}

/** A preset URI made absolute against the page (`document.baseURI`); https URLs stay as they are. */
export function resolveUri(uri: string, baseUri: string): string {
  return new URL(uri, baseUri).href;
}

export type TextureChoice =
  | { kind: 'embedded' }
  | { kind: 'file'; uri: string }
  | { kind: 'builtin'; name: BuiltinTexture }
  | { kind: 'none' };

/**
 * Which texture a mesh is shown with: the file's own when it has one, else the preset's (only where
 * the mesh has UVs to put it on), else none.
 */
export function textureChoice(ref: AssetRef, mesh: { hasEmbeddedTexture: boolean; hasUvs: boolean }): TextureChoice {
  if (!mesh.hasUvs) return { kind: 'none' };
  if (mesh.hasEmbeddedTexture) return { kind: 'embedded' };
  if (ref.texture === undefined || ref.texture === '') return { kind: 'none' };
  if ((BUILTIN_TEXTURES as readonly string[]).includes(ref.texture)) {
    return { kind: 'builtin', name: ref.texture as BuiltinTexture };
  }
  return { kind: 'file', uri: ref.texture };
}

/** What a side shows: its meshes in order (body first), and its first view. */
export interface SideContent {
  assets: { role: 'body' | 'garment'; ref: AssetRef }[];
  view?: ViewDirection;
}

export function sideContent(preset: Preset, side: 'source' | 'target'): SideContent {
  if (side === 'target') return { assets: [{ role: 'body', ref: preset.target.body }], view: preset.target.view };
  return {
    assets: [
      { role: 'body', ref: preset.source.body },
      ...preset.source.garments.map((ref) => ({ role: 'garment' as const, ref })),
    ],
    view: preset.source.view,
  };
}

/** True when two side contents load the same files the same way (so a switch can keep the side). */
export function sameSideContent(a: SideContent, b: SideContent): boolean {
  const key = (content: SideContent) =>
    JSON.stringify([content.assets.map(({ role, ref }) => [role, ref.uri, ref.texture ?? null]), content.view ?? null]);
  return key(a) === key(b);
}
