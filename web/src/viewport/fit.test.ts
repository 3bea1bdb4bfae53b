import { PerspectiveCamera, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import { fitDistance } from './viewport';

/** Projects `points` with a camera at `center + distance * direction` looking at `center`; NDC extents. */
function ndcExtent(points: Float32Array, center: Vector3, direction: Vector3, distance: number, aspect: number) {
  const camera = new PerspectiveCamera(35, aspect, 0.001, 1000);
  camera.position.copy(center).addScaledVector(direction.clone().normalize(), distance);
  camera.lookAt(center);
  camera.updateMatrixWorld();
  let maxX = 0;
  let maxY = 0;
  for (let k = 0; k < points.length; k += 3) {
    const p = new Vector3(points[k], points[k + 1], points[k + 2]).project(camera);
    maxX = Math.max(maxX, Math.abs(p.x));
    maxY = Math.max(maxY, Math.abs(p.y));
  }
  return { maxX, maxY };
}

describe('fitDistance', () => {
  // A tall, thin figure: a cross of points (arms out), off the origin.
  const points = new Float32Array([0, 0, 0, 0, 10, 0, -3, 7, 0, 3, 7, 0, 0, 5, 1, 0, 5, -1].map((v, k) => (k % 3 === 0 ? v + 2 : v)));
  const center = new Vector3(2, 5, 0);

  for (const [label, direction, aspect] of [
    ['from the front, wide view', new Vector3(0, 0, 1), 1.6],
    ['from three quarters, tall view', new Vector3(0.55, 0.3, 1), 0.6],
    ['from above', new Vector3(0, 1, 0), 1],
  ] as const) {
    it(`puts every point just inside the view ${label}`, () => {
      const distance = fitDistance([points], center, direction, 35, aspect);
      const { maxX, maxY } = ndcExtent(points, center, direction, distance, aspect);
      expect(Math.max(maxX, maxY)).toBeCloseTo(1, 5); // touches the edge on one axis
      expect(maxX).toBeLessThanOrEqual(1 + 1e-6);
      expect(maxY).toBeLessThanOrEqual(1 + 1e-6);
    });
  }
});
