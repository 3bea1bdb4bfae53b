// The lengths of the job's loops, measured by the solver on each body (SPEC: geodesic or tape), and
// kept current: a loop side is measured again when its points, its measure or its body change, and a
// point being dragged is re-measured live (one request in flight, the latest position waiting; a
// geodesic loop is edited in place, its two segments re-solved). Issue 19: this was part of app.ts.
import type { Job, JobSide, Vec3 } from '../job/job';
import type { LoopMeasurement } from '../solver/protocol';
import { SIDES } from '../state';

/** What the lengths need of the app. */
export interface LoopLengthsHost {
  /** The job as it is now. */
  job(): Job;
  /** The solver id of the body shown on `side`, or undefined while it is not loaded. */
  bodySolverId(side: JobSide): number | undefined;
  readonly solver: {
    measureLoop(id: number, name: string, points: Vec3[], measure: 'geodesic' | 'tape'): Promise<LoopMeasurement>;
    moveLoopPoint(id: number, index: number, point: Vec3): Promise<LoopMeasurement>;
  };
  /** A measurement on `side` arrived (to redraw its loops and the panels). */
  measured(side: JobSide): void;
}

interface MeasuredLoop {
  key: string;
  result: LoopMeasurement | null;
  error: string | null;
}

/** The point of a loop being dragged, before the drag is committed. */
interface LivePoint {
  index: number;
  side: JobSide;
  at: number;
  position: Vec3;
}

export class LoopLengths {
  private readonly measured = new Map<string, MeasuredLoop>();
  private live: LivePoint | null = null;
  private liveRequest: { busy: boolean; queued: Vec3 | null; primed: boolean } = { busy: false, queued: null, primed: false };

  constructor(private readonly host: LoopLengthsHost) {}

  /** The measured length of loop `index` on `side`, or why there is none. */
  measurement(index: number, side: JobSide): { length: number | null; error: string | null; pending: boolean } {
    const loop = this.host.job().loops[index];
    if (!loop || loop[side].length < 2) return { length: null, error: null, pending: false };
    const entry = this.measured.get(slotOf(side, index));
    const key = this.keyOf(index, side, this.pointsOf(index, side));
    if (!entry || entry.key !== key) return { length: null, error: null, pending: true };
    // asked, not answered yet
    if (entry.result === null && entry.error === null) return { length: null, error: null, pending: true };
    return { length: entry.result?.length ?? null, error: entry.error, pending: false };
  }

  /** The loop's points on `side` as drawn now: the dragged point where it is being dragged. */
  pointsOf(index: number, side: JobSide): Vec3[] {
    const loop = this.host.job().loops[index];
    if (!loop) return [];
    const points = loop[side];
    const live = this.live;
    if (live && live.index === index && live.side === side) return points.map((p, k) => (k === live.at ? live.position : p));
    return points;
  }

  /** The measured path of loop `index` on `side` (#Q x 3, closed), or null. */
  pathOf(index: number, side: JobSide): number[] | null {
    return this.measured.get(slotOf(side, index))?.result?.path ?? null;
  }

  /** Asks the solver for every loop side whose points changed since it was last measured. */
  measureAll(): void {
    for (const [index, loop] of this.host.job().loops.entries()) {
      for (const side of SIDES) {
        const slot = slotOf(side, index);
        const points = loop[side];
        const body = this.host.bodySolverId(side);
        if (points.length < 2 || body === undefined) continue;
        const key = this.keyOf(index, side, points);
        if (this.measured.get(slot)?.key === key) continue;
        const request: MeasuredLoop = { key, result: null, error: null };
        this.measured.set(slot, request);
        this.host.solver
          .measureLoop(body, loop.name, points, loop.measure ?? 'geodesic')
          .then(
            (result) => {
              request.result = result;
            },
            (error: unknown) => {
              request.error = messageOf(error);
            },
          )
          .finally(() => {
            if (this.measured.get(slot) === request) this.host.measured(side);
          });
      }
    }
  }

  /** Point `at` of loop `index` on `side` is being dragged to `position`: re-measured live. */
  preview(index: number, side: JobSide, at: number, position: Vec3): void {
    const starting = !this.live || this.live.index !== index || this.live.side !== side || this.live.at !== at;
    this.live = { index, side, at, position };
    if (starting) this.liveRequest = { busy: false, queued: null, primed: false };
    this.sendLive(position);
  }

  /** The drag ended (committed or not): the loop as the job has it is what counts. */
  endPreview(): void {
    this.live = null;
  }

  /** Forgets the measurements on `side` (its body is gone). */
  forgetSide(side: JobSide): void {
    for (const [slot] of this.measured) if (slot.startsWith(`${side}:`)) this.measured.delete(slot);
  }

  /** Forgets every measurement (the solver restarted). */
  clear(): void {
    this.measured.clear();
  }

  private keyOf(index: number, side: JobSide, points: Vec3[]): string {
    const loop = this.host.job().loops[index];
    return JSON.stringify([this.host.bodySolverId(side) ?? null, loop?.measure ?? 'geodesic', points]);
  }

  /** One live re-measure in flight at a time; the latest position waits for it. */
  private sendLive(position: Vec3): void {
    const live = this.live;
    const body = live ? this.host.bodySolverId(live.side) : undefined;
    const loop = live ? this.host.job().loops[live.index] : undefined;
    if (!live || body === undefined || !loop || loop[live.side].length < 2) return;
    if (this.liveRequest.busy) {
      this.liveRequest.queued = position;
      return;
    }
    const state = this.liveRequest;
    state.busy = true;
    const measure = loop.measure ?? 'geodesic';
    const points = this.pointsOf(live.index, live.side);
    const slot = slotOf(live.side, live.index);
    const key = this.keyOf(live.index, live.side, points);
    // Geodesic loops are edited in place (two segments re-solved); the first move primes the editor
    // with the loop as it was. A tape measure is re-read whole.
    const prime = measure === 'geodesic' && !state.primed ? this.host.solver.measureLoop(body, loop.name, loop[live.side], measure) : null;
    state.primed = true;
    const request =
      measure === 'geodesic' ? (prime ?? Promise.resolve()).then(() => this.host.solver.moveLoopPoint(body, live.at, position)) : this.host.solver.measureLoop(body, loop.name, points, measure);
    // A reply that comes after the drag ended is dropped: the loop as committed is measured anew.
    const current = () => this.liveRequest === state && this.live !== null;
    request
      .then(
        (result) => {
          if (current()) this.measured.set(slot, { key, result, error: null });
        },
        (error: unknown) => {
          if (current()) this.measured.set(slot, { key, result: null, error: messageOf(error) });
        },
      )
      .finally(() => {
        if (this.liveRequest !== state) return;
        state.busy = false;
        this.host.measured(live.side);
        const queued = state.queued;
        state.queued = null;
        if (queued) this.sendLive(queued);
      });
  }
}

function slotOf(side: JobSide, index: number): string {
  return `${side}:${index}`;
}

function messageOf(error: unknown): string {
  return error instanceof Error ? error.message : String(error);
}
