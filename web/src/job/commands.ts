// Every edit of the job is a command: plain data (so it serialises, as the three.js editor's commands
// do) that `applyCommand` runs forwards or backwards on an immutable job. One command per click or
// stroke: a drag that moves a marker is one `marker.move` from where it started to where it ended.
import type { GarmentRef, Job, JobSide, LoopMeasure, LoopPair, MarkerPair, MeshRef, Vec3, WeightDab } from './job';

export type MeshSlot = 'source_body' | 'target_body';

export type Command =
  | { type: 'marker.add'; index: number; marker: MarkerPair }
  | { type: 'marker.delete'; index: number; marker: MarkerPair }
  | { type: 'marker.move'; index: number; side: JobSide; from: Vec3; to: Vec3 }
  | { type: 'marker.rename'; index: number; from: string | undefined; to: string | undefined }
  | { type: 'loop.add'; index: number; loop: LoopPair }
  | { type: 'loop.delete'; index: number; loop: LoopPair }
  | { type: 'loop.rename'; index: number; from: string; to: string }
  | { type: 'loop.measure'; index: number; from: LoopMeasure | undefined; to: LoopMeasure | undefined }
  | { type: 'loop.point.add'; index: number; side: JobSide; at: number; point: Vec3 }
  | { type: 'loop.point.delete'; index: number; side: JobSide; at: number; point: Vec3 }
  | { type: 'loop.point.move'; index: number; side: JobSide; at: number; from: Vec3; to: Vec3 }
  | { type: 'mesh.set'; slot: MeshSlot; from: MeshRef; to: MeshRef }
  | { type: 'garments.set'; from: GarmentRef[]; to: GarmentRef[] }
  | { type: 'job.replace'; from: Job; to: Job }
  /** The texture-weight dabs after a brush stroke (paint, erase, or moving the logo): one per stroke. */
  | { type: 'weights.set'; label: string; from: WeightDab[]; to: WeightDab[] }
  /** A seam the user marked on garment `garment` (a polyline of its vertices), one undo step a seam. */
  | { type: 'seam.add'; garment: number; index: number; seam: Vec3[] }
  | { type: 'seam.delete'; garment: number; index: number; seam: Vec3[] }
  /** Several commands as one undo step (a drop of several files). */
  | { type: 'batch'; label: string; commands: Command[] };

/** A short line for the undo menu ("Undo move marker 3"). */
export function describeCommand(command: Command): string {
  switch (command.type) {
    case 'marker.add':
      return `add marker ${command.index + 1}`;
    case 'marker.delete':
      return `delete marker ${command.index + 1}`;
    case 'marker.move':
      return `move marker ${command.index + 1}`;
    case 'marker.rename':
      return `rename marker ${command.index + 1}`;
    case 'loop.add':
      return `add loop "${command.loop.name}"`;
    case 'loop.delete':
      return `delete loop "${command.loop.name}"`;
    case 'loop.rename':
      return `rename loop to "${command.to}"`;
    case 'loop.measure':
      return `measure loop by ${command.to ?? 'geodesic'}`;
    case 'loop.point.add':
      return `add a loop point`;
    case 'loop.point.delete':
      return `delete a loop point`;
    case 'loop.point.move':
      return `move a loop point`;
    case 'mesh.set':
      return `set the ${command.slot.replace('_', ' ')}`;
    case 'garments.set':
      return 'set the garments';
    case 'job.replace':
      return 'open a job';
    case 'weights.set':
      return command.label;
    case 'seam.add':
      return `add seam ${command.index + 1}`;
    case 'seam.delete':
      return `delete seam ${command.index + 1}`;
    case 'batch':
      return command.label;
  }
}

/** The command that undoes `command`. */
export function inverse(command: Command): Command {
  switch (command.type) {
    case 'marker.add':
      return { ...command, type: 'marker.delete' };
    case 'marker.delete':
      return { ...command, type: 'marker.add' };
    case 'loop.add':
      return { ...command, type: 'loop.delete' };
    case 'loop.delete':
      return { ...command, type: 'loop.add' };
    case 'loop.point.add':
      return { ...command, type: 'loop.point.delete' };
    case 'loop.point.delete':
      return { ...command, type: 'loop.point.add' };
    case 'seam.add':
      return { ...command, type: 'seam.delete' };
    case 'seam.delete':
      return { ...command, type: 'seam.add' };
    case 'batch':
      return { ...command, commands: command.commands.map(inverse).reverse() };
    case 'marker.move':
    case 'marker.rename':
    case 'loop.rename':
    case 'loop.measure':
    case 'loop.point.move':
    case 'mesh.set':
    case 'garments.set':
    case 'job.replace':
    case 'weights.set':
      return { ...command, from: command.to, to: command.from } as Command;
  }
}

/**
 * `job` with `command` applied (a new object; `job` is not changed).
 * @throws RangeError when the command names a marker, loop or point the job does not have.
 */
export function applyCommand(job: Job, command: Command): Job {
  const markerAt = (index: number): MarkerPair => {
    const marker = job.markers[index];
    if (!marker) throw new RangeError(`the job has ${job.markers.length} markers; there is no marker ${index + 1}`);
    return marker;
  };
  const loopAt = (index: number): LoopPair => {
    const loop = job.loops[index];
    if (!loop) throw new RangeError(`the job has ${job.loops.length} loops; there is no loop ${index + 1}`);
    return loop;
  };
  const withLoop = (index: number, change: (loop: LoopPair) => LoopPair): Job => ({
    ...job,
    loops: job.loops.map((loop, k) => (k === index ? change(loop) : loop)),
  });
  const copy = (p: Vec3): Vec3 => [p[0], p[1], p[2]];
  switch (command.type) {
    case 'marker.add':
      return { ...job, markers: insert(job.markers, command.index, cloneMarker(command.marker)) };
    case 'marker.delete':
      markerAt(command.index);
      return { ...job, markers: job.markers.filter((_, k) => k !== command.index) };
    case 'marker.move': {
      const marker = markerAt(command.index);
      const moved = { ...marker, [command.side]: copy(command.to) };
      return { ...job, markers: job.markers.map((m, k) => (k === command.index ? moved : m)) };
    }
    case 'marker.rename': {
      const { name: _, ...rest } = markerAt(command.index);
      const renamed = command.to === undefined ? rest : { ...rest, name: command.to };
      return { ...job, markers: job.markers.map((m, k) => (k === command.index ? renamed : m)) };
    }
    case 'loop.add':
      return { ...job, loops: insert(job.loops, command.index, cloneLoop(command.loop)) };
    case 'loop.delete':
      loopAt(command.index);
      return { ...job, loops: job.loops.filter((_, k) => k !== command.index) };
    case 'loop.rename':
      loopAt(command.index);
      return withLoop(command.index, (loop) => ({ ...loop, name: command.to }));
    case 'loop.measure':
      loopAt(command.index);
      return withLoop(command.index, (loop) => {
        const { measure: _, ...rest } = loop;
        return command.to === undefined ? rest : { ...rest, measure: command.to };
      });
    case 'loop.point.add': {
      const loop = loopAt(command.index);
      if (command.at < 0 || command.at > loop[command.side].length) throw new RangeError(`no place ${command.at} in the loop`);
      return withLoop(command.index, (l) => ({ ...l, [command.side]: insert(l[command.side], command.at, copy(command.point)) }));
    }
    case 'loop.point.delete': {
      const loop = loopAt(command.index);
      if (!loop[command.side][command.at]) throw new RangeError(`loop "${loop.name}" has no ${command.side} point ${command.at + 1}`);
      return withLoop(command.index, (l) => ({ ...l, [command.side]: l[command.side].filter((_, k) => k !== command.at) }));
    }
    case 'loop.point.move': {
      const loop = loopAt(command.index);
      if (!loop[command.side][command.at]) throw new RangeError(`loop "${loop.name}" has no ${command.side} point ${command.at + 1}`);
      return withLoop(command.index, (l) => ({
        ...l,
        [command.side]: l[command.side].map((p, k) => (k === command.at ? copy(command.to) : p)),
      }));
    }
    case 'mesh.set':
      return { ...job, [command.slot]: { uri: command.to.uri } };
    case 'garments.set':
      return { ...job, garments: command.to.map((garment) => ({ ...garment })) };
    case 'job.replace':
      return structuredClone(command.to);
    case 'weights.set':
      return { ...job, texture_weights: structuredClone(command.to) };
    case 'seam.add':
    case 'seam.delete': {
      const garment = job.garments[command.garment];
      if (!garment) throw new RangeError(`the job has ${job.garments.length} garments; there is no garment ${command.garment + 1}`);
      const seams = garment.seams ?? [];
      let next: Vec3[][];
      if (command.type === 'seam.add') {
        next = insert(seams, command.index, command.seam.map(copy));
      } else {
        if (!seams[command.index]) throw new RangeError(`garment ${command.garment + 1} has ${seams.length} seams; there is no seam ${command.index + 1}`);
        next = seams.filter((_, k) => k !== command.index);
      }
      const { seams: _, ...rest } = garment;
      const changed: GarmentRef = next.length > 0 ? { ...rest, seams: next } : rest;
      return { ...job, garments: job.garments.map((g, k) => (k === command.garment ? changed : g)) };
    }
    case 'batch':
      return command.commands.reduce(applyCommand, job);
  }
}

/**
 * One undo step that removes every marker and loop of `job` (null when it has none): the deletes
 * run last to first, so each names the index it has at that point.
 */
export function clearAnnotations(job: Job): Command | null {
  if (job.markers.length === 0 && job.loops.length === 0) return null;
  const markers = job.markers.map((marker, index): Command => ({ type: 'marker.delete', index, marker })).reverse();
  const loops = job.loops.map((loop, index): Command => ({ type: 'loop.delete', index, loop })).reverse();
  return { type: 'batch', label: 'clear the markers and loops', commands: [...markers, ...loops] };
}

function insert<T>(list: readonly T[], index: number, item: T): T[] {
  if (index < 0 || index > list.length) throw new RangeError(`cannot insert at ${index} in a list of ${list.length}`);
  return [...list.slice(0, index), item, ...list.slice(index)];
}

function cloneMarker(marker: MarkerPair): MarkerPair {
  return structuredClone(marker);
}

function cloneLoop(loop: LoopPair): LoopPair {
  return structuredClone(loop);
}
