// One 3D view: its own renderer, scene, camera and OrbitControls. Renders on demand only: when the
// controls move, the content changes, or the canvas is resized (never in a loop).
import {
  Box3,
  Color,
  DirectionalLight,
  HemisphereLight,
  PerspectiveCamera,
  Scene,
  Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import type { MeshView } from './mesh-view';

export interface ViewportOptions {
  background?: number;
}

/** Default look: from the front, a little to the right and above (models are Y up, facing +Z). */
export const DEFAULT_VIEW_DIRECTION = new Vector3(0.55, 0.3, 1).normalize();

export class Viewport {
  readonly scene = new Scene();
  readonly camera = new PerspectiveCamera(35, 1, 0.01, 1000);
  readonly renderer: WebGLRenderer;
  readonly controls: OrbitControls;
  /** Called after each frame is drawn. */
  onRender: (() => void) | null = null;
  private frameWaiters: (() => void)[] = [];

  private readonly views = new Set<MeshView>();
  private frameRequested = 0;
  private readonly resizeObserver: ResizeObserver;

  constructor(
    readonly container: HTMLElement,
    options: ViewportOptions = {},
  ) {
    this.renderer = new WebGLRenderer({ antialias: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    this.renderer.domElement.setAttribute('role', 'img');
    this.renderer.domElement.setAttribute('aria-label', container.dataset.label ?? '3D view');
    container.append(this.renderer.domElement);
    this.scene.background = new Color(options.background ?? 0x262a31);

    const sky = new HemisphereLight(0xeef2ff, 0x50463c, 1.6);
    this.scene.add(sky);
    // The key light rides with the camera, so whatever side the user looks at is lit.
    const key = new DirectionalLight(0xffffff, 2.2);
    key.position.set(0.6, 0.9, 0.4);
    key.target.position.set(0, 0, -1);
    this.camera.add(key, key.target);
    this.scene.add(this.camera);

    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.requestRender());

    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
  }

  /** All the mesh views shown, in the order added. */
  get contents(): readonly MeshView[] {
    return [...this.views];
  }

  add(view: MeshView): void {
    this.views.add(view);
    this.scene.add(view.object);
    this.requestRender();
  }

  /** Removes and disposes every mesh view. */
  clear(): void {
    for (const view of this.views) view.dispose();
    this.views.clear();
    this.requestRender();
  }

  /** The bounding box of everything shown (empty when nothing is). */
  contentBounds(): Box3 {
    const box = new Box3();
    for (const view of this.views) box.expandByObject(view.object);
    return box;
  }

  /**
   * Points the camera at the centre of `box` from `direction` (centre towards camera), as close as it
   * can be with everything shown in view.
   */
  frame(box: Box3 = this.contentBounds(), direction: Vector3 = DEFAULT_VIEW_DIRECTION): void {
    if (box.isEmpty()) return;
    const center = box.getCenter(new Vector3());
    const radius = Math.max(box.getSize(new Vector3()).length() / 2, 1e-6);
    const positions = this.contents.map((view) => view.object.geometry.getAttribute('position').array);
    const distance = Math.max(fitDistance(positions, center, direction, this.camera.fov, this.camera.aspect), radius * 0.1) * 1.1;
    this.camera.position.copy(center).addScaledVector(direction.clone().normalize(), distance);
    this.camera.near = Math.max(distance - radius, distance / 100) / 4;
    this.camera.far = (distance + radius) * 10;
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(center);
    this.controls.minDistance = radius * 0.05;
    this.controls.maxDistance = distance * 20;
    this.controls.update();
    this.requestRender();
  }

  /** Schedules one frame (several requests before it is drawn make one frame). */
  requestRender(): void {
    if (this.frameRequested !== 0) return;
    this.frameRequested = requestAnimationFrame(() => {
      this.frameRequested = 0;
      this.renderer.render(this.scene, this.camera);
      this.onRender?.();
      const waiters = this.frameWaiters;
      this.frameWaiters = [];
      for (const resolve of waiters) resolve();
    });
  }

  /** Resolves once the next frame has been drawn. */
  nextFrame(): Promise<void> {
    return new Promise((resolve) => {
      this.frameWaiters.push(resolve);
      this.requestRender();
    });
  }

  dispose(): void {
    this.clear();
    if (this.frameRequested !== 0) cancelAnimationFrame(this.frameRequested);
    this.resizeObserver.disconnect();
    this.controls.dispose();
    this.renderer.dispose();
    this.renderer.domElement.remove();
  }

  private resize(): void {
    const width = Math.max(1, this.container.clientWidth);
    const height = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(width, height, false);
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }
}

/**
 * The distance from `center`, along `direction`, at which a camera looking back at `center` (Y up)
 * sees every point of `positions` (each #N x 3). `fovY_deg` is the vertical field of view, `aspect`
 * width / height. Fitting the points rather than their bounding box frames an A-posed figure tightly.
 */
export function fitDistance(
  positions: readonly ArrayLike<number>[],
  center: Vector3,
  direction: Vector3,
  fovY_deg: number,
  aspect: number,
): number {
  const toCamera = direction.clone().normalize();
  const worldUp = Math.abs(toCamera.y) > 0.999 ? new Vector3(0, 0, -1) : new Vector3(0, 1, 0);
  const right = new Vector3().crossVectors(worldUp, toCamera).normalize();
  const up = new Vector3().crossVectors(toCamera, right);
  const invTanY = 1 / Math.tan((fovY_deg * Math.PI) / 360);
  const invTanX = invTanY / aspect;
  let needed = 0;
  for (const array of positions) {
    for (let k = 0; k + 2 < array.length; k += 3) {
      const x = (array[k] as number) - center.x;
      const y = (array[k + 1] as number) - center.y;
      const z = (array[k + 2] as number) - center.z;
      const depth = x * toCamera.x + y * toCamera.y + z * toCamera.z;
      const across = Math.abs(x * right.x + y * right.y + z * right.z);
      const along = Math.abs(x * up.x + y * up.y + z * up.z);
      needed = Math.max(needed, depth + across * invTanX, depth + along * invTanY);
    }
  }
  return needed;
}
