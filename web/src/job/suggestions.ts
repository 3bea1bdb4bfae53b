// Suggested markers and loops (issue 17) as the app merges them into the job: pure data, no DOM, no
// solver. The job asks the solver only for what it lacks, by name: a template marker whose name no
// marker of the job has, a template loop the job has not drawn, and a loop drawn on the source only.
// What the user placed is never sent and never changed. The whole suggestion comes back as ONE
// command (a batch), so one undo takes it all away.
//
// Confidences are not part of the job file (SPEC section 2 keys are strict): they are kept beside it,
// keyed by the marker's (or loop's) name and suggested target, so a suggestion that the user moved
// (checked by hand) loses its flag, and an undo of the move brings the flag back.
import type { Command } from './commands';
import type { Job, LoopPair, MarkerPair, Vec3 } from './job';

/** The source's named marker set and loops, on the source body they were placed on. */
export interface SuggestTemplate {
  /** The source body the template's points are on (a job URI). */
  sourceUri: string;
  markers: { name: string; source: Vec3 }[];
  loops: { name: string; source: Vec3[] }[];
}

/** One entry of `markers_suggested` / `loops_suggested` (api/suggest.rs, README "Suggested targets"). */
export interface SuggestedEntry {
  /** Its index in the job that was sent. */
  index: number;
  name: string;
  /** A marker's target point, or a loop's target points. */
  target: Vec3 | Vec3[];
  confidence: number;
  low_confidence: boolean;
  rule: string;
}

/** What `suggest_job` returns beside the completed job. */
export interface SuggestedReport {
  markers_suggested?: SuggestedEntry[];
  loops_suggested?: SuggestedEntry[];
  body_plan?: string | null;
  summary?: string;
}

/** What one press of Suggest asks for, and where each answer goes. */
export interface SuggestPlan {
  /** The job sent to the solver: the meshes and only the entries to suggest, with no target. */
  request: Record<string, unknown>;
  /** Sent marker k becomes a new marker pair with this name and source point. */
  markers: { name: string; source: Vec3 }[];
  /** Sent loop k fills job loop `fill` (drawn on the source only), or is a new loop (`fill` null). */
  loops: { name: string; source: Vec3[]; fill: number | null }[];
  /** What the job lacks and cannot be suggested (a loop with no rule for its name), said to the user. */
  skipped: string[];
}

/** The loop names the solver's rules know (suggest.rs: chest, waist, hips, neck). */
export const SUGGESTED_LOOP_NAMES = ['chest', 'waist', 'hips', 'neck'] as const;

/**
 * What Suggest would fill in `job` from `template`: the template's markers and loops the job has no
 * entry of that name for, and the job's loops drawn on the source only (by a name with a rule). Null
 * when the job lacks nothing.
 */
export function planSuggestion(job: Job, template: SuggestTemplate): SuggestPlan | null {
  const markerNames = new Set(job.markers.map((marker) => marker.name).filter((name): name is string => name !== undefined));
  const loopNames = new Set(job.loops.map((loop) => loop.name));
  const markers = template.markers.filter((marker) => !markerNames.has(marker.name)).map((m) => ({ name: m.name, source: copy(m.source) }));
  const loops: SuggestPlan['loops'] = [];
  const skipped: string[] = [];
  for (const [index, loop] of job.loops.entries()) {
    if (loop.target.length > 0) continue;
    if (!(SUGGESTED_LOOP_NAMES as readonly string[]).includes(loop.name)) {
      skipped.push(`loop "${loop.name}" (suggestion knows ${SUGGESTED_LOOP_NAMES.join(', ')}): draw its target points by hand`);
    } else if (loop.source.length < 2) {
      skipped.push(`loop "${loop.name}" has ${loop.source.length} source point(s): draw at least 2 first`);
    } else {
      loops.push({ name: loop.name, source: loop.source.map(copy), fill: index });
    }
  }
  for (const loop of template.loops) {
    if (!loopNames.has(loop.name)) loops.push({ name: loop.name, source: loop.source.map(copy), fill: null });
  }
  if (markers.length === 0 && loops.length === 0) return null;
  const request = {
    version: 1,
    source_body: { ...job.source_body },
    garments: job.garments.map((garment) => ({ uri: garment.uri })),
    target_body: { ...job.target_body },
    markers: markers.map((marker) => ({ name: marker.name, source: marker.source })),
    loops: loops.map((loop) => ({ name: loop.name, source: loop.source })),
  };
  return { request, markers, loops, skipped };
}

/** A suggestion the app shows: where it went and how sure the solver was. */
export interface PlacedSuggestion {
  kind: 'marker' | 'loop';
  name: string;
  confidence: number;
  low: boolean;
  /** `suggestionKey` of the entry as placed. */
  key: string;
}

/**
 * The one undo step that puts the solver's answer `report` to `plan` into `job`: new markers and
 * loops appended, source-only loops given their target points. Throws when the answer does not match
 * what was asked (a solver bug, not the user's).
 */
export function suggestionCommand(job: Job, plan: SuggestPlan, report: SuggestedReport): { command: Command; placed: PlacedSuggestion[] } {
  const commands: Command[] = [];
  const placed: PlacedSuggestion[] = [];
  const markerEntries = report.markers_suggested ?? [];
  const loopEntries = report.loops_suggested ?? [];
  if (markerEntries.length !== plan.markers.length || loopEntries.length !== plan.loops.length) {
    throw new Error(`the solver suggested ${markerEntries.length} markers and ${loopEntries.length} loops for the ${plan.markers.length} and ${plan.loops.length} asked`);
  }
  for (const entry of markerEntries) {
    const asked = plan.markers[entry.index];
    if (!asked || !isPoint(entry.target)) throw new Error(`the solver's suggested marker ${entry.index} ("${entry.name}") is not one that was asked`);
    const marker: MarkerPair = { source: copy(asked.source), target: copy(entry.target), name: asked.name };
    commands.push({ type: 'marker.add', index: job.markers.length + commands.length, marker });
    placed.push({ kind: 'marker', name: asked.name, confidence: entry.confidence, low: entry.low_confidence, key: markerSuggestionKey(marker) });
  }
  let added = 0;
  for (const entry of loopEntries) {
    const asked = plan.loops[entry.index];
    const points = Array.isArray(entry.target) && entry.target.every(isPoint) ? (entry.target as Vec3[]).map(copy) : null;
    if (!asked || !points || points.length < 2) throw new Error(`the solver's suggested loop ${entry.index} ("${entry.name}") is not one that was asked`);
    if (asked.fill === null) {
      const loop: LoopPair = { name: asked.name, source: asked.source.map(copy), target: points };
      commands.push({ type: 'loop.add', index: job.loops.length + added++, loop });
    } else {
      for (const [at, point] of points.entries()) commands.push({ type: 'loop.point.add', index: asked.fill, side: 'target', at, point });
    }
    placed.push({ kind: 'loop', name: asked.name, confidence: entry.confidence, low: entry.low_confidence, key: loopSuggestionKey({ name: asked.name, target: points }) });
  }
  const counted = (n: number, what: string) => `${n} ${what}${n === 1 ? '' : 's'}`;
  const label = `suggest ${counted(markerEntries.length, 'marker')} and ${counted(loopEntries.length, 'loop')}`;
  return { command: { type: 'batch', label, commands }, placed };
}

/** A marker's key among the suggestions: its name and target, so moving it by hand drops the flag. */
export function markerSuggestionKey(marker: { name?: string; target: Vec3 }): string {
  return `marker\u0000${marker.name ?? ''}\u0000${pointKey(marker.target)}`;
}

export function loopSuggestionKey(loop: { name: string; target: Vec3[] }): string {
  return `loop\u0000${loop.name}\u0000${loop.target.map(pointKey).join(';')}`;
}

/** The suggestions of this session, by key (`markerSuggestionKey`, `loopSuggestionKey`). */
export class SuggestionMarks {
  private readonly byKey = new Map<string, PlacedSuggestion>();

  add(placed: readonly PlacedSuggestion[]): void {
    for (const entry of placed) this.byKey.set(entry.key, entry);
  }

  clear(): void {
    this.byKey.clear();
  }

  /** The suggestion `marker` still is (not moved since), or null. */
  ofMarker(marker: { name?: string; target: Vec3 }): PlacedSuggestion | null {
    return this.byKey.get(markerSuggestionKey(marker)) ?? null;
  }

  ofLoop(loop: { name: string; target: Vec3[] }): PlacedSuggestion | null {
    return loop.target.length === 0 ? null : (this.byKey.get(loopSuggestionKey(loop)) ?? null);
  }

  /** The low-confidence suggestions still in `job` as suggested, lowest first: the user's list to check. */
  toCheck(job: Job): { kind: 'marker' | 'loop'; index: number; name: string; confidence: number }[] {
    const found = [
      ...job.markers.map((marker, index) => ({ index, mark: this.ofMarker(marker) })),
      ...job.loops.map((loop, index) => ({ index, mark: this.ofLoop(loop) })),
    ];
    return found
      .flatMap(({ index, mark }) => (mark?.low ? [{ kind: mark.kind, index, name: mark.name, confidence: mark.confidence }] : []))
      .sort((a, b) => a.confidence - b.confidence);
  }
}

/** "check: knee l (confidence 0.31)". */
export function checkLine(entry: { kind: 'marker' | 'loop'; name: string; confidence: number }): string {
  return `check: ${entry.kind === 'loop' ? 'loop ' : ''}${entry.name} (confidence ${entry.confidence.toFixed(2)})`;
}

/** The template out of a job whose markers are named and placed on `sourceUri` (a preset's). */
export function templateOf(job: Job, sourceUri: string): SuggestTemplate {
  return {
    sourceUri,
    markers: job.markers.flatMap((marker) => (marker.name ? [{ name: marker.name, source: copy(marker.source) }] : [])),
    loops: job.loops.filter((loop) => loop.source.length >= 2).map((loop) => ({ name: loop.name, source: loop.source.map(copy) })),
  };
}

function pointKey(p: Vec3): string {
  return p.map((x) => x.toPrecision(9)).join(',');
}

function isPoint(value: unknown): value is Vec3 {
  return Array.isArray(value) && value.length === 3 && value.every((x) => typeof x === 'number' && Number.isFinite(x));
}

function copy(p: Vec3): Vec3 {
  return [p[0], p[1], p[2]];
}
