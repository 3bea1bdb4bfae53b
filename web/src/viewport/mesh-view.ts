// One solver mesh as drawn: geometry from its render buffers, a material for its role, and the map
// from render vertices back to solver vertices. Owns its geometry, material and texture.
import { DoubleSide, FrontSide, Mesh, MeshStandardMaterial, type Texture } from 'three';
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
  private readonly material: MeshStandardMaterial;

  constructor(loaded: LoadedMesh, role: MeshRole, texture: Texture | null) {
    this.solverId = loaded.id;
    this.info = loaded.info;
    this.role = role;
    this.renderToVertex = loaded.buffers.renderToVertex;
    this.texture = texture;
    const geometry = buffersToGeometry(loaded.buffers);
    this.material = new MeshStandardMaterial({
      color: texture ? 0xffffff : role === 'body' ? BODY_COLOR : GARMENT_COLOR,
      map: texture,
      roughness: role === 'garment' ? 0.85 : 0.7,
      metalness: 0,
      // A garment is an open sheet: its inside shows through the collar and sleeves.
      side: role === 'garment' ? DoubleSide : FrontSide,
      // The garment wins where it lies within a hair of the body.
      polygonOffset: role === 'garment',
      polygonOffsetFactor: -1,
      polygonOffsetUnits: -1,
    });
    this.object = new Mesh(geometry, this.material);
    this.object.name = loaded.info.name;
    this.object.userData = { solverId: loaded.id, role };
  }

  dispose(): void {
    this.object.removeFromParent();
    this.object.geometry.dispose();
    this.material.dispose();
    if (this.texture) disposeTexture(this.texture);
  }
}
