import { describe, expect, it } from 'vitest';
import { sceneMeshes, readAttribute, withOnlyMesh, withTexcoords, withoutNode } from './glb';

/** A one-triangle glb with POSITION and TEXCOORD_0; `change` edits its JSON first. */
function triangleGlb(change: (json: Record<string, unknown>) => void = () => {}): Uint8Array {
  const positions = new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0]);
  const uvs = new Float32Array([0, 0, 1, 0, 0, 1]);
  const bin = new Uint8Array(positions.byteLength + uvs.byteLength);
  bin.set(new Uint8Array(positions.buffer), 0);
  bin.set(new Uint8Array(uvs.buffer), positions.byteLength);
  const json = {
    asset: { version: '2.0' },
    buffers: [{ byteLength: bin.length }],
    bufferViews: [
      { buffer: 0, byteOffset: 0, byteLength: 36 },
      { buffer: 0, byteOffset: 36, byteLength: 24 },
    ],
    accessors: [
      { bufferView: 0, componentType: 5126, count: 3, type: 'VEC3' },
      { bufferView: 1, componentType: 5126, count: 3, type: 'VEC2' },
    ],
    meshes: [{ primitives: [{ attributes: { POSITION: 0, TEXCOORD_0: 1 } }] }],
    nodes: [{ name: 'shirt', mesh: 0 }, { name: 'target_body', mesh: 0 }],
    scenes: [{ nodes: [0, 1] }],
    scene: 0,
  };
  change(json);
  let text = JSON.stringify(json);
  while (text.length % 4) text += ' ';
  const jsonBytes = new TextEncoder().encode(text);
  const total = 12 + 8 + jsonBytes.length + 8 + bin.length;
  const glb = new Uint8Array(total);
  const view = new DataView(glb.buffer);
  view.setUint32(0, 0x46546c67, true);
  view.setUint32(4, 2, true);
  view.setUint32(8, total, true);
  view.setUint32(12, jsonBytes.length, true);
  view.setUint32(16, 0x4e4f534a, true);
  glb.set(jsonBytes, 20);
  view.setUint32(20 + jsonBytes.length, bin.length, true);
  view.setUint32(24 + jsonBytes.length, 0x004e4942, true);
  glb.set(bin, 28 + jsonBytes.length);
  return glb;
}

describe('glb attributes', () => {
  it('reads the first primitive and rewrites its TEXCOORD_0 in a copy', () => {
    const glb = triangleGlb();
    expect([...readAttribute(glb, 'POSITION')]).toEqual([0, 0, 0, 1, 0, 0, 0, 1, 0]);
    const patched = withTexcoords(glb, new Float32Array([0.5, 0.5, 0.25, 0, 1, 1]));
    expect([...readAttribute(patched, 'TEXCOORD_0')]).toEqual([0.5, 0.5, 0.25, 0, 1, 1]);
    expect([...readAttribute(glb, 'TEXCOORD_0')]).toEqual([0, 0, 1, 0, 0, 1]);
    expect([...readAttribute(patched, 'POSITION')]).toEqual([0, 0, 0, 1, 0, 0, 0, 1, 0]);
  });

  it('takes a node out of the scene, keeping the rest byte for byte', () => {
    const glb = triangleGlb();
    const garments = withoutNode(glb, 'target_body');
    const view = new DataView(garments.buffer);
    expect(view.getUint32(8, true)).toBe(garments.length);
    const json = JSON.parse(new TextDecoder().decode(garments.subarray(20, 20 + view.getUint32(12, true))));
    expect(json.scenes).toEqual([{ nodes: [0] }]);
    expect(json.nodes[1].name).toBe('target_body');
    expect([...readAttribute(garments, 'TEXCOORD_0')]).toEqual([...readAttribute(glb, 'TEXCOORD_0')]);
    expect(() => withoutNode(garments, 'target_body')).toThrow(/no node named target_body/);
  });

  it('keeps one mesh of a layered result in the scene, and the nodes without a mesh', () => {
    const layered = triangleGlb((json) => {
      json.meshes = [{ primitives: [{ attributes: { POSITION: 0, TEXCOORD_0: 1 } }] }, { primitives: [{ attributes: { POSITION: 0 } }] }];
      json.nodes = [{ name: 'pants', mesh: 0 }, { name: 'shirt', mesh: 1 }, { name: 'root_joint' }];
      json.scenes = [{ nodes: [0, 1, 2] }];
    });
    expect(sceneMeshes(layered)).toEqual([0, 1]);
    expect(sceneMeshes(withoutNode(layered, 'shirt'))).toEqual([0]);
    const scene = (glb: Uint8Array) => {
      const view = new DataView(glb.buffer, glb.byteOffset);
      return JSON.parse(new TextDecoder().decode(glb.subarray(20, 20 + view.getUint32(12, true)))).scenes[0].nodes;
    };
    expect(scene(withOnlyMesh(layered, 0))).toEqual([0, 2]);
    expect(scene(withOnlyMesh(layered, 1))).toEqual([1, 2]);
    expect([...readAttribute(withOnlyMesh(layered, 1), 'POSITION')]).toEqual([0, 0, 0, 1, 0, 0, 0, 1, 0]);
    expect(() => withOnlyMesh(layered, 2)).toThrow(/no node drawing mesh 2/);
  });

  it('says what is wrong with a glb it cannot patch', () => {
    expect(() => readAttribute(new Uint8Array(24), 'POSITION')).toThrow(/no "glTF" magic/);
    expect(() => readAttribute(triangleGlb(), 'NORMAL')).toThrow(/no NORMAL/);
    expect(() => withTexcoords(triangleGlb(), new Float32Array(4))).toThrow(/2 UVs for the glb's 3/);
  });
});
