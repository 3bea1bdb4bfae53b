// Base-colour textures from encoded bytes (a file's own image, or a preset's fallback image).
// Decoded with createImageBitmap, off the main thread.
import { SRGBColorSpace, Texture } from 'three';
import { extensionOf } from '../solver/dependencies';

/** Where v = 0 lies in a format's UV convention: OBJ puts it at the image's bottom, glTF at its top. */
export type UvOrigin = 'bottom' | 'top';

export function uvOriginOf(meshFileName: string): UvOrigin {
  const ext = extensionOf(meshFileName);
  return ext === 'gltf' || ext === 'glb' ? 'top' : 'bottom';
}

/**
 * An ImageBitmap is uploaded as it is (three ignores `flipY` for bitmaps), its first row at v = 0;
 * so a bottom-origin (OBJ) mesh wants the bitmap flipped.
 */
export function imageOrientationFor(origin: UvOrigin): ImageOrientation {
  return origin === 'bottom' ? 'flipY' : 'from-image';
}

export async function decodeTexture(image: Blob, origin: UvOrigin, name = ''): Promise<Texture> {
  const bitmap = await createImageBitmap(image, { imageOrientation: imageOrientationFor(origin) });
  const texture = new Texture(bitmap);
  texture.flipY = false;
  texture.colorSpace = SRGBColorSpace;
  texture.anisotropy = 8;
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
