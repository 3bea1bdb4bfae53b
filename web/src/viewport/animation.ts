// Rigging (issue 9): plays a skinned target's clips with the transferred garment on. The solver's
// `animated_glb` (garments and target body bound to the target's skeleton, with its animations) is
// loaded with three's GLTFLoader; while a clip is chosen its skinned meshes replace the static target
// body and result, and a timeline (clip list, play/pause, scrub) drives one AnimationMixer.
import { type AnimationAction, type AnimationClip, AnimationMixer, type BufferAttribute, type Group, type InterleavedBufferAttribute, type Object3D, SkinnedMesh, Triangle, Vector3 } from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import type { PoseOf } from './annotations';
import type { Viewport } from './viewport';

/** The static objects the animated scene stands in for while a clip is chosen. */
export type StaticObjects = () => Object3D[];

export class AnimationPlayer {
  readonly panel: HTMLElement;
  private readonly select: HTMLSelectElement;
  private readonly playButton: HTMLButtonElement;
  private readonly scrub: HTMLInputElement;
  private readonly timeLabel: HTMLElement;
  private scene: Group | null = null;
  private clips: AnimationClip[] = [];
  private mixer: AnimationMixer | null = null;
  private action: AnimationAction | null = null;
  private playing = false;
  private lastTick = 0;
  private frame = 0;
  private loadToken = 0;
  /** Each rest point's closest point on the body at rest, as its triangle's three render vertices
   * and their weights, by "x,y,z" (a few dozen: markers, loop points; found once a clip). */
  private nearest = new Map<string, { corners: [number, number, number]; weights: [number, number, number] }>();
  /** Called with the body's pose after each change of clip or time (null: at rest); the app moves
   * the target's markers and loops with it (issue 23). */
  onPose: (poseOf: PoseOf) => void = () => {};

  constructor(
    private readonly viewport: Viewport,
    private readonly staticObjects: StaticObjects,
  ) {
    this.panel = document.createElement('div');
    this.panel.id = 'animation-panel';
    this.panel.hidden = true;
    this.panel.style.cssText =
      'position:absolute;left:8px;right:8px;bottom:8px;display:flex;gap:8px;align-items:center;padding:4px 8px;background:rgba(20,22,26,.8);color:#eee;font:12px system-ui;border-radius:4px;z-index:5';
    this.select = document.createElement('select');
    this.select.id = 'animation-clip';
    this.select.setAttribute('aria-label', 'Animation clip');
    this.playButton = document.createElement('button');
    this.playButton.id = 'animation-play';
    this.playButton.type = 'button';
    this.playButton.textContent = 'Play';
    this.scrub = document.createElement('input');
    this.scrub.id = 'animation-time';
    this.scrub.type = 'range';
    this.scrub.min = '0';
    this.scrub.max = '1';
    this.scrub.step = 'any';
    this.scrub.value = '0';
    this.scrub.style.flex = '1';
    this.scrub.style.minWidth = '0'; // the time label stays in the panel (it was cut at the right)
    this.scrub.setAttribute('aria-label', 'Animation time');
    this.timeLabel = document.createElement('span');
    this.timeLabel.id = 'animation-time-label';
    this.timeLabel.style.cssText = 'min-width:7em;white-space:nowrap;text-align:right';
    const label = document.createElement('span');
    label.textContent = 'Animation';
    this.panel.append(label, this.select, this.playButton, this.scrub, this.timeLabel);
    if (getComputedStyle(viewport.container).position === 'static') viewport.container.style.position = 'relative';
    viewport.container.append(this.panel);

    viewport.wireframeListeners.add((on) => this.setWireframe(on));
    this.select.addEventListener('change', () => this.choose(this.select.selectedIndex - 1));
    this.playButton.addEventListener('click', () => this.setPlaying(!this.playing));
    this.scrub.addEventListener('input', () => {
      this.setPlaying(false);
      this.seek(Number(this.scrub.value));
    });
  }

  /** The clip names of the shown result (empty without a rig). */
  get clipNames(): string[] {
    return this.clips.map((c) => c.name);
  }

  /** Shows the rigged result `glb` (empty: the target has no skin, the panel hides). */
  async show(glb: Uint8Array): Promise<void> {
    const token = ++this.loadToken;
    this.clear();
    if (glb.byteLength === 0) return;
    const buffer = glb.buffer.slice(glb.byteOffset, glb.byteOffset + glb.byteLength) as ArrayBuffer;
    const gltf = await new GLTFLoader().parseAsync(buffer, '');
    if (token !== this.loadToken) return;
    if (gltf.animations.length === 0) return;
    this.scene = gltf.scene;
    this.scene.name = 'animated-result';
    this.scene.visible = false;
    this.scene.traverse((o) => {
      if (o instanceof SkinnedMesh) o.frustumCulled = false; // the rest pose bounds do not hold the clip
    });
    this.setWireframe(this.viewport.wireframe);
    this.clips = gltf.animations;
    this.mixer = new AnimationMixer(this.scene);
    this.viewport.scene.add(this.scene);
    this.select.replaceChildren(new Option('Rest (static result)', ''), ...this.clips.map((c) => new Option(`${c.name} (${c.duration.toFixed(2)} s)`, c.name)));
    this.panel.hidden = false;
    this.choose(-1);
  }

  /** Picks clip `index` (-1: the static result) at time 0, paused. */
  choose(index: number): void {
    this.setPlaying(false);
    this.action?.stop();
    this.action = null;
    const clip = this.clips[index];
    const animated = clip !== undefined && this.mixer !== null && this.scene !== null;
    if (this.scene) this.scene.visible = animated;
    for (const o of this.staticObjects()) o.visible = !animated;
    this.select.selectedIndex = index + 1;
    this.playButton.disabled = !animated;
    this.scrub.disabled = !animated;
    if (animated && this.mixer) {
      this.action = this.mixer.clipAction(clip);
      this.action.play();
      this.scrub.max = String(clip.duration);
    }
    this.seek(0);
  }

  /** Poses the chosen clip at `time` seconds. */
  seek(time: number): void {
    if (this.mixer && this.action) this.mixer.setTime(time);
    this.scrub.value = String(time);
    const duration = this.action?.getClip().duration ?? 0;
    this.timeLabel.textContent = this.action ? `${time.toFixed(2)} / ${duration.toFixed(2)} s` : '';
    this.panel.dataset.time = time.toFixed(3);
    this.panel.dataset.garmentCentroid = this.garmentCentroid();
    this.onPose(this.poseOf());
    this.viewport.requestRender();
  }

  /** The animated meshes drawn as their edges (the View panel's wireframe), or as surfaces. */
  private setWireframe(on: boolean): void {
    this.scene?.traverse((o) => {
      if (!(o instanceof SkinnedMesh)) return;
      for (const material of Array.isArray(o.material) ? o.material : [o.material]) {
        if ('wireframe' in material) (material as { wireframe: boolean }).wireframe = on;
      }
    });
  }

  /** The skinned target body of the chosen clip, or null at rest. */
  private body(): SkinnedMesh | null {
    if (!this.action || !this.scene) return null;
    let body: SkinnedMesh | null = null;
    this.scene.traverse((o) => {
      if (!body && o instanceof SkinnedMesh && (o.name === 'target_body' || o.parent?.name === 'target_body')) body = o;
    });
    return body;
  }

  /**
   * Where a rest point goes in the pose shown: its closest point on the body at rest, a triangle and
   * barycentric weights, skinned (the triangle's corners posed, the weights kept), so a marker stays
   * on the skinned surface. Null at rest.
   */
  poseOf(): PoseOf {
    const body = this.body();
    if (!body) return null;
    this.scene?.updateMatrixWorld(true);
    body.skeleton.update();
    const geometry = body.geometry;
    const position = geometry.getAttribute('position');
    const index = geometry.getIndex();
    const corner = new Vector3();
    return (rest, out) => {
      const key = `${rest.x},${rest.y},${rest.z}`;
      let found = this.nearest.get(key);
      if (!found) {
        found = closestOnSurface(position, index, rest);
        this.nearest.set(key, found);
      }
      out.set(0, 0, 0);
      for (const [c, vertex] of found.corners.entries()) {
        corner.fromBufferAttribute(position, vertex);
        body.applyBoneTransform(vertex, corner);
        out.addScaledVector(corner, found.weights[c] as number);
      }
      out.applyMatrix4(body.matrixWorld);
    };
  }

  /** The posed centroid of the first garment (the first skinned mesh that is not the body), as
   * "x,y,z": what the tests read to see the garment move. */
  private garmentCentroid(): string {
    let garment: SkinnedMesh | null = null;
    this.scene?.traverse((o) => {
      if (!garment && o instanceof SkinnedMesh && o.name !== 'target_body' && o.parent?.name !== 'target_body') garment = o;
    });
    const mesh = garment as SkinnedMesh | null;
    if (!mesh || !this.action) return '';
    this.scene?.updateMatrixWorld(true);
    mesh.skeleton.update();
    const position = mesh.geometry.getAttribute('position');
    const sum = new Vector3();
    const v = new Vector3();
    for (let i = 0; i < position.count; i++) {
      v.fromBufferAttribute(position, i);
      mesh.applyBoneTransform(i, v);
      sum.add(v);
    }
    sum.divideScalar(Math.max(1, position.count));
    return sum.toArray().map((x) => x.toFixed(4)).join(',');
  }

  setPlaying(playing: boolean): void {
    this.playing = playing && this.action !== null;
    this.playButton.textContent = this.playing ? 'Pause' : 'Play';
    this.panel.dataset.playing = String(this.playing);
    if (this.playing && this.frame === 0) {
      this.lastTick = performance.now();
      this.frame = requestAnimationFrame(this.tick);
    }
  }

  private readonly tick = (now: number): void => {
    this.frame = 0;
    if (!this.playing || !this.action) return;
    const duration = this.action.getClip().duration || 1;
    const time = (Number(this.scrub.value) + (now - this.lastTick) / 1000) % duration;
    this.lastTick = now;
    this.seek(time);
    this.frame = requestAnimationFrame(this.tick);
  };

  /** Removes the animated scene and restores the static objects. */
  clear(): void {
    this.setPlaying(false);
    if (this.frame !== 0) cancelAnimationFrame(this.frame);
    this.frame = 0;
    this.action = null;
    this.mixer?.stopAllAction();
    this.mixer = null;
    this.clips = [];
    this.nearest.clear();
    this.onPose(null);
    if (this.scene) {
      this.viewport.scene.remove(this.scene);
      this.scene.traverse((o) => {
        const mesh = o as Partial<SkinnedMesh>;
        mesh.geometry?.dispose();
        const materials = mesh.material ? (Array.isArray(mesh.material) ? mesh.material : [mesh.material]) : [];
        for (const m of materials) {
          for (const value of Object.values(m)) if (value && typeof value === 'object' && 'isTexture' in value) (value as { dispose(): void }).dispose();
          m.dispose();
        }
      });
      this.scene = null;
      for (const o of this.staticObjects()) o.visible = true;
    }
    this.panel.hidden = true;
    this.viewport.requestRender();
  }
}

/**
 * The closest point to `point` on the triangles of `position` / `index` (a plain loop over the
 * triangles: run once a point a clip, for a few dozen points), as its corners and barycentric weights.
 */
function closestOnSurface(
  position: BufferAttribute | InterleavedBufferAttribute,
  index: BufferAttribute | null,
  point: Vector3,
): { corners: [number, number, number]; weights: [number, number, number] } {
  const triangles = index ? index.count / 3 : position.count / 3;
  const at = (k: number) => (index ? index.getX(k) : k);
  const triangle = new Triangle();
  const closest = new Vector3();
  const weights = new Vector3();
  let best = { distance: Infinity, corners: [0, 0, 0] as [number, number, number], weights: [1, 0, 0] as [number, number, number] };
  for (let t = 0; t < triangles; t++) {
    const corners: [number, number, number] = [at(3 * t), at(3 * t + 1), at(3 * t + 2)];
    triangle.a.fromBufferAttribute(position, corners[0]);
    triangle.b.fromBufferAttribute(position, corners[1]);
    triangle.c.fromBufferAttribute(position, corners[2]);
    triangle.closestPointToPoint(point, closest);
    const distance = closest.distanceToSquared(point);
    if (distance >= best.distance) continue;
    if (!triangle.getBarycoord(closest, weights)) continue; // a degenerate triangle
    best = { distance, corners, weights: [weights.x, weights.y, weights.z] };
  }
  return best;
}
