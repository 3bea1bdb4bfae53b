// Mirror (issue 17): a marker, or a loop's points, copied to the other side of a body across its
// symmetry plane (the plane the solver's suggestion finds: suggest.rs, `body_frames`). Pure: the
// caller snaps the mirrored points onto the surfaces and runs the command.
//
// A marker named "... l" or "... r" (the template's sides) mirrors onto its partner: the partner's
// target moves there when the job has the partner (one `marker.move`), else a new pair by the
// partner's name is added, its source mirrored across the source's plane. Any other marker is
// copied as a new pair named "<name> mirrored". A marker on the plane has no other side. A loop's
// points on one side move their partners on the other side (`planLoopMirror`).
import type { Command } from './commands';
import type { Job, MarkerPair, Vec3 } from './job';

/** A symmetry plane: a point of it and its unit normal (the body's left). */
export interface Plane {
  origin: Vec3;
  normal: Vec3;
}

/** `p` reflected across `plane`. */
export function mirrorPoint(p: Vec3, plane: Plane): Vec3 {
  const n = plane.normal;
  const d = 2 * ((p[0] - plane.origin[0]) * n[0] + (p[1] - plane.origin[1]) * n[1] + (p[2] - plane.origin[2]) * n[2]);
  return [p[0] - d * n[0], p[1] - d * n[1], p[2] - d * n[2]];
}

/** Signed distance of `p` from `plane` (positive on the normal's side). */
export function planeDistance(p: Vec3, plane: Plane): number {
  const n = plane.normal;
  return (p[0] - plane.origin[0]) * n[0] + (p[1] - plane.origin[1]) * n[1] + (p[2] - plane.origin[2]) * n[2];
}

/** "knee l" -> "knee r" and back; null for a name without a side. */
export function partnerName(name: string | undefined): string | null {
  const sided = /^(.*) ([lr])$/.exec(name ?? '');
  if (!sided) return null;
  return `${sided[1]} ${sided[2] === 'l' ? 'r' : 'l'}`;
}

/** What mirroring marker `index` does, before the points are snapped onto the surfaces. */
export type MirrorPlan =
  | { kind: 'move'; index: number; from: Vec3; to: Vec3; name: string }
  | { kind: 'add'; marker: MarkerPair };

/**
 * The mirror of marker `index` of `job` across the target's plane (and, for a new pair, the source's).
 * @throws Error naming the marker when it sits on the target's plane (within `onPlaneShare` of the
 * body's diagonal `diagonal`), or when a new pair needs the source's plane and there is none.
 */
export function planMirror(job: Job, index: number, target: Plane, source: Plane | null, diagonal: number, onPlaneShare = 0.01): MirrorPlan {
  const marker = job.markers[index];
  if (!marker) throw new RangeError(`the job has ${job.markers.length} markers; there is no marker ${index + 1}`);
  const label = marker.name ?? `marker ${index + 1}`;
  const to = mirrorPoint(marker.target, target);
  const partner = partnerName(marker.name);
  const found = partner === null ? -1 : job.markers.findIndex((m) => m.name === partner);
  if (found >= 0) {
    const other = job.markers[found] as MarkerPair;
    return { kind: 'move', index: found, from: other.target, to, name: partner as string };
  }
  if (partner === null && Math.abs(planeDistance(marker.target, target)) < onPlaneShare * diagonal) {
    throw new Error(`${label} sits on the target's symmetry plane: its mirror is itself (mirror a marker of one side)`);
  }
  if (!source) throw new Error(`the source body has no symmetry plane, so ${label} has no mirrored source point: place the pair by hand`);
  return { kind: 'add', marker: { source: mirrorPoint(marker.source, source), target: to, name: partner ?? `${label} mirrored` } };
}

/** The one undo step of `plan` (its points snapped onto the surfaces by the caller). */
export function mirrorCommand(job: Job, plan: MirrorPlan): Command {
  if (plan.kind === 'move') return { type: 'marker.move', index: plan.index, side: 'target', from: plan.from, to: plan.to };
  return { type: 'marker.add', index: job.markers.length, marker: plan.marker };
}

/** One loop point moved by a loop's mirror. */
export interface LoopPointMove {
  at: number;
  from: Vec3;
  to: Vec3;
}

/**
 * A loop's points on one side of `plane` mirrored onto the other (`from` 'left': the normal's side,
 * the body's left): each point of that side moves the nearest point of the other side, not moved yet,
 * onto its mirror image. Points within `onPlane` of the plane stay where they are, and no point is
 * added, so the loop keeps its order. Empty when either side has no point.
 */
export function planLoopMirror(points: readonly Vec3[], plane: Plane, from: 'left' | 'right', onPlane: number): LoopPointMove[] {
  const sign = from === 'left' ? 1 : -1;
  const side = (p: Vec3) => {
    const d = sign * planeDistance(p, plane);
    return d > onPlane ? 1 : d < -onPlane ? -1 : 0;
  };
  const others = new Set(points.flatMap((p, at) => (side(p) === -1 ? [at] : [])));
  const moves: LoopPointMove[] = [];
  for (const p of points) {
    if (side(p) !== 1 || others.size === 0) continue;
    const image = mirrorPoint(p, plane);
    let best = -1;
    let bestDistance = Infinity;
    for (const at of others) {
      const q = points[at] as Vec3;
      const d = Math.hypot(q[0] - image[0], q[1] - image[1], q[2] - image[2]);
      if (d < bestDistance) [best, bestDistance] = [at, d];
    }
    others.delete(best);
    moves.push({ at: best, from: points[best] as Vec3, to: image });
  }
  return moves;
}

/** The one undo step of a loop's mirror (its points snapped onto the surface by the caller). */
export function loopMirrorCommand(index: number, name: string, moves: readonly LoopPointMove[]): Command {
  return {
    type: 'batch',
    label: `mirror loop "${name}"`,
    commands: moves.map((move) => ({ type: 'loop.point.move', index, side: 'target', at: move.at, from: move.from, to: move.to })),
  };
}
