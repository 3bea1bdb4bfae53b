// Picks on a drawn body: a ray from the pointer through the camera, cast on the body's render mesh
// with a BVH (three-mesh-bvh: a 27k-triangle body is cast in well under a millisecond, against ~5 ms
// for three.js's plain per-triangle raycast, which matters while a point is dragged). The pick is a
// surface point: render triangle k is solver triangle k, and the barycentric coordinates come from
// the hit on that triangle.
import { FrontSide, type Camera, type Mesh, Raycaster, type Side, Triangle, Vector2, Vector3 } from 'three';
import { type HitPointInfo, MeshBVH } from 'three-mesh-bvh';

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

/** The first hit of `raycaster` on `mesh` (front faces only, unless `side` says otherwise), or null. */
export function pickSurface(mesh: Mesh, raycaster: Raycaster, side: Side = FrontSide): SurfacePick | null {
  const hit = treeOf(mesh).raycastFirst(raycaster.ray, side);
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

/**
 * #R flags (1 = inside) for garment render vertices `positions` (#R x 3) that lie inside `body` by more
 * than `depth`: the signed distance to the body's closest triangle (negative behind its outward
 * face) is below `-depth` (SPEC section 5's penetration test, with `depth` = 0.001 D).
 */
export function verticesInside(positions: Float32Array, body: Mesh, depth: number): Uint8Array {
  const tree = treeOf(body);
  const index = body.geometry.getIndex();
  const corners = body.geometry.getAttribute('position');
  if (!index) throw new RangeError('the body has no index');
  const count = positions.length / 3;
  const inside = new Uint8Array(count);
  const point = new Vector3();
  const triangle = new Triangle();
  const normal = new Vector3();
  const hit: HitPointInfo = { point: new Vector3(), distance: 0, faceIndex: 0 };
  for (let k = 0; k < count; k++) {
    point.set(positions[3 * k] as number, positions[3 * k + 1] as number, positions[3 * k + 2] as number);
    const found = tree.closestPointToPoint(point, hit);
    if (!found) continue;
    const face = found.faceIndex;
    triangle.setFromAttributeAndIndices(corners, index.getX(3 * face), index.getX(3 * face + 1), index.getX(3 * face + 2));
    triangle.getNormal(normal);
    const signed = point.clone().sub(found.point).dot(normal);
    if (signed < 0 && found.distance > depth) inside[k] = 1;
  }
  return inside;
}
