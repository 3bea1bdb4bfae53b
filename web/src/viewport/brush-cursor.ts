// The brush's footprint under the pointer (issue 23: there was no radius cursor): a ring on the
// transferred garment, in the plane of the triangle under the pointer. A dab's radius is in the
// source garment's space; on the result it is drawn scaled by how much that triangle grew (the
// square root of its area ratio), so the ring covers about what a dab there covers.
import { BufferAttribute, BufferGeometry, LineBasicMaterial, LineLoop, Vector3 } from 'three';

const SEGMENTS = 48;

export class BrushCursor {
  readonly object: LineLoop;

  constructor() {
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new BufferAttribute(new Float32Array(3 * SEGMENTS), 3));
    this.object = new LineLoop(geometry, new LineBasicMaterial({ color: 0xffffff, depthTest: false, transparent: true, opacity: 0.9 }));
    this.object.name = 'brush-cursor';
    this.object.renderOrder = 20;
    this.object.visible = false;
    this.object.frustumCulled = false;
    this.object.raycast = () => {};
  }

  /** The ring's radius in the view's units while shown, else null (read by the tests). */
  get radius(): number | null {
    return this.object.visible ? (this.object.userData.radius as number) : null;
  }

  /** Shows the ring round `center`, in the plane with normal `normal`, of `radius`. */
  show(center: Vector3, normal: Vector3, radius: number): void {
    const n = normal.clone().normalize();
    const u = new Vector3(1, 0, 0).cross(n);
    if (u.lengthSq() < 1e-6) u.set(0, 1, 0).cross(n);
    u.normalize();
    const v = n.clone().cross(u);
    const position = this.object.geometry.getAttribute('position') as BufferAttribute;
    // a hair off the surface, towards the side the normal faces, so the ring is not buried in it
    const lifted = center.clone().addScaledVector(n, radius * 0.02);
    for (let k = 0; k < SEGMENTS; k++) {
      const angle = (2 * Math.PI * k) / SEGMENTS;
      const p = lifted.clone().addScaledVector(u, radius * Math.cos(angle)).addScaledVector(v, radius * Math.sin(angle));
      position.setXYZ(k, p.x, p.y, p.z);
    }
    position.needsUpdate = true;
    this.object.userData.radius = radius;
    this.object.visible = true;
  }

  hide(): void {
    this.object.visible = false;
  }

  dispose(): void {
    this.object.removeFromParent();
    this.object.geometry.dispose();
    (this.object.material as LineBasicMaterial).dispose();
  }
}

/**
 * How much a triangle grew from its source: sqrt(area after / area before), 1 for a degenerate
 * source triangle. `after` and `before` are the three corners each.
 */
export function triangleGrowth(after: [Vector3, Vector3, Vector3], before: [Vector3, Vector3, Vector3]): number {
  const area = ([a, b, c]: [Vector3, Vector3, Vector3]) => b.clone().sub(a).cross(c.clone().sub(a)).length() / 2;
  const source = area(before);
  return source > 0 ? Math.sqrt(area(after) / source) : 1;
}
