// The textures the views draw meshes with (issue 19: was part of app.ts): a mesh's own (embedded,
// or a file the job names, dropped or fetched), or a built-in print (checker, stripes, a logo placed
// by the garment's first dab), which the solver draws: the same image the export embeds, so the
// preview shows the download's print (issues 19 and 23: one renderer of the print).
import type { Texture } from 'three';
import type { LocalFiles } from '../files';
import type { Job, WeightDab } from '../job/job';
import { type AssetRef, resolveUri, textureChoice } from '../presets';
import { FetchError } from '../solver/errors';
import type { LoadedMesh } from '../solver/protocol';
import { decodeTexture } from '../viewport/texture';

/** Where files come from (the ones dropped on the page, else `baseUri`) and who draws the built-in prints. */
export interface TextureSources {
  readonly files: LocalFiles;
  readonly baseUri: string;
  readonly solver: { builtInTexture(id: number, name: string, dab: WeightDab | null): Promise<Uint8Array> };
}

/** The built-in print `name` for the solver's mesh `meshId`, garment `index` of `job` (its first dab places the logo). */
export async function builtInPrint(sources: TextureSources, meshId: number, name: 'checker' | 'stripes' | 'logo', job: Job, index: number): Promise<Texture> {
  const dab = job.texture_weights.find((d) => d.garment === index) ?? null;
  const png = await sources.solver.builtInTexture(meshId, name, dab);
  return decodeTexture(new Blob([png as BlobPart], { type: 'image/png' }), name);
}

/** The texture the asset `ref` of `job` is drawn with, once loaded as `loaded`; null for none. */
export async function textureFor(ref: AssetRef, loaded: LoadedMesh, job: Job, sources: TextureSources): Promise<Texture | null> {
  const choice = textureChoice(ref, { hasEmbeddedTexture: loaded.texture !== null, hasUvs: loaded.info.has_uvs });
  switch (choice.kind) {
    case 'none':
      return null;
    case 'builtin':
      return builtInPrint(sources, loaded.id, choice.name, job, Math.max(0, job.garments.findIndex((g) => g.uri === ref.uri)));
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
