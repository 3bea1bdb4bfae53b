// Just enough of a glTF binary for the brush: read and rewrite the first primitive's float
// attributes. A re-solved texture changes only the garment's TEXCOORD_0, so the download is patched
// in place (same vertex order as the texture editor's UVs) instead of being exported again.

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

/** Where attribute `name` of the first primitive lies in the glb's bytes, or an error naming why not. */
function locate(glb: Uint8Array, name: string): { offset: number; count: number; width: number } {
  const view = new DataView(glb.buffer, glb.byteOffset, glb.byteLength);
  if (glb.byteLength < 20 || view.getUint32(0, true) !== 0x46546c67) throw new RangeError('not a glTF binary (no "glTF" magic)');
  const jsonLength = view.getUint32(12, true);
  const json = JSON.parse(new TextDecoder().decode(glb.subarray(20, 20 + jsonLength))) as GltfJson;
  const binStart = 20 + jsonLength + 8;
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
