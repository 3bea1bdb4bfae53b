import { describe, expect, it } from 'vitest';
import { Vector3 } from 'three';
import { BrushCursor, triangleGrowth } from './brush-cursor';

describe('brush cursor', () => {
  it('draws a ring of the radius round the centre, in the plane of the normal', () => {
    const cursor = new BrushCursor();
    expect(cursor.radius).toBeNull();
    cursor.show(new Vector3(1, 2, 3), new Vector3(0, 0, 2), 0.5);
    expect(cursor.radius).toBe(0.5);
    const position = cursor.object.geometry.getAttribute('position');
    for (let k = 0; k < position.count; k++) {
      const p = new Vector3().fromBufferAttribute(position, k);
      expect(Math.hypot(p.x - 1, p.y - 2)).toBeCloseTo(0.5, 5);
      expect(p.z).toBeCloseTo(3 + 0.01, 5);
    }
    cursor.hide();
    expect(cursor.radius).toBeNull();
  });

  it('scales by the square root of the area ratio', () => {
    const before: [Vector3, Vector3, Vector3] = [new Vector3(0, 0, 0), new Vector3(1, 0, 0), new Vector3(0, 1, 0)];
    const after = before.map((p) => p.clone().multiplyScalar(3)) as [Vector3, Vector3, Vector3];
    expect(triangleGrowth(after, before)).toBeCloseTo(3, 10);
    expect(triangleGrowth(after, [before[0], before[0], before[0]])).toBe(1);
  });
});
