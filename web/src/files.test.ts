import { describe, expect, it } from 'vitest';
import { assignDrop } from './files';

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
