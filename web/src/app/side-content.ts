// What each side of the app shows for a job (issue 19: was part of app.ts): the meshes and textures
// a side loads, the key that tells whether it changed, the bodies' display textures (a preset's
// image where the job names none) and the file stems the panels name things by.
import type { Job, MeshRef } from '../job/job';
import { PRESETS, type SideContent } from '../presets';
import type { SideId } from '../state';

/** The meshes (and their textures) side `side` of `job` loads, and the preset's view direction. */
export function sideContentOf(job: Job, side: SideId): SideContent {
  if (side === 'target') {
    return { assets: [{ role: 'body', ref: { uri: job.target_body.uri, ...bodyTexture(job.target_body) } }], view: presetView(job.target_body.uri) };
  }
  return {
    assets: [
      { role: 'body', ref: { uri: job.source_body.uri, ...bodyTexture(job.source_body) } },
      ...job.garments.map((garment) => ({ role: 'garment' as const, ref: { ...garment } })),
    ],
  };
}

/** A side's content as a key: equal keys load the same meshes. */
export function contentKey(content: SideContent): string {
  return JSON.stringify([content.assets.map(({ role, ref }) => [role, ref.uri, ref.texture ?? null]), content.view ?? null]);
}

/**
 * A body's display texture: the job's (`target_body.texture`), else a preset's for the same file
 * (spot.obj names no material: its preset gives the image).
 */
export function bodyTexture({ uri, texture }: MeshRef): { texture?: string } {
  if (texture) return { texture };
  for (const preset of PRESETS) {
    for (const body of [preset.source.body, preset.target.body]) {
      if (body.uri === uri && body.texture) return { texture: body.texture };
    }
  }
  return {};
}

/**
 * `job` with each body's texture as the view shows it where the job names none (a preset's image for
 * its file), so the +body download wears what is on screen (issue 23: the cow lost spot.png).
 */
export function withShownBodyTextures(job: Job): Job {
  const shown = (body: MeshRef): MeshRef => (body.texture ? body : { ...body, ...bodyTexture(body) });
  return { ...job, source_body: shown(job.source_body), target_body: shown(job.target_body) };
}

export function presetView(uri: string): SideContent['view'] {
  return PRESETS.find((preset) => preset.target.body.uri === uri)?.target.view;
}

export function stemOf(uri: string): string {
  const name = uri.slice(uri.lastIndexOf('/') + 1).split(/[?#]/, 1)[0] ?? uri;
  return name.replace(/\.[^.]*$/, '');
}
