// Base-colour textures from encoded bytes (a file's own image, or a preset's fallback image).
// Decoded with createImageBitmap, off the main thread.
//
// UV convention: the core hands every mesh's UVs over in glTF's convention (v = 0 at the image's top;
// it flips OBJ's v on import), so an image is uploaded as it is, first row at v = 0, whatever the
// mesh's format.
import { CanvasTexture, RepeatWrapping, SRGBColorSpace, Texture } from 'three';
import { textureAnisotropy } from './viewport';

export async function decodeTexture(image: Blob, name = ''): Promise<Texture> {
  const bitmap = await createImageBitmap(image, { imageOrientation: 'from-image' });
  const texture = new Texture(bitmap);
  texture.flipY = false; // three cannot flip a bitmap; none is needed in glTF's convention
  texture.colorSpace = SRGBColorSpace;
  texture.anisotropy = textureAnisotropy();
  // Garment prints tile (the export's sampler repeats): UVs outside [0, 1] must not smear the edge.
  texture.wrapS = RepeatWrapping;
  texture.wrapT = RepeatWrapping;
  texture.name = name;
  texture.needsUpdate = true;
  return texture;
}

/** Frees a texture's GPU copy and, for a bitmap, its decoded pixels. */
export function disposeTexture(texture: Texture): void {
  const image: unknown = texture.image;
  texture.dispose();
  if (typeof ImageBitmap !== 'undefined' && image instanceof ImageBitmap) image.close();
}

/** Pixels (row 0 at v = 0) as a repeating, mipmapped sRGB texture drawn into a canvas. */
export function pixelsTexture(pixels: Uint8ClampedArray<ArrayBuffer>, name: string): CanvasTexture {
  const size = Math.round(Math.sqrt(pixels.length / 4));
  const canvas = document.createElement('canvas');
  canvas.width = size;
  canvas.height = size;
  const context = canvas.getContext('2d');
  if (!context) throw new Error(`no 2D canvas context for the ${name} texture`);
  context.putImageData(new ImageData(pixels, size, size), 0, 0);
  const texture = new CanvasTexture(canvas);
  texture.flipY = false; // row 0 at v = 0, as the solver's UVs want it
  texture.colorSpace = SRGBColorSpace;
  texture.wrapS = RepeatWrapping;
  texture.wrapT = RepeatWrapping;
  texture.anisotropy = textureAnisotropy();
  texture.name = name;
  return texture;
}

