// One 3D view: its own renderer, scene, camera and OrbitControls. Renders on demand only: when the
// controls move, the content changes, or the canvas is resized (never in a loop).
import {
  Box3,
  BoxGeometry,
  type Material,
  Mesh,
  type Texture,
  Color,
  DirectionalLight,
  HemisphereLight,
  PerspectiveCamera,
  Scene,
  Vector3,
  WebGLRenderer,
  WebGLRenderTarget,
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
  readonly renderListeners = new Set<() => void>();
  private frameWaiters: (() => void)[] = [];

  private readonly views = new Set<MeshView>();
  private readonly warmMaterials: Material[] = [];
  private warmTarget: WebGLRenderTarget | null = null;
  private frameRequested = 0;
  private showsWireframe = false;
  private readonly resizeObserver: ResizeObserver;

  constructor(
    readonly container: HTMLElement,
    options: ViewportOptions = {},
  ) {
    this.renderer = new WebGLRenderer({ antialias: !isSoftwareGl() });
    this.renderer.setPixelRatio(isSoftwareGl() ? SOFTWARE_GL_PIXEL_RATIO : Math.min(window.devicePixelRatio, 2));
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

  /** Every mesh view drawn as its edges (the View panel's wireframe), those added later too. */
  get wireframe(): boolean {
    return this.showsWireframe;
  }

  set wireframe(on: boolean) {
    this.showsWireframe = on;
    for (const view of this.views) view.setWireframe(on);
    for (const listener of this.wireframeListeners) listener(on);
    this.requestRender();
  }

  /** Told when the wireframe is switched (the animated result's meshes follow it). */
  readonly wireframeListeners = new Set<(on: boolean) => void>();

  add(view: MeshView): void {
    view.setWireframe(this.showsWireframe);
    this.views.add(view);
    this.scene.add(view.object);
    this.requestRender();
  }

  /**
   * Adds `view` in two steps: first the scene is drawn into a 1 x 1 target (which uploads the new
   * buffers and, on a software GL, builds the draw routines for them), then, once the GPU has done
   * that (a fence, polled between tasks), the real frame. On SwiftShader the result's first frame
   * cost the main thread ~140 ms in one go when drawn straight away (the compositor waits for the
   * GPU); split, each part stays well under the 100 ms of a long task.
   */
  async addPrepared(view: MeshView): Promise<void> {
    this.scene.add(view.object);
    this.renderOffscreen();
    await gpuDone(this.renderer.getContext());
    this.add(view);
  }

  /** Draws the scene into a 1 x 1 target: everything is set up on the GPU, nothing shows. */
  private renderOffscreen(): void {
    this.warmTarget ??= new WebGLRenderTarget(1, 1);
    this.renderer.setRenderTarget(this.warmTarget);
    this.renderer.render(this.scene, this.camera);
    this.renderer.setRenderTarget(null);
  }

  /** Removes and disposes one mesh view. */
  remove(view: MeshView): void {
    if (!this.views.delete(view)) return;
    view.dispose();
    this.requestRender();
  }

  /** The canvas size in CSS pixels. */
  get size(): { width: number; height: number } {
    return { width: Math.max(1, this.container.clientWidth), height: Math.max(1, this.container.clientHeight) };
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

  /**
   * Draws `material` once now, on a two-pixel box just in front of the camera, so that the first
   * frame that shows a real mesh with it does not stall the main thread: that frame compiles the
   * shader and uploads the texture, and a software GL (SwiftShader, as in headless Chromium) also
   * builds its draw routine for the new state on first draw: ~150-200 ms measured on the result's
   * first frame, which lands while a transfer must keep the page responsive. The material is kept
   * until the viewport goes: disposing it would release the compiled program.
   */
  prewarm(material: Material): void {
    const probe = new Mesh(new BoxGeometry(), material);
    const distance = this.camera.near * 2;
    const { height } = this.size;
    const size = (4 * distance * Math.tan((this.camera.fov * Math.PI) / 360)) / height;
    probe.position.copy(this.camera.position).addScaledVector(this.camera.getWorldDirection(new Vector3()), distance);
    probe.scale.setScalar(size);
    this.scene.add(probe);
    this.renderer.render(this.scene, this.camera);
    // The same into the 1 x 1 target of `addPrepared` (its programs are render-target variants).
    this.renderOffscreen();
    probe.removeFromParent();
    probe.geometry.dispose();
    this.warmMaterials.push(material);
    this.requestRender();
  }

  /** Schedules one frame (several requests before it is drawn make one frame). */
  requestRender(): void {
    if (this.frameRequested !== 0) return;
    this.frameRequested = requestAnimationFrame(() => {
      this.frameRequested = 0;
      this.renderer.render(this.scene, this.camera);
      for (const listener of this.renderListeners) listener();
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
    this.warmTarget?.dispose();
    for (const material of this.warmMaterials) {
      (material as Material & { map?: Texture | null }).map?.dispose();
      material.dispose();
    }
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

/** Resolves once the GPU has finished the commands issued so far (polled, never blocking). */
function gpuDone(gl: WebGLRenderingContext | WebGL2RenderingContext): Promise<void> {
  if (!('fenceSync' in gl)) return new Promise((resolve) => setTimeout(resolve, 50));
  const sync = gl.fenceSync(gl.SYNC_GPU_COMMANDS_COMPLETE, 0);
  gl.flush();
  return new Promise((resolve) => {
    const started = performance.now();
    const poll = () => {
      const done = !sync || gl.getSyncParameter(sync, gl.SYNC_STATUS) === gl.SIGNALED;
      if (done || performance.now() - started > 2000) {
        if (sync) gl.deleteSync(sync);
        resolve();
      } else setTimeout(poll, 8);
    };
    setTimeout(poll, 8);
  });
}

/**
 * A software GL draws at this share of the CSS resolution: the cow with the transferred shirt took
 * 33-46 ms a frame at 1 and 14-21 ms at 0.75 on SwiftShader (2 busy cores), and a frame's whole draw
 * time lands on the main thread there; at 1 about one transfer in four had a 100+ ms task.
 */
export const SOFTWARE_GL_PIXEL_RATIO = 0.75;

let softwareGl: boolean | null = null;

/**
 * True where WebGL is a software rasteriser (SwiftShader, llvmpipe: headless Chromium, machines
 * without a GPU). There every frame of a viewport costs the main thread its whole draw time (the
 * compositor reads the canvas back), and multisampling roughly doubles it: measured on the cow
 * with the transferred shirt, 146 ms with MSAA and about half without. So such a GL draws without
 * antialiasing, which keeps each frame under the 100 ms a long task starts at.
 */
export function isSoftwareGl(): boolean {
  if (softwareGl !== null) return softwareGl;
  softwareGl = false;
  try {
    const gl = document.createElement('canvas').getContext('webgl2');
    if (gl) {
      const info = gl.getExtension('WEBGL_debug_renderer_info');
      const renderer = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
      softwareGl = /swiftshader|llvmpipe|software|softpipe/i.test(renderer);
      gl.getExtension('WEBGL_lose_context')?.loseContext();
    }
  } catch {
    softwareGl = false;
  }
  return softwareGl;
}

/**
 * Anisotropic filtering for textures: 8 taps on a GPU; none on a software GL, where it cost the cow's
 * frame about 60 % of its draw time (60 -> 25 ms measured).
 */
export function textureAnisotropy(): number {
  return isSoftwareGl() ? 1 : 8;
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
