// Just enough of a glTF binary for the brush and the downloads: read and rewrite the first
// primitive's float attributes (a re-solved texture changes only the garment's TEXCOORD_0, so the
// download is patched in place, in the texture editor's vertex order, instead of being exported
// again), and take a node out of the scene (the transfer exports the garments with the target body
// as a last node; the garments alone are that file without it).

interface Accessor {
  bufferView?: number;
  byteOffset?: number;
  componentType: number;
  count: number;
  type: string;
}

interface GltfJson {
  meshes?: { primitives?: { attributes?: Record<string, number> }[] }[];
  accessors?: Accessor[];
  bufferViews?: { byteOffset?: number; byteLength: number; byteStride?: number }[];
}

const FLOAT = 5126;
const WIDTH: Record<string, number> = { VEC2: 2, VEC3: 3 };

interface GlbParts {
  json: GltfJson & { nodes?: { name?: string; mesh?: number }[]; scenes?: { nodes?: number[] }[] };
  bin: Uint8Array;
}

function split(glb: Uint8Array): GlbParts {
  const view = new DataView(glb.buffer, glb.byteOffset, glb.byteLength);
  if (glb.byteLength < 20 || view.getUint32(0, true) !== 0x46546c67) throw new RangeError('not a glTF binary (no "glTF" magic)');
  const jsonLength = view.getUint32(12, true);
  const json = JSON.parse(new TextDecoder().decode(glb.subarray(20, 20 + jsonLength))) as GlbParts['json'];
  const binAt = 20 + jsonLength;
  const bin = binAt + 8 <= glb.byteLength ? glb.subarray(binAt + 8, binAt + 8 + view.getUint32(binAt, true)) : new Uint8Array(0);
  return { json, bin };
}

function join({ json, bin }: GlbParts): Uint8Array {
  let text = JSON.stringify(json);
  while (text.length % 4 !== 0) text += ' ';
  const jsonBytes = new TextEncoder().encode(text);
  const binLength = Math.ceil(bin.length / 4) * 4;
  const total = 12 + 8 + jsonBytes.length + (bin.length > 0 ? 8 + binLength : 0);
  const out = new Uint8Array(total);
  const view = new DataView(out.buffer);
  view.setUint32(0, 0x46546c67, true);
  view.setUint32(4, 2, true);
  view.setUint32(8, total, true);
  view.setUint32(12, jsonBytes.length, true);
  view.setUint32(16, 0x4e4f534a, true); // JSON
  out.set(jsonBytes, 20);
  if (bin.length > 0) {
    view.setUint32(20 + jsonBytes.length, binLength, true);
    view.setUint32(24 + jsonBytes.length, 0x004e4942, true); // BIN
    out.set(bin, 28 + jsonBytes.length);
  }
  return out;
}

/**
 * `glb` with the root node named `name` taken out of every scene (its data stays in the buffer, as
 * an unused object). The transfer's with-body export minus its `target_body` node is the garments.
 * @throws RangeError when no scene holds such a node.
 */
export function withoutNode(glb: Uint8Array, name: string): Uint8Array {
  const parts = split(glb);
  const index = parts.json.nodes?.findIndex((node) => node.name === name) ?? -1;
  const scenes = parts.json.scenes ?? [];
  if (index < 0 || !scenes.some((scene) => scene.nodes?.includes(index))) throw new RangeError(`the glb's scene has no node named ${name}`);
  for (const scene of scenes) scene.nodes = (scene.nodes ?? []).filter((node) => node !== index);
  return join(parts);
}

/**
 * The meshes the glb's scenes draw, in the order of their root nodes (the transfer writes one mesh
 * per garment, in the job's order; a mesh left in the buffer but out of the scene is not counted).
 */
export function sceneMeshes(glb: Uint8Array): number[] {
  const { json } = split(glb);
  const meshes: number[] = [];
  for (const scene of json.scenes ?? []) {
    for (const n of scene.nodes ?? []) {
      const mesh = json.nodes?.[n]?.mesh;
      if (mesh !== undefined && !meshes.includes(mesh)) meshes.push(mesh);
    }
  }
  return meshes;
}

/**
 * `glb` with only mesh `mesh` in its scenes: root nodes that draw another mesh are taken out (nodes
 * without a mesh, such as a skeleton's root, stay). A layered transfer's result is one garment per
 * mesh; this is one garment of it, to be drawn with its own texture.
 * @throws RangeError when no scene holds a node drawing that mesh.
 */
export function withOnlyMesh(glb: Uint8Array, mesh: number): Uint8Array {
  const parts = split(glb);
  const nodes = parts.json.nodes ?? [];
  const scenes = parts.json.scenes ?? [];
  if (!scenes.some((scene) => scene.nodes?.some((n) => nodes[n]?.mesh === mesh))) throw new RangeError(`the glb's scene has no node drawing mesh ${mesh}`);
  for (const scene of scenes) scene.nodes = (scene.nodes ?? []).filter((n) => nodes[n]?.mesh === undefined || nodes[n]?.mesh === mesh);
  return join(parts);
}

/** Where attribute `name` of the first primitive lies in the glb's bytes, or an error naming why not. */
function locate(glb: Uint8Array, name: string): { offset: number; count: number; width: number } {
  const { json, bin } = split(glb);
  const binStart = bin.byteOffset - glb.byteOffset;
  const index = json.meshes?.[0]?.primitives?.[0]?.attributes?.[name];
  const accessor = index === undefined ? undefined : json.accessors?.[index];
  if (!accessor || accessor.bufferView === undefined) throw new RangeError(`the glb's first primitive has no ${name}`);
  const width = WIDTH[accessor.type];
  const bufferView = json.bufferViews?.[accessor.bufferView];
  if (accessor.componentType !== FLOAT || !width || !bufferView) throw new RangeError(`${name} is not a float VEC2/VEC3 attribute`);
  if (bufferView.byteStride !== undefined && bufferView.byteStride !== width * 4) throw new RangeError(`${name} is interleaved (stride ${bufferView.byteStride})`);
  const offset = binStart + (bufferView.byteOffset ?? 0) + (accessor.byteOffset ?? 0);
  if (offset + accessor.count * width * 4 > glb.byteLength) throw new RangeError(`${name} runs past the end of the glb`);
  return { offset, count: accessor.count, width };
}

/** A copy of attribute `name` (e.g. "TEXCOORD_0", "POSITION") of the glb's first primitive. */
export function readAttribute(glb: Uint8Array, name: string): Float32Array {
  const { offset, count, width } = locate(glb, name);
  return new Float32Array(glb.slice(offset, offset + count * width * 4).buffer);
}

/**
 * A copy of `glb` with its first primitive's TEXCOORD_0 replaced by `uvs` (#N x 2).
 * @throws RangeError when the counts differ or the glb has no such attribute.
 */
export function withTexcoords(glb: Uint8Array, uvs: Float32Array): Uint8Array {
  const { offset, count, width } = locate(glb, 'TEXCOORD_0');
  if (uvs.length !== count * width) throw new RangeError(`${uvs.length / 2} UVs for the glb's ${count}`);
  const out = glb.slice();
  out.set(new Uint8Array(uvs.buffer, uvs.byteOffset, uvs.byteLength), offset);
  return out;
}
