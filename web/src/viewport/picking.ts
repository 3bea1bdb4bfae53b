// Picks on a drawn body: a ray from the pointer through the camera, cast on the body's render mesh
// with a BVH (three-mesh-bvh: a 27k-triangle body is cast in well under a millisecond, against ~5 ms
// for three.js's plain per-triangle raycast, which matters while a point is dragged). The pick is a
// surface point: render triangle k is solver triangle k, and the barycentric coordinates come from
// the hit on that triangle.
import { FrontSide, type Camera, type Mesh, Raycaster, Triangle, Vector2, Vector3 } from 'three';
import { MeshBVH } from 'three-mesh-bvh';

export interface SurfacePick {
  /** The (render = solver) triangle hit. */
  face: number;
  barycentric: [number, number, number];
  /** In the model's own coordinates (the meshes are drawn untransformed). */
  position: [number, number, number];
}

const trees = new WeakMap<Mesh, MeshBVH>();

/** The BVH of a mesh's geometry, built on first use and kept with the mesh. */
function treeOf(mesh: Mesh): MeshBVH {
  let tree = trees.get(mesh);
  if (!tree) {
    tree = new MeshBVH(mesh.geometry);
    trees.set(mesh, tree);
  }
  return tree;
}

/** Builds the BVH ahead of the first pick (so the first click does not wait for it). */
export function preparePicking(mesh: Mesh): void {
  treeOf(mesh);
}

/** The ray through CSS pixel (x, y) of an element `width` x `height`. */
export function rayThrough(camera: Camera, x: number, y: number, width: number, height: number): Raycaster {
  const raycaster = new Raycaster();
  raycaster.setFromCamera(new Vector2((x / width) * 2 - 1, 1 - (y / height) * 2), camera);
  return raycaster;
}

/** The first front-facing hit of `raycaster` on `mesh`, or null. */
export function pickSurface(mesh: Mesh, raycaster: Raycaster): SurfacePick | null {
  const hit = treeOf(mesh).raycastFirst(raycaster.ray, FrontSide);
  if (!hit || hit.faceIndex === undefined || hit.faceIndex === null) return null;
  return surfacePoint(mesh, hit.faceIndex, hit.point);
}

/** `point` on triangle `face` of `mesh` as a surface point (barycentric from the triangle's corners). */
export function surfacePoint(mesh: Mesh, face: number, point: Vector3): SurfacePick {
  const index = mesh.geometry.getIndex();
  const positions = mesh.geometry.getAttribute('position');
  if (!index) throw new RangeError('the picked mesh has no index');
  const corner = (k: number) => new Vector3().fromBufferAttribute(positions, index.getX(3 * face + k));
  const barycoord = new Triangle(corner(0), corner(1), corner(2)).getBarycoord(point, new Vector3());
  const clamped = clampBarycentric(barycoord ? [barycoord.x, barycoord.y, barycoord.z] : [1 / 3, 1 / 3, 1 / 3]);
  return { face, barycentric: clamped, position: [point.x, point.y, point.z] };
}

/** Barycentric coordinates made non-negative and summing to 1 (a hit on an edge can be off by a hair). */
export function clampBarycentric(weights: [number, number, number]): [number, number, number] {
  const clamped = weights.map((w) => (Number.isFinite(w) ? Math.max(0, w) : 0)) as [number, number, number];
  const sum = clamped[0] + clamped[1] + clamped[2];
  return sum > 0 ? (clamped.map((w) => w / sum) as [number, number, number]) : [1 / 3, 1 / 3, 1 / 3];
}

/** True when `mesh` lies between `eye` and `point` (a marker behind the body: its label is dimmed). */
export function isOccluded(mesh: Mesh, eye: Vector3, point: Vector3, tolerance: number): boolean {
  const direction = point.clone().sub(eye);
  const distance = direction.length();
  if (distance <= tolerance) return false;
  const ray = new Raycaster(eye, direction.divideScalar(distance)).ray;
  const hit = treeOf(mesh).raycastFirst(ray, FrontSide);
  return hit !== null && hit !== undefined && hit.distance < distance - tolerance;
}
