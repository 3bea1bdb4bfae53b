// The weight brush, on the transferred garment (the target view): a stroke lays texture-weight dabs
// (SPEC section 2: balls in the source garment's coordinates; a vertex's weight is 1 plus the dabs
// reaching it), erases the dabs it passes over, or (logo mode) moves the first dab, which is where
// the built-in logo sits. The whole stroke is one `weights.set` command, committed when it ends; while
// it goes the host shows the dabs so far (and may re-solve the UVs live).
import type { WeightDab, Vec3 } from '../job/job';
import type { Command } from '../job/commands';
import type { JobSide } from '../job/job';
import { Tool, type ToolPointer } from './tool';

export type BrushMode = 'paint' | 'erase' | 'logo';

export interface BrushSettings {
  mode: BrushMode;
  /** Dab radius as a share of the source garment's bounding-box diagonal. */
  radiusShare: number;
  /** Weight each dab adds (>= 0). */
  strength: number;
}

export const DEFAULT_BRUSH: BrushSettings = { mode: 'paint', radiusShare: 0.05, strength: 8 };

/** Dabs along a stroke are laid this share of the radius apart. */
const SPACING = 0.5;

export interface BrushHost {
  readonly job: { texture_weights: WeightDab[] };
  execute(command: Command): void;
  /** The point under the pointer on the transferred garment, in source garment coordinates, or null. */
  pickGarment(pointer: ToolPointer): Vec3 | null;
  /** The source garment's bounding-box diagonal (what `radiusShare` is a share of), or null. */
  garmentDiagonal(): number | null;
  setOrbit(side: JobSide, enabled: boolean): void;
  /** Shows the dabs as they would be after the stroke so far; null: as the job has them. */
  previewWeights(dabs: WeightDab[] | null): void;
  hint(message: string): void;
}

/** Coordinates rounded to what a share link needs (1e-5 of a unit: far below a dab's size). */
function rounded(point: Vec3): Vec3 {
  return point.map((v) => Math.round(v * 1e5) / 1e5) as Vec3;
}

function distance(a: Vec3, b: Vec3): number {
  return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

export class BrushTool extends Tool {
  readonly id = 'brush';
  settings: BrushSettings = { ...DEFAULT_BRUSH };
  /** The garment the brush paints (the first; layered jobs brush their first garment). */
  readonly garment = 0;
  private stroke: { from: WeightDab[]; dabs: WeightDab[]; last: Vec3 | null; radius: number } | null = null;

  constructor(private readonly host: BrushHost) {
    super();
  }

  get stroking(): boolean {
    return this.stroke !== null;
  }

  press(side: JobSide, pointer: ToolPointer): void {
    if (side !== 'target') {
      this.host.hint('The brush paints the transferred garment, on the target');
      return;
    }
    const point = this.host.pickGarment(pointer);
    const diagonal = this.host.garmentDiagonal();
    if (!point || diagonal === null) return; // off the garment: the camera orbits as usual
    this.host.setOrbit('target', false);
    const from = this.host.job.texture_weights;
    this.stroke = { from, dabs: structuredClone(from), last: null, radius: this.settings.radiusShare * diagonal };
    this.pointerDown(pointer);
    this.apply(point);
  }

  release(pointer: ToolPointer): void {
    if (!this.stroke) return;
    this.pointerUp(pointer);
  }

  /** Drops a stroke in progress (Escape): the job keeps its dabs. */
  reset(): void {
    if (!this.stroke) return;
    this.stroke = null;
    this.cancel();
    this.host.setOrbit('target', true);
    this.host.previewWeights(null);
  }

  protected override onDrag(pointer: ToolPointer): void {
    const point = this.host.pickGarment(pointer);
    if (point) this.apply(point);
  }

  protected override onClick(): void {
    this.commit();
  }

  protected override onDragEnd(): void {
    this.commit();
  }

  protected override onDragCancel(): void {
    this.reset();
  }

  private apply(point: Vec3): void {
    const stroke = this.stroke;
    if (!stroke) return;
    const { mode, strength } = this.settings;
    const radius = stroke.radius;
    if (mode === 'logo') {
      const first = stroke.dabs.findIndex((dab) => dab.garment === this.garment);
      const original = first >= 0 ? (stroke.from[first] as WeightDab) : null;
      const dab: WeightDab = { garment: this.garment, center: rounded(point), radius: original?.radius ?? radius, weight: original?.weight ?? strength };
      if (first >= 0) stroke.dabs[first] = dab;
      else stroke.dabs.unshift(dab);
    } else if (mode === 'erase') {
      stroke.dabs = stroke.dabs.filter((dab) => dab.garment !== this.garment || distance(dab.center, point) > radius);
    } else {
      if (stroke.last && distance(stroke.last, point) < SPACING * radius) return;
      stroke.dabs.push({ garment: this.garment, center: rounded(point), radius: Math.round(radius * 1e5) / 1e5, weight: strength });
      stroke.last = point;
    }
    this.host.previewWeights(stroke.dabs);
  }

  private commit(): void {
    const stroke = this.stroke;
    this.stroke = null;
    this.host.setOrbit('target', true);
    if (!stroke) return;
    const changed = JSON.stringify(stroke.dabs) !== JSON.stringify(stroke.from);
    this.host.previewWeights(null);
    if (!changed) return;
    const label = this.settings.mode === 'logo' ? 'move the logo' : this.settings.mode === 'erase' ? 'erase weights' : 'paint weights';
    this.host.execute({ type: 'weights.set', label, from: stroke.from, to: stroke.dabs });
  }
}

/**
 * #R weights per render vertex of a garment whose source positions are `positions` (#R x 3): 1 plus
 * the weight of every dab of `garment` whose ball reaches the vertex (as the solver counts them).
 */
export function vertexWeights(positions: Float32Array, dabs: readonly WeightDab[], garment: number): Float32Array {
  const count = positions.length / 3;
  const weights = new Float32Array(count).fill(1);
  for (const dab of dabs) {
    if (dab.garment !== garment) continue;
    const [cx, cy, cz] = dab.center;
    const r2 = dab.radius * dab.radius;
    for (let k = 0; k < count; k++) {
      const dx = (positions[3 * k] as number) - cx;
      const dy = (positions[3 * k + 1] as number) - cy;
      const dz = (positions[3 * k + 2] as number) - cz;
      if (dx * dx + dy * dy + dz * dz <= r2) weights[k] = (weights[k] as number) + dab.weight;
    }
  }
  return weights;
}
