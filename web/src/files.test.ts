import { describe, expect, it } from 'vitest';
import { assignDrop, filesNeeded } from './files';

describe('assignDrop', () => {
  it('puts the garment in the garments slot and the bodies in drop order', () => {
    const plan = assignDrop(['makehuman_base.obj', 'shirt.obj', 'spot.obj', 'spot.png', 'notes.txt'], 'source');
    expect(plan.meshes).toEqual([
      { name: 'makehuman_base.obj', slot: 'source_body' },
      { name: 'shirt.obj', slot: 'garments' },
      { name: 'spot.obj', slot: 'target_body' },
    ]);
    expect(plan.sideFiles).toEqual(['spot.png']);
    expect(plan.unknown).toEqual(['notes.txt']);
  });

  it('sends one body to the side it was dropped on, and keeps a .gltf with its .bin', () => {
    expect(assignDrop(['Fox.glb'], 'target').meshes).toEqual([{ name: 'Fox.glb', slot: 'target_body' }]);
    expect(assignDrop(['Fox.glb'], 'source').meshes).toEqual([{ name: 'Fox.glb', slot: 'source_body' }]);
    const gltf = assignDrop(['horse.gltf', 'horse.bin', 'job.job.json'], null);
    expect(gltf.meshes).toEqual([{ name: 'horse.gltf', slot: 'source_body' }]);
    expect(gltf.sideFiles).toEqual(['horse.bin']);
    expect(gltf.jobs).toEqual(['job.job.json']);
  });
});

describe('filesNeeded', () => {
  const text = (s: string) => new TextEncoder().encode(s);
  const stored = new Map<string, Uint8Array>([
    ['model.gltf', text(JSON.stringify({ buffers: [{ uri: 'buffers/a.bin' }], images: [{ uri: 'tex/skin.png' }] }))],
    ['buffers/a.bin', new Uint8Array(4)],
    ['tex/skin.png', new Uint8Array(4)],
    ['shirt.obj', text('mtllib mats/shirt.mtl\nv 0 0 0\n')],
    ['mats/shirt.mtl', text('newmtl a\nmap_Kd print.png\n')],
    ['mats/print.png', new Uint8Array(4)],
    ['old-body.obj', text('v 0 0 0\n')],
  ]);

  it('keeps what the job names and, transitively, what those files name, relative to their folder', () => {
    const needed = filesNeeded(['model.gltf', 'shirt.obj', 'not-stored.obj'], (name) => stored.get(name));
    expect([...needed].sort()).toEqual(['buffers/a.bin', 'mats/print.png', 'mats/shirt.mtl', 'model.gltf', 'shirt.obj', 'tex/skin.png']);
    expect(needed.has('old-body.obj')).toBe(false);
  });
});
