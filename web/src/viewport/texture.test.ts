import { describe, expect, it } from 'vitest';
import { imageOrientationFor, uvOriginOf } from './texture';

describe('UV origin', () => {
  it('is at the bottom for OBJ and at the top for glTF', () => {
    expect(uvOriginOf('spot.obj')).toBe('bottom');
    expect(uvOriginOf('assets/quadrupeds/fox/Fox.glb')).toBe('top');
    expect(uvOriginOf('scene.GLTF')).toBe('top');
  });

  it('flips the bitmap only for a bottom-origin mesh', () => {
    expect(imageOrientationFor('bottom')).toBe('flipY');
    expect(imageOrientationFor('top')).toBe('from-image');
  });
});
