// What the tools draw on a side: marker pairs as numbered, coloured dots (the same colour and number on
// both sides), and loops as their surface polylines with their points as handles. Numbers are HTML
// labels over the canvas, placed after each frame (so tests and screen readers can find them).
import {
  BufferAttribute,
  BufferGeometry,
  Color,
  Group,
  Line,
  LineBasicMaterial,
  LineLoop,
  Mesh,
  MeshBasicMaterial,
  type PerspectiveCamera,
  SphereGeometry,
  Vector3,
} from 'three';
import type { Vec3 } from '../job/job';

/**
 * The colour of a marker, from its key (`markerKey`): hashed to a hue, so it stays the same when
 * another marker is deleted or the list is reordered (it was the list index, issue 23).
 */
export function markerColor(key: string): string {
  let hash = 2166136261;
  for (let k = 0; k < key.length; k++) hash = Math.imul(hash ^ key.charCodeAt(k), 16777619) >>> 0;
  const hue = (hash % 3600) / 10;
  return `hsl(${hue.toFixed(1)}, 85%, 58%)`;
}

/** What a marker's colour is made from: its name, or where an unnamed one sits on the source. */
export function markerKey(marker: { name?: string; source: Vec3 }): string {
  return marker.name ?? marker.source.map((x) => x.toFixed(4)).join(',');
}

export const LOOP_COLORS = ['#ffd23f', '#3fe0d0', '#ff6bd6', '#9dff5c', '#ff9a3f', '#8aa0ff'];

export function loopColor(index: number): string {
  return LOOP_COLORS[index % LOOP_COLORS.length] as string;
}

export interface MarkerDot {
  index: number;
  position: Vec3;
  /** CSS colour (`markerColor`). */
  color: string;
  /** The marker's name (the label's tooltip). */
  name?: string;
  pending?: boolean;
  /** A suggestion of low confidence (issue 17): ringed in red, its label flagged, for the user to check. */
  check?: boolean;
}

/** The ring round a marker to check. */
export const CHECK_COLOR = '#ff3b30';

export interface LoopDrawing {
  index: number;
  points: Vec3[];
  /** #Q x 3 polyline from the solver, or null while it is being measured or cannot be. */
  path: number[] | null;
}

/** A seam marked on a garment (source side): its clicked points (dots) and the line the pattern cuts
 * along between them (the garment's shortest edge paths, `seam-path.ts`). */
export interface SeamDrawing {
  points: Vec3[];
  path: Vec3[];
  /** The seam being drawn (not yet in the job). */
  pending?: boolean;
}

export const SEAM_COLOR = '#ff2d95';

export interface Highlight {
  marker: number | null;
  loop: number | null;
}

/**
 * Where a rest-pose point of the body is in the pose shown (an animation clip, issue 23), written into
 * `out`; null while the body is at rest.
 */
export type PoseOf = ((rest: Vector3, out: Vector3) => void) | null;

/** A handle under the pointer: which marker, or which point of which loop. */
export type Handle = { kind: 'marker'; index: number } | { kind: 'loop-point'; index: number; at: number };

export class SideAnnotations {
  readonly group = new Group();
  private readonly labels: HTMLElement;
  private readonly sphere = new SphereGeometry(1, 12, 8);
  private handles: { object: Mesh; handle: Handle }[] = [];
  private labelled: { element: HTMLElement; position: Vector3 }[] = [];
  /** The rest-pose place of each drawn dot and label, and each loop line's rest polyline. */
  private rest = new Map<Mesh | { position: Vector3 }, Vector3>();
  private restLines: { line: LineLoop; points: Float32Array }[] = [];
  private poseOf: PoseOf = null;
  /** Dot radius in model units (set from the body's size). */
  radius = 0.05;

  constructor(container: HTMLElement, readonly side: 'source' | 'target') {
    this.group.name = `${side}-annotations`;
    this.group.renderOrder = 10;
    this.labels = document.createElement('div');
    this.labels.className = 'labels';
    this.labels.dataset.testid = `labels-${side}`;
    container.append(this.labels);
    // A label takes the pointer (a left drag moves its marker); the wheel and the other buttons still
    // reach the camera's controls on the canvas under it, so zooming or panning over a label works.
    const toCanvas = (event: WheelEvent | PointerEvent) => {
      const canvas = container.querySelector('canvas');
      if (!canvas || (event instanceof PointerEvent && event.button === 0)) return;
      event.preventDefault();
      canvas.dispatchEvent(event instanceof WheelEvent ? new WheelEvent('wheel', event) : new PointerEvent(event.type, event));
    };
    this.labels.addEventListener('wheel', toCanvas, { passive: false });
    this.labels.addEventListener('pointerdown', toCanvas);
  }

  /** Redraws everything from scratch (a few dozen objects: cheaper to rebuild than to diff). */
  draw(markers: MarkerDot[], loops: LoopDrawing[], highlight: Highlight, selectedMarker: number | null, seams: SeamDrawing[] = []): void {
    this.clearObjects();
    for (const seam of seams) {
      const color = new Color(seam.pending ? '#ffffff' : SEAM_COLOR);
      if (seam.path.length >= 2) {
        const geometry = new BufferGeometry();
        geometry.setAttribute('position', new BufferAttribute(Float32Array.from(seam.path.flat()), 3));
        // drawn over the garment, whose surface it lies on (depth-tested, it would flicker in and out)
        const line = new Line(geometry, new LineBasicMaterial({ color, depthTest: false }));
        line.renderOrder = 12;
        this.group.add(line);
      }
      for (const point of seam.points) {
        const dot = new Mesh(this.sphere, new MeshBasicMaterial({ color, depthTest: false }));
        dot.position.set(...point);
        dot.scale.setScalar(this.radius * 0.4);
        dot.renderOrder = 12;
        this.group.add(dot);
      }
    }
    for (const marker of markers) {
      const hot = highlight.marker === marker.index || selectedMarker === marker.index;
      const material = new MeshBasicMaterial({ color: new Color(marker.color), depthTest: true });
      const dot = new Mesh(this.sphere, material);
      dot.position.set(...marker.position);
      dot.scale.setScalar(this.radius * (hot ? 1.7 : 1));
      dot.renderOrder = 11;
      this.group.add(dot);
      this.handles.push({ object: dot, handle: { kind: 'marker', index: marker.index } });
      if (marker.check) {
        const ring = new Mesh(this.sphere, new MeshBasicMaterial({ color: new Color(CHECK_COLOR), wireframe: true, depthTest: true }));
        ring.position.copy(dot.position);
        ring.scale.setScalar(this.radius * 2.2);
        ring.renderOrder = 11;
        this.group.add(ring);
      }
      const label = document.createElement('span');
      label.className = `marker-label${hot ? ' hot' : ''}${marker.pending ? ' pending' : ''}${marker.check ? ' check' : ''}`;
      label.textContent = marker.pending ? '?' : String(marker.index + 1);
      label.style.setProperty('--marker-color', marker.color);
      if (marker.name) label.title = marker.check ? `${marker.name}: suggested with low confidence, check it` : marker.name;
      label.dataset.marker = String(marker.index);
      label.dataset.side = this.side;
      this.labels.append(label);
      this.labelled.push({ element: label, position: new Vector3(...marker.position) });
    }
    for (const loop of loops) {
      const hot = highlight.loop === loop.index;
      const color = new Color(loopColor(loop.index));
      if (loop.path && loop.path.length >= 6) {
        const geometry = new BufferGeometry();
        geometry.setAttribute('position', new BufferAttribute(Float32Array.from(loop.path), 3));
        const line = new LineLoop(geometry, new LineBasicMaterial({ color, linewidth: hot ? 3 : 1, depthTest: true }));
        line.renderOrder = 12;
        this.group.add(line);
      }
      for (const [at, point] of loop.points.entries()) {
        const dot = new Mesh(this.sphere, new MeshBasicMaterial({ color }));
        dot.position.set(...point);
        dot.scale.setScalar(this.radius * (hot ? 0.9 : 0.6));
        dot.renderOrder = 11;
        this.group.add(dot);
        this.handles.push({ object: dot, handle: { kind: 'loop-point', index: loop.index, at } });
      }
    }
    for (const child of this.group.children) {
      if (child instanceof Mesh) this.rest.set(child, child.position.clone());
      if (child instanceof LineLoop) this.restLines.push({ line: child, points: Float32Array.from(child.geometry.getAttribute('position').array) });
    }
    for (const label of this.labelled) this.rest.set(label, label.position.clone());
    if (this.poseOf) this.pose(this.poseOf);
  }

  /**
   * Moves every dot, label and loop line with the body's pose (`poseOf`), or back to rest (null): a
   * rigged target's markers follow its animation (issue 23).
   */
  pose(poseOf: PoseOf): void {
    this.poseOf = poseOf;
    for (const [object, rest] of this.rest) {
      if (poseOf) poseOf(rest, object.position);
      else object.position.copy(rest);
    }
    const point = new Vector3();
    const posed = new Vector3();
    for (const { line, points } of this.restLines) {
      const attribute = line.geometry.getAttribute('position') as BufferAttribute;
      for (let i = 0; i < attribute.count; i++) {
        point.fromArray(points, 3 * i);
        if (poseOf) poseOf(point, posed);
        else posed.copy(point);
        attribute.setXYZ(i, posed.x, posed.y, posed.z);
      }
      attribute.needsUpdate = true;
      line.geometry.computeBoundingSphere();
    }
  }

  /**
   * The handle whose dot the ray passes through, nearest the eye first, or null. A marker counts by
   * its drawn size before hovering enlarges it, so a click beside a marker places a new one instead
   * of selecting it; a dot farther along the ray than `maxDistance` (behind the body) does not count.
   */
  handleAt(raycaster: import('three').Raycaster, maxDistance = Infinity): Handle | null {
    const ray = raycaster.ray;
    let best: { handle: Handle; along: number } | null = null;
    for (const { object, handle } of this.handles) {
      const reach = handle.kind === 'marker' ? this.radius : object.scale.x;
      const along = ray.direction.dot(object.position.clone().sub(ray.origin));
      if (along < 0 || along - reach > maxDistance) continue;
      if (ray.distanceSqToPoint(object.position) > reach * reach) continue;
      if (!best || along < best.along) best = { handle, along };
    }
    return best?.handle ?? null;
  }

  /** Moves one marker dot (while it is dragged) without a redraw. */
  moveMarker(index: number, position: Vec3): void {
    const entry = this.handles.find((h) => h.handle.kind === 'marker' && h.handle.index === index);
    entry?.object.position.set(...position);
    if (entry) this.rest.get(entry.object)?.set(...position);
    const label = this.labelled.find((l) => l.element.dataset.marker === String(index));
    label?.position.set(...position);
    if (label) this.rest.get(label)?.set(...position);
  }

  /** Places the labels over their dots; called after each frame. */
  placeLabels(camera: PerspectiveCamera, width: number, height: number, occluded?: (point: Vector3) => boolean): void {
    const projected = new Vector3();
    for (const { element, position } of this.labelled) {
      element.classList.toggle('behind', occluded?.(position) ?? false);
      projected.copy(position).project(camera);
      const visible = projected.z < 1 && Math.abs(projected.x) <= 1 && Math.abs(projected.y) <= 1;
      element.hidden = !visible;
      if (!visible) continue;
      const x = ((projected.x + 1) / 2) * width;
      const y = ((1 - projected.y) / 2) * height;
      element.style.transform = `translate(${x.toFixed(1)}px, ${y.toFixed(1)}px)`;
    }
  }

  dispose(): void {
    this.clearObjects();
    this.sphere.dispose();
    this.labels.remove();
  }

  private clearObjects(): void {
    for (const child of [...this.group.children]) {
      child.removeFromParent();
      if (child instanceof Mesh) (child.material as MeshBasicMaterial).dispose();
      if (child instanceof Line) {
        child.geometry.dispose();
        (child.material as LineBasicMaterial).dispose();
      }
    }
    this.handles = [];
    this.labelled = [];
    this.rest.clear();
    this.restLines = [];
    this.labels.replaceChildren();
  }
}
