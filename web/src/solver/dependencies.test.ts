import { describe, expect, it } from 'vitest';
import { extensionOf, fileNameOf, referencedFiles } from './dependencies';

const bytes = (text: string) => new TextEncoder().encode(text);

describe('referencedFiles', () => {
  it("lists a .gltf's external buffers and images, not its data URIs", () => {
    const gltf = JSON.stringify({
      buffers: [{ uri: 'scene.bin', byteLength: 10 }, { uri: 'data:application/octet-stream;base64,AAAA' }],
      images: [{ uri: 'textures/base%20color.png' }, { bufferView: 2, mimeType: 'image/png' }, { uri: 'scene.bin' }],
    });
    expect(referencedFiles('scene.gltf', bytes(gltf))).toEqual(['scene.bin', 'textures/base color.png']);
  });

  it("lists an .obj's material libraries and an .mtl's base-colour map", () => {
    const obj = '# cube\nmtllib cube.mtl extra.mtl\nv 0 0 0\nusemtl skin\nf 1 1 1\n';
    expect(referencedFiles('cube.OBJ', bytes(obj))).toEqual(['cube.mtl', 'extra.mtl']);
    const mtl = 'newmtl skin\nKd 1 1 1\nmap_Kd -s 1 1 1 textures\\skin.png\r\nmap_Bump bump.png\n';
    expect(referencedFiles('cube.mtl', bytes(mtl))).toEqual(['textures/skin.png']);
  });

  it('finds nothing in a self-contained or unreadable file', () => {
    expect(referencedFiles('Fox.glb', new Uint8Array([0x67, 0x6c, 0x54, 0x46]))).toEqual([]);
    expect(referencedFiles('broken.gltf', bytes('{ not json'))).toEqual([]);
    expect(referencedFiles('spot.obj', bytes('v 0 0 0\nvt 0 0\nf 1/1 1/1 1/1\n'))).toEqual([]);
  });
});

describe('file names', () => {
  it('takes the extension and the last segment of a URL', () => {
    expect(extensionOf('http://host/a/Fox.GLB?v=2')).toBe('glb');
    expect(extensionOf('README')).toBe('');
    expect(fileNameOf('http://host/a/base%20color.png#x')).toBe('base color.png');
    expect(fileNameOf('textures/skin.png')).toBe('skin.png');
  });
});
