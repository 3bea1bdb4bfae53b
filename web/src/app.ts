// The app: wires the state, the two viewports, the figures panels and the solver client. Loading a
// side asks the solver worker for each mesh, builds its view, and frames the camera on the result.
import { type Texture, Vector3 } from 'three';
import {
  type AssetRef,
  type Preset,
  type SideContent,
  resolveUri,
  sameSideContent,
  sideContent,
  textureChoice,
} from './presets';
import { FetchError, SolverInternalError } from './solver/errors';
import type { SolverClient } from './solver/client';
import type { LoadedMesh } from './solver/protocol';
import { type AppState, SIDES, type SideId } from './state';
import type { ErrorList } from './ui/errors';
import { renderFigures } from './ui/figures';
import { checkerTexture } from './viewport/checker';
import { MeshView } from './viewport/mesh-view';
import { decodeTexture } from './viewport/texture';
import { DEFAULT_VIEW_DIRECTION, type Viewport } from './viewport/viewport';

export interface SideDom {
  section: HTMLElement;
  figures: HTMLElement;
}

export interface AppParts {
  state: AppState;
  solver: SolverClient;
  viewports: Record<SideId, Viewport>;
  sides: Record<SideId, SideDom>;
  errors: ErrorList;
  /** The URL preset URIs are relative to. */
  baseUri: string;
}

type SideAsset = SideContent['assets'][number];

export class App {
  private readonly state: AppState;
  private readonly solver: SolverClient;

  constructor(private readonly parts: AppParts) {
    this.state = parts.state;
    this.solver = parts.solver;
    this.state.subscribe(() => this.reflectState());
    this.solver.onReset = () => {
      // The worker was replaced: the meshes of loaded sides are gone with it. (A side still loading
      // fails by itself: its requests were rejected.)
      for (const side of SIDES) {
        if (this.state.sides[side].status !== 'ready') continue;
        this.parts.viewports[side].clear();
        this.state.clear(side);
        this.parts.errors.show(new SolverInternalError(`the solver restarted after a crash; the ${side} side was cleared`));
      }
    };
  }

  /**
   * Loads both sides of `preset`; resolves when both have finished (or failed). A side that already
   * shows what the preset asks for is kept as it is (camera included).
   */
  async loadPreset(preset: Preset): Promise<void> {
    const previous = this.state.preset;
    this.state.setPreset(preset);
    await Promise.all(
      SIDES.map((side) => {
        const content = sideContent(preset, side);
        const unchanged =
          previous !== null &&
          this.state.sides[side].status === 'ready' &&
          sameSideContent(sideContent(previous, side), content);
        return unchanged ? Promise.resolve() : this.loadSide(side, content);
      }),
    );
  }

  clearSide(side: SideId): void {
    for (const asset of this.state.sides[side].assets) void this.solver.freeMesh(asset.solverId).catch(() => {});
    this.parts.viewports[side].clear();
    this.state.clear(side);
  }

  private async loadSide(side: SideId, { assets, view }: SideContent): Promise<void> {
    this.clearSide(side);
    const generation = this.state.beginLoad(side);
    const viewport = this.parts.viewports[side];
    // All meshes of a side load at once (the worker queues them); the side shows when all are in.
    const settled = await Promise.allSettled(assets.map((asset) => this.loadAsset(asset)));
    const failure = settled.find((result): result is PromiseRejectedResult => result.status === 'rejected');
    const loaded = settled.flatMap((result) => (result.status === 'fulfilled' ? [result.value] : []));
    if (failure || !this.state.isCurrent(side, generation)) {
      for (const { loaded: mesh, view } of loaded) {
        view.dispose();
        void this.solver.freeMesh(mesh.id).catch(() => {});
      }
      if (failure && this.state.failLoad(side, generation, String(failure.reason))) {
        this.parts.errors.show(failure.reason);
      }
      return;
    }
    for (const [index, { loaded: mesh, view }] of loaded.entries()) {
      const asset = assets[index] as SideAsset;
      this.state.addAsset(side, generation, { role: asset.role, uri: asset.ref.uri, solverId: mesh.id, info: mesh.info });
      viewport.add(view);
    }
    viewport.frame(viewport.contentBounds(), view ? new Vector3(...view) : DEFAULT_VIEW_DIRECTION);
    this.state.finishLoad(side, generation);
  }

  private async loadAsset(asset: SideAsset): Promise<{ loaded: LoadedMesh; view: MeshView }> {
    const url = resolveUri(asset.ref.uri, this.parts.baseUri);
    const loaded = await this.solver.loadMeshFromUrl(url);
    let texture: Texture | null = null;
    try {
      texture = await this.textureFor(asset.ref, loaded);
      return { loaded, view: viewOf(loaded, asset, texture) };
    } catch (error) {
      texture?.dispose();
      void this.solver.freeMesh(loaded.id).catch(() => {});
      throw error;
    }
  }

  private async textureFor(ref: AssetRef, loaded: LoadedMesh): Promise<Texture | null> {
    const choice = textureChoice(ref, { hasEmbeddedTexture: loaded.texture !== null, hasUvs: loaded.info.has_uvs });
    switch (choice.kind) {
      case 'none':
        return null;
      case 'builtin':
        return checkerTexture();
      case 'embedded': {
        const image = loaded.texture as NonNullable<LoadedMesh['texture']>;
        return decodeTexture(new Blob([image.bytes as BlobPart], { type: image.mime }), loaded.info.name);
      }
      case 'file': {
        const url = resolveUri(choice.uri, this.parts.baseUri);
        const response = await fetch(url).catch((error: unknown) => {
          throw new FetchError(`${url}: ${String(error)}`, choice.uri);
        });
        if (!response.ok) throw new FetchError(`${url}: HTTP ${response.status}`, choice.uri);
        return decodeTexture(await response.blob(), choice.uri);
      }
    }
  }

  private reflectState(): void {
    for (const side of SIDES) {
      const sideState = this.state.sides[side];
      const dom = this.parts.sides[side];
      if (dom.section.dataset.state !== sideState.status) dom.section.dataset.state = sideState.status;
      renderFigures(
        dom.figures,
        sideState.assets.map((asset) => ({ role: asset.role, info: asset.info })),
      );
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
