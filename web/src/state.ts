// What the app holds, apart from how it is drawn: the preset, and per side its status and the solver
// meshes loaded. Each load of a side has a generation, so results that arrive after the side was
// cleared or reloaded are recognised as stale and dropped (their meshes freed by the caller).
import type { MeshRole } from './viewport/mesh-view';
import type { MeshInfo } from './solver/protocol';
import type { Preset } from './presets';

export const SIDES = ['source', 'target'] as const;
export type SideId = (typeof SIDES)[number];
export type SideStatus = 'empty' | 'loading' | 'ready' | 'error';

export interface LoadedAsset {
  role: MeshRole;
  uri: string;
  solverId: number;
  info: MeshInfo;
}

export interface SideState {
  status: SideStatus;
  generation: number;
  assets: LoadedAsset[];
  error: string | null;
}

export type Listener = (state: AppState) => void;

export class AppState {
  preset: Preset | null = null;
  readonly sides: Record<SideId, SideState> = {
    source: emptySide(0),
    target: emptySide(0),
  };
  private readonly listeners = new Set<Listener>();

  /** Both sides loaded. */
  get ready(): boolean {
    return SIDES.every((side) => this.sides[side].status === 'ready');
  }

  get failed(): boolean {
    return SIDES.some((side) => this.sides[side].status === 'error');
  }

  subscribe(listener: Listener): () => void {
    this.listeners.add(listener);
    return () => this.listeners.delete(listener);
  }

  setPreset(preset: Preset): void {
    this.preset = preset;
    this.emit();
  }

  /** Starts a new load of `side`, dropping what it held; returns the load's generation. */
  beginLoad(side: SideId): number {
    const generation = this.sides[side].generation + 1;
    this.sides[side] = { ...emptySide(generation), status: 'loading' };
    this.emit();
    return generation;
  }

  /** True while `generation` is the side's current load. */
  isCurrent(side: SideId, generation: number): boolean {
    return this.sides[side].generation === generation;
  }

  /** Records a loaded asset; false (and nothing changes) when the load is stale. */
  addAsset(side: SideId, generation: number, asset: LoadedAsset): boolean {
    if (!this.isCurrent(side, generation)) return false;
    this.sides[side].assets.push(asset);
    this.emit();
    return true;
  }

  finishLoad(side: SideId, generation: number): boolean {
    if (!this.isCurrent(side, generation)) return false;
    this.sides[side].status = 'ready';
    this.emit();
    return true;
  }

  failLoad(side: SideId, generation: number, message: string): boolean {
    if (!this.isCurrent(side, generation)) return false;
    this.sides[side].status = 'error';
    this.sides[side].error = message;
    this.emit();
    return true;
  }

  /** Empties `side` (its meshes are the caller's to free); a load in flight becomes stale. */
  clear(side: SideId): void {
    this.sides[side] = emptySide(this.sides[side].generation + 1);
    this.emit();
  }

  private emit(): void {
    for (const listener of this.listeners) listener(this);
  }
}

function emptySide(generation: number): SideState {
  return { status: 'empty', generation, assets: [], error: null };
}
