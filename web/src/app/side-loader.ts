// Loading what each side of the job shows (issue 19: was part of app.ts): a side's meshes load at
// once in the session's solver (dropped files first, else fetched), with their textures; the side
// shows when all are in, and a load that a newer one overtook, or one that failed, leaves nothing
// behind (its meshes freed, the failure shown once). A side whose content did not change is not
// loaded again.
import { type Texture, Vector3 } from 'three';
import { inBackground } from '../background';
import type { Job } from '../job/job';
import type { LocalFiles } from '../files';
import { type SideContent, resolveUri } from '../presets';
import type { SolverClient } from '../solver/client';
import { SolverInternalError } from '../solver/errors';
import type { LoadedMesh } from '../solver/protocol';
import { type AppState, SIDES, type SideId } from '../state';
import { MeshView } from '../viewport/mesh-view';
import { preparePicking } from '../viewport/picking';
import { pixelsTexture } from '../viewport/texture';
import { DEFAULT_VIEW_DIRECTION, type Viewport } from '../viewport/viewport';
import { contentKey, sideContentOf } from './side-content';
import { type TextureSources, textureFor } from './textures';

type SideAsset = SideContent['assets'][number];

export interface SideLoaderHost {
  readonly state: AppState;
  readonly solver: SolverClient;
  readonly viewports: Record<SideId, Viewport>;
  readonly files: LocalFiles;
  readonly baseUri: string;
  readonly textureSources: TextureSources;
  job(): Job;
  /** Whether source garments are drawn see-through now (the tool in use picks on the body). */
  garmentsGhosted(): boolean;
  /** `side`'s meshes are about to go (its measurements and, on the target, the result go with them). */
  clearing(side: SideId): void;
  /** `side` shows its new meshes (`body`: its body's view). */
  loaded(side: SideId, body: MeshView | undefined): void;
  showError(error: unknown): void;
}

export class SideLoader {
  private readonly loadedKey: Record<SideId, string | null> = { source: null, target: null };
  private readonly loads: Record<SideId, Promise<void>> = { source: Promise.resolve(), target: Promise.resolve() };
  /** A 1-pixel image with which the garment shader is compiled in the target view ahead of the first result. */
  private prewarmed: Texture | null = null;

  constructor(private readonly host: SideLoaderHost) {}

  /** Resolves when both sides show what the job names (loaded or failed). */
  async loadMeshes(): Promise<void> {
    const job = this.host.job();
    for (const side of SIDES) {
      const content = sideContentOf(job, side);
      const key = contentKey(content);
      if (this.loadedKey[side] === key) continue;
      this.loadedKey[side] = key;
      this.loads[side] = this.loadSide(side, content);
    }
    await this.settled();
  }

  /** Resolves when the loads started so far are over. */
  async settled(): Promise<void> {
    await Promise.all(SIDES.map((side) => this.loads[side]));
  }

  /** The next `loadMeshes` loads `side` again (its meshes are gone: the solver restarted, a file changed). */
  forget(side: SideId): void {
    this.loadedKey[side] = null;
  }

  /** Reloads the sides that use any of `names` (files just dropped that the job already named). */
  async reloadFiles(names: string[]): Promise<void> {
    const job = this.host.job();
    for (const side of SIDES) {
      const uses = sideContentOf(job, side).assets.some((asset) => names.includes(asset.ref.uri) || names.includes(asset.ref.texture ?? ''));
      if (uses) this.forget(side);
    }
    await this.loadMeshes();
  }

  private clearSide(side: SideId): void {
    const { state, solver, viewports } = this.host;
    for (const asset of state.sides[side].assets) inBackground(solver.freeMesh(asset.solverId), 'freeing a mesh in the solver');
    this.host.clearing(side);
    viewports[side].clear();
    state.clear(side);
  }

  private async loadSide(side: SideId, { assets, view }: SideContent): Promise<void> {
    const { state, solver } = this.host;
    this.clearSide(side);
    const generation = state.beginLoad(side);
    const viewport = this.host.viewports[side];
    // All meshes of a side load at once (the worker queues them); the side shows when all are in.
    const settled = await Promise.allSettled(assets.map((asset) => this.loadAsset(asset)));
    if (performance.getEntriesByName(`app:${side}-meshes`).length === 0) performance.mark(`app:${side}-meshes`);
    const failure = settled.find((result): result is PromiseRejectedResult => result.status === 'rejected');
    const loaded = settled.flatMap((result) => (result.status === 'fulfilled' ? [result.value] : []));
    if (failure || !state.isCurrent(side, generation)) {
      for (const { loaded: mesh, view: meshView } of loaded) {
        meshView.dispose();
        inBackground(solver.freeMesh(mesh.id), 'freeing a mesh in the solver');
      }
      if (failure && state.failLoad(side, generation, String(failure.reason))) {
        this.host.showError(failure.reason);
      }
      return;
    }
    for (const [index, { loaded: mesh, view: meshView }] of loaded.entries()) {
      const asset = assets[index] as SideAsset;
      state.addAsset(side, generation, { role: asset.role, uri: asset.ref.uri, solverId: mesh.id, info: mesh.info });
      if (asset.role === 'garment') meshView.setGhosted(this.host.garmentsGhosted());
      viewport.add(meshView);
    }
    const body = viewport.contents.find((meshView) => meshView.role === 'body');
    if (body) preparePicking(body.object);
    viewport.frame(viewport.contentBounds(), view ? new Vector3(...view) : DEFAULT_VIEW_DIRECTION);
    if (side === 'target' && !this.prewarmed) {
      // a 1-pixel image: the garment shader with a map compiles here, not at the result's first frame
      this.prewarmed = pixelsTexture(new Uint8ClampedArray([255, 255, 255, 255]), 'prewarm');
      viewport.prewarm(MeshView.materialFor('garment', this.prewarmed));
    }
    state.finishLoad(side, generation);
    this.host.loaded(side, body);
  }

  private async loadAsset(asset: SideAsset): Promise<{ loaded: LoadedMesh; view: MeshView }> {
    const { files, solver } = this.host;
    const local = files.get(asset.ref.uri);
    const loaded = local ? await solver.loadMesh(asset.ref.uri, local, files.othersThan(asset.ref.uri)) : await solver.loadMeshFromUrl(resolveUri(asset.ref.uri, this.host.baseUri));
    let texture: Texture | null = null;
    try {
      texture = await textureFor(asset.ref, loaded, this.host.job(), this.host.textureSources);
      return { loaded, view: viewOf(loaded, asset, texture) };
    } catch (error) {
      texture?.dispose();
      inBackground(solver.freeMesh(loaded.id), 'freeing a mesh in the solver');
      throw error;
    }
  }
}

/** The view of a loaded mesh; buffers that disagree are the solver's bug, reported as such. */
function viewOf(loaded: LoadedMesh, asset: SideAsset, texture: Texture | null): MeshView {
  try {
    return new MeshView(loaded, asset.role, texture);
  } catch (error) {
    if (error instanceof RangeError) {
      throw new SolverInternalError(`the solver's render buffers disagree: ${error.message}`, asset.ref.uri);
    }
    throw error;
  }
}
