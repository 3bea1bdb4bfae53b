// One solver mesh as drawn: geometry from its render buffers, a material for its role, and the map
// from render vertices back to solver vertices. Owns its geometry, material and texture.
import { DoubleSide, FrontSide, Mesh, MeshLambertMaterial, MeshStandardMaterial, type Texture } from 'three';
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
  private readonly texture: Texture | null;
  private readonly material: MeshStandardMaterial | MeshLambertMaterial;

  /** `ownsTexture`: false for a texture shared with others (the view then leaves it alone on dispose). */
  constructor(
    loaded: LoadedMesh,
    role: MeshRole,
    texture: Texture | null,
    private readonly ownsTexture = true,
  ) {
    this.solverId = loaded.id;
    this.info = loaded.info;
    this.role = role;
    this.renderToVertex = loaded.buffers.renderToVertex;
    this.texture = texture;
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

  /** See-through (so the body under a garment can be picked and its loops seen), or solid. */
  setGhosted(ghosted: boolean): void {
    if (this.material.transparent === ghosted) return;
    this.material.transparent = ghosted;
    this.material.opacity = ghosted ? 0.28 : 1;
    this.material.depthWrite = !ghosted;
    this.material.needsUpdate = true;
  }

  dispose(): void {
    this.object.removeFromParent();
    this.object.geometry.dispose();
    this.material.dispose();
    if (this.texture && this.ownsTexture) disposeTexture(this.texture);
  }
}
