// The marker tool: click a point on the source, then its partner on the target; the pair is one
// command. Drag a marker (on either side), by its dot or its label, to move it: one command per drag. A click on a marker
// selects it (Delete removes it). Camera orbiting works as usual away from the markers.
import type { JobSide, Vec3 } from '../job/job';
import type { ToolHost } from './host';
import { Tool, type ToolPointer } from './tool';

export class MarkerTool extends Tool {
  readonly id = 'marker';
  /** The source point of a pair whose target is not clicked yet. */
  pending: Vec3 | null = null;
  selected: number | null = null;
  private side: JobSide = 'source';
  /** The marker being dragged; `offset` from the pointer to its dot, in pixels (a label is grabbed
   * beside its dot: the dot keeps its place under the pointer, it does not jump to it). */
  private grab: { index: number; from: Vec3; to: Vec3 | null; offset: ToolPointer } | null = null;

  constructor(private readonly host: ToolHost) {
    super();
  }

  /**
   * A press at `pointer`; `label` when it is on marker `index`'s label, whose dot is `offset` pixels
   * away (issue 23: dragging a label orbited the camera).
   */
  press(side: JobSide, pointer: ToolPointer, label?: { index: number; offset: ToolPointer }): void {
    this.side = side;
    const handle = label ? { kind: 'marker' as const, index: label.index } : this.host.handleAt(side, pointer);
    if (handle?.kind === 'marker') {
      const marker = this.host.job.markers[handle.index];
      if (marker) {
        this.grab = { index: handle.index, from: marker[side], to: null, offset: label?.offset ?? { x: 0, y: 0 } };
        this.host.setOrbit(side, false);
      }
    } else {
      this.grab = null;
    }
    this.pointerDown(pointer);
  }

  release(pointer: ToolPointer): void {
    this.pointerUp(pointer);
    this.host.setOrbit(this.side, true);
    this.grab = null;
  }

  /** Drops the pending half pair and the selection (Escape). */
  reset(): void {
    this.cancel();
    this.host.setOrbit(this.side, true);
    this.pending = null;
    this.selected = null;
    this.host.redraw();
  }

  deleteSelected(): boolean {
    const index = this.selected;
    const marker = index === null ? undefined : this.host.job.markers[index];
    if (index === null || !marker) return false;
    this.selected = null;
    this.host.execute({ type: 'marker.delete', index, marker });
    return true;
  }

  protected override onClick(pointer: ToolPointer): void {
    if (this.grab) {
      this.selected = this.grab.index;
      this.host.redraw();
      return;
    }
    const pick = this.host.pickBody(this.side, pointer);
    if (!pick) return;
    if (this.side === 'source') {
      this.pending = pick.position;
      this.selected = null;
      this.host.hint(`marker ${this.host.job.markers.length + 1}: now click its partner on the target`);
      this.host.redraw();
      return;
    }
    if (!this.pending) {
      this.host.hint('click the marker on the source body first, then its partner here');
      return;
    }
    const index = this.host.job.markers.length;
    const marker = { source: this.pending, target: pick.position, name: nextMarkerName(this.host.job.markers) };
    this.pending = null;
    this.selected = index;
    this.host.execute({ type: 'marker.add', index, marker });
    this.host.hint(`${marker.name} placed (rename it in the Markers list)`);
  }

  protected override onDrag(pointer: ToolPointer): void {
    if (!this.grab) return;
    const pick = this.host.pickBody(this.side, { x: pointer.x + this.grab.offset.x, y: pointer.y + this.grab.offset.y });
    if (!pick) return;
    this.grab.to = pick.position;
    this.host.previewMarker(this.grab.index, this.side, pick.position);
  }

  protected override onDragEnd(): void {
    const grab = this.grab;
    this.grab = null;
    if (!grab?.to) return;
    this.selected = grab.index;
    this.host.execute({ type: 'marker.move', index: grab.index, side: this.side, from: grab.from, to: grab.to });
  }

  protected override onDragCancel(): void {
    this.grab = null;
    this.host.endPreview();
  }
}

/**
 * A name for a new marker that no marker has: "marker N", N one past the largest N in use (at least
 * the count + 1), so names, and the colours made from them, never repeat.
 */
export function nextMarkerName(markers: readonly { name?: string }[]): string {
  let largest = markers.length;
  for (const { name } of markers) {
    const numbered = /^marker (\d+)$/.exec(name ?? '');
    if (numbered) largest = Math.max(largest, Number(numbered[1]));
  }
  return `marker ${largest + 1}`;
}
