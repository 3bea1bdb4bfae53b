// The built-in garment prints by name. The solver draws them (`procedural_texture.rs`, through the
// session worker's `builtInTexture`): the preview shows the very image the export embeds, so the app
// has no second renderer of the checker, the stripes or the logo (issue 19).

export const PROCEDURAL_TEXTURES = ['checker', 'stripes', 'logo'] as const;
export type ProceduralTexture = (typeof PROCEDURAL_TEXTURES)[number];

/** Whether a job's texture reference names a built-in print. */
export function isProcedural(name: string | undefined): name is ProceduralTexture {
  return (PROCEDURAL_TEXTURES as readonly (string | undefined)[]).includes(name);
}
