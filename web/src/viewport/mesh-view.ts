// One solver mesh as drawn: geometry from its render buffers, a material for its role, and the map
// from render vertices back to solver vertices. Owns its geometry, material and texture.
import { BufferAttribute, DoubleSide, FrontSide, Mesh, MeshLambertMaterial, MeshStandardMaterial, type Texture } from 'three';
import { isSoftwareGl } from './viewport';
import type { LoadedMesh, MeshInfo } from '../solver/protocol';
import { buffersToGeometry } from './geometry';
import { disposeTexture } from './texture';

export type MeshRole = 'body' | 'garment';

/** Colour of a body without a texture: a neutral clay, so shading reads clearly. */
const BODY_COLOR = 0xc9b6a4;
const GARMENT_COLOR = 0x7f9fcf;

export class MeshView {
  readonly object: Mesh;
  readonly solverId: number;
  readonly info: MeshInfo;
  readonly role: MeshRole;
  /** #R render vertex -> solver vertex. */
  readonly renderToVertex: Uint32Array;
  private texture: Texture | null;
  private ownsCurrentTexture: boolean;
  private readonly material: MeshStandardMaterial | MeshLambertMaterial;
  /** A heat map drawn over the mesh (its own non-indexed geometry), or null. */
  private overlay: Mesh | null = null;

  /** `ownsTexture`: false for a texture shared with others (the view then leaves it alone on dispose). */
  constructor(
    loaded: LoadedMesh,
    role: MeshRole,
    texture: Texture | null,
    ownsTexture = true,
  ) {
    this.solverId = loaded.id;
    this.info = loaded.info;
    this.role = role;
    this.renderToVertex = loaded.buffers.renderToVertex;
    this.texture = texture;
    this.ownsCurrentTexture = ownsTexture;
    const geometry = buffersToGeometry(loaded.buffers);
    this.material = MeshView.materialFor(role, texture);
    this.object = new Mesh(geometry, this.material);
    this.object.name = loaded.info.name;
    this.object.userData = { solverId: loaded.id, role };
  }

  /** The material a mesh of `role` is drawn with (also used to compile its shader ahead of time). */
  static materialFor(role: MeshRole, texture: Texture | null): MeshStandardMaterial | MeshLambertMaterial {
    const common = {
      color: texture ? 0xffffff : role === 'body' ? BODY_COLOR : GARMENT_COLOR,
      map: texture,
      // A garment is an open sheet: its inside shows through the collar and sleeves.
      side: role === 'garment' ? DoubleSide : FrontSide,
      // The garment wins where it lies within a hair of the body, and so do the loops drawn on it.
      polygonOffset: true,
      polygonOffsetFactor: role === 'garment' ? -1 : 1,
      polygonOffsetUnits: role === 'garment' ? -1 : 1,
    };
    // A software GL pays per pixel: Lambert shading halves the physically based one's frame time
    // (the cow with the shirt: 44 -> ~25 ms on SwiftShader), and matte clay and cloth look alike.
    if (isSoftwareGl()) return new MeshLambertMaterial(common);
    return new MeshStandardMaterial({ ...common, roughness: role === 'garment' ? 0.85 : 0.7, metalness: 0 });
  }

  /** Draws the triangles' edges only (the View panel's wireframe), or the surface. */
  setWireframe(wireframe: boolean): void {
    if (this.material.wireframe === wireframe) return;
    this.material.wireframe = wireframe;
    this.material.needsUpdate = true;
  }

  get wireframe(): boolean {
    return this.material.wireframe;
  }

  /** See-through (so the body under a garment can be picked and its loops seen), or solid. */
  setGhosted(ghosted: boolean): void {
    if (this.material.transparent === ghosted) return;
    this.material.transparent = ghosted;
    this.material.opacity = ghosted ? 0.28 : 1;
    this.material.depthWrite = !ghosted;
    this.material.needsUpdate = true;
  }

  /** Replaces the texture (`owns`: dispose it with the view); the old one is disposed if owned. */
  setTexture(texture: Texture | null, owns = true): void {
    if (texture === this.texture) return;
    if (this.texture && this.ownsCurrentTexture) disposeTexture(this.texture);
    this.texture = texture;
    this.ownsCurrentTexture = owns;
    this.material.map = texture;
    this.material.color.set(texture ? 0xffffff : this.role === 'body' ? BODY_COLOR : GARMENT_COLOR);
    this.material.needsUpdate = true;
  }

  get currentTexture(): Texture | null {
    return this.texture;
  }

  /** Replaces the texture coordinates (#R x 2, glTF's convention): re-solved UVs, or "before" ones. */
  setUvs(uvs: Float32Array): void {
    const count = this.object.geometry.getAttribute('position').count;
    if (uvs.length !== count * 2) throw new RangeError(`${uvs.length / 2} UVs for ${count} render vertices`);
    this.object.geometry.setAttribute('uv', new BufferAttribute(uvs, 2));
  }

  /**
   * Replaces the positions and normals (#R x 3 each, render-vertex order): a marker move's preview
   * (issue 18). A heat map drawn over the old shape goes; the caller draws it again on the result.
   */
  setPositions(positions: Float32Array, normals: Float32Array): void {
    const geometry = this.object.geometry;
    const count = geometry.getAttribute('position').count;
    if (positions.length !== count * 3 || normals.length !== count * 3) throw new RangeError(`${positions.length / 3} positions and ${normals.length / 3} normals for ${count} render vertices`);
    if (this.overlay) this.setHeatMap(null, 'vertex');
    geometry.setAttribute('position', new BufferAttribute(positions, 3));
    geometry.setAttribute('normal', new BufferAttribute(normals, 3));
    geometry.computeBoundingSphere();
    geometry.computeBoundingBox();
  }

  /** Tints the texture per render vertex (#R x 3 linear RGB, multiplied in), or removes the tint. */
  setTint(colours: Float32Array | null): void {
    const geometry = this.object.geometry;
    if (colours) geometry.setAttribute('color', new BufferAttribute(colours, 3));
    else geometry.deleteAttribute('color');
    if (this.material.vertexColors !== (colours !== null)) {
      this.material.vertexColors = colours !== null;
      this.material.needsUpdate = true;
    }
  }

  /**
   * Draws the mesh in flat heat-map colours instead of its material: `colours` per triangle (#F x 3)
   * or per render vertex (#R x 3), linear RGB; null goes back to the material.
   */
  setHeatMap(colours: Float32Array | null, per: 'triangle' | 'vertex'): void {
    if (this.overlay) {
      this.overlay.removeFromParent();
      this.overlay.geometry.dispose();
      (this.overlay.material as MeshLambertMaterial).dispose();
      this.overlay = null;
    }
    this.material.visible = colours === null;
    if (!colours) return;
    const indexed = this.object.geometry;
    const index = indexed.getIndex();
    if (!index) throw new RangeError('a heat map needs an indexed mesh');
    const geometry = indexed.toNonIndexed();
    const corners = index.count;
    const perCorner = new Float32Array(corners * 3);
    for (let k = 0; k < corners; k++) {
      const source = per === 'triangle' ? Math.floor(k / 3) : index.getX(k);
      perCorner[3 * k] = colours[3 * source] as number;
      perCorner[3 * k + 1] = colours[3 * source + 1] as number;
      perCorner[3 * k + 2] = colours[3 * source + 2] as number;
    }
    geometry.setAttribute('color', new BufferAttribute(perCorner, 3));
    const material = new MeshLambertMaterial({ vertexColors: true, side: this.material.side, polygonOffset: true, polygonOffsetFactor: this.material.polygonOffsetFactor, polygonOffsetUnits: this.material.polygonOffsetUnits });
    this.overlay = new Mesh(geometry, material);
    this.overlay.name = `${this.object.name} heat map`;
    // The overlay is drawn, never picked: picks go to the mesh itself.
    this.overlay.raycast = () => {};
    this.object.add(this.overlay);
  }

  get showsHeatMap(): boolean {
    return this.overlay !== null;
  }

  dispose(): void {
    this.setHeatMap(null, 'vertex');
    this.object.removeFromParent();
    this.object.geometry.dispose();
    this.material.dispose();
    if (this.texture && this.ownsCurrentTexture) disposeTexture(this.texture);
  }
}
