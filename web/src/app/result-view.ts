// The transfer's result on the target view (issue 19: was part of app.ts): its garments drawn with
// the print the export embeds, the View panel's toggles on them (before/after UVs, the distortion and
// penetration heat maps, the scale field on the source body), the brush's tint and footprint, and
// picks on the result mapped back to the source garment. It knows the views and the solver's mesh
// store, not the job's history nor the transfer's run.
import { DoubleSide, type Object3D, type Raycaster, type Texture, Vector3 } from 'three';
import type { Job, Vec3, WeightDab } from '../job/job';
import type { SolverClient } from '../solver/client';
import { sceneMeshes, withOnlyMesh } from '../solver/glb';
import type { GarmentShape, LoadedMesh, RenderBuffers } from '../solver/protocol';
import type { TransferResult } from '../solver/transfer-client';
import { vertexWeights } from '../tools/brush-tool';
import { triangleGrowth } from '../viewport/brush-cursor';
import { resultToSourceCorners, triangleAnisotropy } from '../viewport/heat-map';
import { MeshView } from '../viewport/mesh-view';
import { pickSurface, verticesInside } from '../viewport/picking';
import { isProcedural } from '../viewport/procedural';
import { decodeTexture } from '../viewport/texture';
import type { Viewport } from '../viewport/viewport';
import { inBackground } from '../background';
import { distortionColours, gatherPositions, gatherUvs, glbOrderOf, penetratingRenderVertices, penetrationColours, scaleFieldColours } from './result-math';
import { type TextureSources, builtInPrint, textureFor } from './textures';

/** What the views show beside the plain result: the toggles of the View panel. */
export interface DisplayOptions {
  /** The result with its re-solved UVs ("after") or the source UVs carried along ("before"). */
  uvs: 'after' | 'before';
  /** A heat map on the result: texture anisotropy per triangle, or garment vertices inside the body. */
  heat: 'none' | 'distortion' | 'penetration';
  /** The transfer's scale field as a heat map on the source body. */
  scaleField: boolean;
}

/** The transferred first garment as drawn, with what the toggles and the brush need. */
interface ShownResult {
  view: MeshView;
  buffers: RenderBuffers;
  /** The source garment's render buffers, and result render vertex -> source render vertex. */
  source: RenderBuffers | null;
  corners: Uint32Array | null;
  afterUvs: Float32Array;
  beforeUvs: Float32Array | null;
  /** Result render vertex -> vertex of the glb's first primitive (the texture editor's order), or null. */
  glbOrder: Uint32Array | null;
  /** Computed when first shown. */
  anisotropy: { after?: Float32Array; before?: Float32Array };
  inside?: Uint8Array;
  scaleValues: number[] | null;
}

/** What the result view reads from the app. */
export interface ResultViewHost {
  readonly solver: SolverClient;
  readonly viewports: { source: Viewport; target: Viewport };
  readonly textureSources: TextureSources;
  /** The job as it is now (a print's texture may be replaced meanwhile). */
  job(): Job;
  /** The loaded body of a side, or undefined while it loads. */
  bodyView(side: 'source' | 'target'): MeshView | undefined;
  showError(error: unknown): void;
}

export class ResultView {
  display: DisplayOptions = { uvs: 'after', heat: 'none', scaleField: false };
  /** One line per shown heat map: what its colours span (for the View panel). */
  legend: string[] = [];
  private shown: ShownResult | null = null;
  /** A layered result's further garments (the first is `shown.view`), each with its own texture. */
  private layers: { view: MeshView; solverId: number }[] = [];
  /**
   * Per garment view (the first, then the layers): render vertex -> vertex of its glb primitive (the
   * order a marker preview's positions come in), and the shape the transfer gave it (restored when a
   * preview is dropped). Null where the glb's vertices could not be matched (no preview then).
   */
  private previewable: { view: MeshView; order: Uint32Array; positions: Float32Array; normals: Float32Array }[] | null = null;
  private solverId: number | null = null;

  constructor(private readonly host: ResultViewHost) {}

  /** Whether a result is drawn. */
  get present(): boolean {
    return this.shown !== null;
  }

  /** Whether the brush, the distortion view and the before/after toggle work on it (it maps onto the source's first garment). */
  get mapsOntoSource(): boolean {
    return this.shown?.source != null && this.shown.corners !== null;
  }

  /** The result's garments' objects, the first garment first (for the animation player). */
  get objects(): Object3D[] {
    return this.shown ? [this.shown.view.object, ...this.layers.map((l) => l.view.object)] : [];
  }

  /** The print each garment of the result is drawn with, in the job's order (null: none). */
  get prints(): (string | null)[] {
    return this.shown ? [this.shown.view, ...this.layers.map((l) => l.view)].map((v) => v.currentTexture?.name ?? null) : [];
  }

  /** The result's UVs as drawn now (#R x 2), or null without a result. */
  get drawnUvs(): Float32Array | null {
    return this.shown ? (this.shown.view.object.geometry.getAttribute('uv')?.array as Float32Array | undefined) ?? null : null;
  }

  /**
   * Draws `result` of `job` in place of the one shown (its meshes loaded in the session's solver):
   * each garment with the print its export embeds.
   */
  async show(job: Job, result: TransferResult): Promise<void> {
    const { solver } = this.host;
    // The glb is parsed in the session worker; here only its buffers are wrapped (no copy). A layered
    // result holds one mesh per garment: each is loaded and drawn on its own, with its own texture;
    // the first (the innermost) is the one the brush and the toggles work on.
    const meshes = sceneMeshes(result.glb);
    const layers = meshes.length > 1 ? meshes.map((mesh) => withOnlyMesh(result.glb, mesh)) : [result.glb.slice()];
    const loaded = await solver.loadMesh('result.glb', layers[0] ?? result.glb.slice());
    const garment = job.garments[0] ?? { uri: 'result.glb' };
    const source = this.sourceGarmentBuffers();
    let corners: Uint32Array | null = null;
    try {
      corners = source ? resultToSourceCorners(loaded.buffers, source) : null;
    } catch {
      corners = null; // a result whose garment does not match the source's first: no brush, no before/after
    }
    const texture = await this.resultTexture(garment, loaded, job);
    const view = new MeshView(loaded, 'garment', texture);
    view.object.name = 'result';
    const further: { view: MeshView; solverId: number }[] = [];
    const furtherBuffers: RenderBuffers[] = [];
    for (let k = 1; k < layers.length; k++) {
      const layer = await solver.loadMesh(`result-${k}.glb`, layers[k] as Uint8Array);
      const layerTexture = await this.resultTexture(job.garments[k] ?? { uri: `result-${k}.glb` }, layer, job, k);
      const layerView = new MeshView(layer, 'garment', layerTexture);
      layerView.object.name = `result ${k}`;
      further.push({ view: layerView, solverId: layer.id });
      furtherBuffers.push(layer.buffers);
    }
    // `layers` went to the worker (their buffers are detached): the orders read the result's own glb
    const layerGlb = (k: number): Uint8Array => (meshes.length > 1 ? withOnlyMesh(result.glb, meshes[k] as number) : result.glb);
    const views = [{ view, buffers: loaded.buffers }, ...further.map((layer, k) => ({ view: layer.view, buffers: furtherBuffers[k] as RenderBuffers }))];
    const orders = views.map(({ buffers }, k) => glbOrderOf(layerGlb(k), buffers));
    this.clear();
    this.previewable = orders.every((order) => order !== null)
      ? views.map(({ view, buffers }, k) => ({ view, order: orders[k] as Uint32Array, positions: buffers.positions.slice(), normals: buffers.normals.slice() }))
      : null;
    this.layers = further;
    this.solverId = loaded.id;
    const scale = (result.report.scale ?? {}) as { values?: unknown };
    this.shown = {
      view,
      buffers: loaded.buffers,
      source,
      corners,
      afterUvs: loaded.buffers.uvs,
      beforeUvs: source && corners && source.uvs.length > 0 ? gatherUvs(source.uvs, corners) : null,
      glbOrder: corners ? glbOrderOf(result.glb, loaded.buffers) : null,
      anisotropy: {},
      scaleValues: Array.isArray(scale.values) ? (scale.values as number[]) : null,
    };
    // The penetration view shows the vertices the report counts (SPEC's signed distance, on the
    // garment as written); the view's own test only where the result does not map onto the source.
    const counted = penetratingRenderVertices(result.report, corners, source?.renderToVertex ?? null);
    if (counted) this.shown.inside = counted;
  }

  /** Whether a marker move's preview can be drawn on the shown result. */
  get previews(): boolean {
    return this.previewable !== null && this.previewable.length > 0;
  }

  /**
   * Draws a marker move's preview (issue 18): per garment (job order) its positions and normals in
   * its glb's vertex order. False when the shown result cannot take it (its garments differ).
   */
  showPreview(garments: readonly GarmentShape[]): boolean {
    const views = this.previewable;
    if (!views || garments.length !== views.length) return false;
    for (const [k, { view, order }] of views.entries()) {
      const garment = garments[k] as GarmentShape;
      view.setPositions(gatherVectors(garment.positions, order), gatherVectors(garment.normals, order));
    }
    this.host.viewports.target.requestRender();
    return true;
  }

  /** Puts back the shape the transfer gave (a drag cancelled), with the View panel's toggles. */
  endPreview(): void {
    for (const { view, positions, normals } of this.previewable ?? []) view.setPositions(positions.slice(), normals.slice());
    this.applyDisplay();
    this.host.viewports.target.requestRender();
  }

  /** Adds the shown result's views to the target viewport (after `show` and the toggles are on). */
  async addToViewport(): Promise<void> {
    if (!this.shown) return;
    const target = this.host.viewports.target;
    await target.addPrepared(this.shown.view);
    for (const layer of this.layers) await target.addPrepared(layer.view);
  }

  /** Takes the result off the target view and frees its meshes in the solver. */
  clear(): void {
    const { viewports, solver } = this.host;
    if (this.shown) viewports.target.remove(this.shown.view);
    if (this.solverId !== null) inBackground(solver.freeMesh(this.solverId), 'freeing a mesh in the solver');
    for (const layer of this.layers) {
      viewports.target.remove(layer.view);
      inBackground(solver.freeMesh(layer.solverId), 'freeing a mesh in the solver');
    }
    this.layers = [];
    this.previewable = null;
    this.solverId = null;
    this.shown = null;
  }

  /** Draws the first garment with `texture` (its owner disposes of it). */
  setPrint(texture: Texture): void {
    this.shown?.view.setTexture(texture, false);
  }

  /**
   * The texture editor's re-solved UVs (in the glb's vertex order) on the first garment; false when
   * the result does not map onto the source (nothing to place them by).
   */
  setSolvedUvs(uvs: Float32Array): boolean {
    const shown = this.shown;
    if (!shown?.glbOrder) return false;
    shown.afterUvs = gatherUvs(uvs, shown.glbOrder);
    shown.anisotropy = {};
    return true;
  }

  /**
   * The result's texture: the image the export embeds, so the view shows the print the download has,
   * at its density (issue 23: the preview drew the checker 3.85 times denser on the cow, 13 on a
   * lion). Only a result whose glb carries no image falls back to the app's built-in.
   */
  private async resultTexture(garment: Job['garments'][number], loaded: LoadedMesh, job: Job, index = 0): Promise<Texture | null> {
    if (!loaded.info.has_uvs) return null;
    if (loaded.texture) {
      return decodeTexture(new Blob([loaded.texture.bytes as BlobPart], { type: loaded.texture.mime }), garment.texture ?? 'image');
    }
    const sourceGarment = sourceGarmentId(this.host.viewports.source, index);
    if (isProcedural(garment.texture) && sourceGarment !== null) return builtInPrint(this.host.textureSources, sourceGarment, garment.texture, job, index);
    try {
      return await textureFor({ uri: garment.uri, texture: garment.texture }, loaded, this.host.job(), this.host.textureSources);
    } catch (error) {
      this.host.showError(error);
      return null;
    }
  }

  /** The first source garment's render buffers, read back from its drawn geometry. */
  private sourceGarmentBuffers(): RenderBuffers | null {
    const view = this.host.viewports.source.contents.find((v) => v.role === 'garment');
    if (!view) return null;
    const geometry = view.object.geometry;
    const uv = geometry.getAttribute('uv');
    return {
      positions: geometry.getAttribute('position').array as Float32Array,
      normals: geometry.getAttribute('normal').array as Float32Array,
      uvs: uv ? (uv.array as Float32Array) : new Float32Array(0),
      indices: geometry.getIndex()?.array as Uint32Array,
      renderToVertex: view.renderToVertex,
    };
  }

  /** Puts the toggles on the views: the result's UVs and heat map, the scale field on the source. */
  applyDisplay(): void {
    const legend: string[] = [];
    const shown = this.shown;
    const { uvs, heat, scaleField } = this.display;
    if (shown) {
      const before = uvs === 'before' && shown.beforeUvs !== null;
      shown.view.setUvs(before ? (shown.beforeUvs as Float32Array) : shown.afterUvs);
      // The print is drawn as exported (resultTexture): the same image at the same density.
      let colours: Float32Array | null = null;
      let per: 'triangle' | 'vertex' = 'triangle';
      if (heat === 'distortion' && shown.source && shown.corners) {
        const key = before ? 'before' : 'after';
        const values = (shown.anisotropy[key] ??= triangleAnisotropy(shown.buffers, shown.source, shown.corners, before ? (shown.beforeUvs as Float32Array) : shown.afterUvs));
        const map = distortionColours(values, shown.buffers, key);
        colours = map.colours;
        legend.push(map.legend);
      } else if (heat === 'penetration') {
        const body = this.host.bodyView('target');
        if (body) {
          // The vertices the report counts (SPEC's signed distance, on the garment as written), where
          // the result maps onto the source garment; the view's own test only where it does not.
          shown.inside ??= verticesInside(shown.buffers.positions, body.object, 0.001 * body.info.diagonal);
          const map = penetrationColours(shown.inside);
          colours = map.colours;
          per = 'vertex';
          legend.push(map.legend);
        }
      }
      shown.view.setHeatMap(colours, per);
    }
    const body = this.host.bodyView('source');
    // Only a view that changed is drawn again: on a software GL a frame of each view in one task is
    // what the long-task test catches at the end of a transfer.
    const sourceChanged = body !== undefined && (body.showsHeatMap || scaleField);
    if (body) {
      const values = scaleField ? shown?.scaleValues : null;
      if (values && values.length > 0) {
        const map = scaleFieldColours(values, body.renderToVertex);
        body.setHeatMap(map.colours, 'vertex');
        legend.push(map.legend);
      } else {
        body.setHeatMap(null, 'vertex');
        if (scaleField) legend.push('scale field: run Transfer first (the scale stage computes it)');
      }
    }
    if (heat !== 'none' && !shown) legend.push(`${heat}: run Transfer first`);
    else if (heat === 'distortion' && !shown?.corners) legend.push('distortion: shown for a single garment only');
    this.legend = legend;
    if (shown) this.host.viewports.target.requestRender();
    if (sourceChanged) this.host.viewports.source.requestRender();
  }

  /** The first garment tinted by the brush's weights (`dabs` on `garment`; 1 = untinted), or untinted (null). */
  tint(brush: { dabs: WeightDab[]; garment: number } | null): void {
    const shown = this.shown;
    if (!shown) return;
    if (!brush || !shown.source || !shown.corners) {
      shown.view.setTint(null);
      return;
    }
    const positions = gatherPositions(shown.source.positions, shown.corners);
    const weights = vertexWeights(positions, brush.dabs, brush.garment);
    const tint = new Float32Array(weights.length * 3);
    for (const [k, w] of weights.entries()) {
      const t = Math.min(1, (w - 1) / 20);
      tint.set([1, 1 - 0.45 * t, 1 - 0.8 * t], 3 * k);
    }
    shown.view.setTint(tint);
    this.host.viewports.target.requestRender();
  }

  /** The point of the source garment under `ray` on the result (the brush paints there), or null. */
  pickOnSource(ray: Raycaster): Vec3 | null {
    const shown = this.shown;
    if (!shown?.source || !shown.corners) return null;
    const pick = pickSurface(shown.view.object, ray, DoubleSide);
    if (!pick) return null;
    const point = [0, 0, 0];
    for (let c = 0; c < 3; c++) {
      const corner = shown.corners[shown.buffers.indices[3 * pick.face + c] as number] as number;
      const weight = pick.barycentric[c] as number;
      for (let axis = 0; axis < 3; axis++) point[axis] = (point[axis] as number) + weight * (shown.source.positions[3 * corner + axis] as number);
    }
    return point as Vec3;
  }

  /**
   * Where a dab of `radius` (a share of the source garment's size) lands on the result under `ray`:
   * the point, the normal on the eye's side, and the radius scaled by how much the triangle there
   * grew; null off the garment.
   */
  footprintAt(ray: Raycaster, eye: Vector3, radius: number): { position: Vector3; normal: Vector3; radius: number } | null {
    const shown = this.shown;
    if (!shown?.source || !shown.corners) return null;
    const pick = pickSurface(shown.view.object, ray, DoubleSide);
    if (!pick) return null;
    const { source, corners, buffers } = shown;
    const after = [0, 1, 2].map((c) => new Vector3().fromArray(buffers.positions, 3 * (buffers.indices[3 * pick.face + c] as number))) as [Vector3, Vector3, Vector3];
    const before = [0, 1, 2].map((c) => new Vector3().fromArray(source.positions, 3 * (corners[buffers.indices[3 * pick.face + c] as number] as number))) as [Vector3, Vector3, Vector3];
    const normal = after[1].clone().sub(after[0]).cross(after[2].clone().sub(after[0]));
    // the side of the garment the eye is on
    if (normal.dot(eye.clone().sub(after[0])) < 0) normal.negate();
    return { position: new Vector3(...pick.position), normal, radius: radius * triangleGrowth(after, before) };
  }
}

/** The solver id of source garment `index` (job order) as loaded in `source`, or null. */
export function sourceGarmentId(source: Viewport, index: number): number | null {
  return source.contents.filter((v) => v.role === 'garment')[index]?.solverId ?? null;
}

/** `values` (3 per vertex) gathered by `order` (render vertex -> vertex). */
function gatherVectors(values: Float32Array, order: Uint32Array): Float32Array {
  const out = new Float32Array(order.length * 3);
  for (let k = 0; k < order.length; k++) {
    const from = 3 * (order[k] as number);
    if (from + 2 >= values.length) throw new RangeError(`a preview of ${values.length / 3} vertices for a garment of more`);
    out[3 * k] = values[from] as number;
    out[3 * k + 1] = values[from + 1] as number;
    out[3 * k + 2] = values[from + 2] as number;
  }
  return out;
}
