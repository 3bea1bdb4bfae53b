// The textures the views draw meshes with (issue 19: was part of app.ts): a mesh's own (embedded,
// or a file the job names, dropped or fetched), or a built-in print (checker, stripes, a logo placed
// by the garment's first dab).
import type { Texture } from 'three';
import type { LocalFiles } from '../files';
import type { Job } from '../job/job';
import { type AssetRef, resolveUri, textureChoice } from '../presets';
import { FetchError } from '../solver/errors';
import type { LoadedMesh, RenderBuffers } from '../solver/protocol';
import { checkerTexture } from '../viewport/checker';
import { logoPlacement, proceduralPixels } from '../viewport/procedural';
import { decodeTexture, pixelsTexture } from '../viewport/texture';

/** Where files come from: the ones dropped on the page, else `baseUri`. */
export interface TextureSources {
  readonly files: LocalFiles;
  readonly baseUri: string;
}

/** A built-in print for garment `index` of `job` (the logo placed on `garment`'s UVs by its first dab). */
export function proceduralTexture(name: 'checker' | 'stripes' | 'logo', garment: RenderBuffers | null, job: Job, index = 0): Texture {
  if (name === 'checker') return checkerTexture();
  const dab = job.texture_weights.find((d) => d.garment === index);
  const placement = name === 'logo' && garment && garment.uvs.length > 0 ? logoPlacement(garment, dab) : null;
  return pixelsTexture(proceduralPixels(name, placement), name);
}

/** The texture the asset `ref` of `job` is drawn with, once loaded as `loaded`; null for none. */
export async function textureFor(ref: AssetRef, loaded: LoadedMesh, job: Job, sources: TextureSources): Promise<Texture | null> {
  const choice = textureChoice(ref, { hasEmbeddedTexture: loaded.texture !== null, hasUvs: loaded.info.has_uvs });
  switch (choice.kind) {
    case 'none':
      return null;
    case 'builtin': {
      const garment = job.garments.findIndex((g) => g.uri === ref.uri);
      const dab = job.texture_weights.find((d) => d.garment === garment);
      return choice.name === 'logo' ? pixelsTexture(proceduralPixels('logo', logoPlacement(loaded.buffers, dab)), 'logo') : proceduralTexture(choice.name, null, job);
    }
    case 'embedded': {
      const image = loaded.texture as NonNullable<LoadedMesh['texture']>;
      return decodeTexture(new Blob([image.bytes as BlobPart], { type: image.mime }), loaded.info.name);
    }
    case 'file': {
      const local = sources.files.get(choice.uri);
      if (local) return decodeTexture(new Blob([local as BlobPart]), choice.uri);
      const url = resolveUri(choice.uri, sources.baseUri);
      const response = await fetch(url).catch((error: unknown) => {
        throw new FetchError(`${url}: ${String(error)}`, choice.uri);
      });
      if (!response.ok) throw new FetchError(`${url}: HTTP ${response.status}`, choice.uri);
      return decodeTexture(await response.blob(), choice.uri);
    }
  }
}
