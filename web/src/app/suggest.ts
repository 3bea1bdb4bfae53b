// Suggest and Mirror (issue 17) for the app: the solver suggests the targets the job lacks, in the
// transfer worker (the UI does not wait on it), and the answer goes into the job as one undo step;
// Mirror copies a marker across the target's symmetry plane (`body_frames`), one undo step too.
//
// The template is the demo human's named marker set: the fox preset's 30 markers and 4 loops (the
// set the solver's own suggestion test uses). A job on another source body gets the template moved
// onto that body first, by the same suggestion (the biped rule), so a user's own human works too.
import { type Command, applyCommand, clearAnnotations } from '../job/commands';
import { type Job, type JobSide, type Vec3, parseJob, rebaseJob } from '../job/job';
import { type MirrorPlan, type Plane, loopMirrorCommand, mirrorCommand, planLoopMirror, planMirror } from '../job/mirror';
import {
  type SuggestPlan,
  type SuggestTemplate,
  type SuggestedReport,
  SuggestionMarks,
  planSuggestion,
  suggestionCommand,
  templateOf,
} from '../job/suggestions';
import { BUILTIN_TEXTURES, resolveUri } from '../presets';
import { SolverError } from '../solver/errors';
import type { SuggestRequest } from '../solver/protocol';
import { type SuggestAnswer, type TransferClient, isCancelled } from '../solver/transfer-client';

/** The preset whose named markers and loops are the template (on the demo human). */
export const TEMPLATE_JOB = 'presets/shirt-human-to-fox.job.json';
const JOB_NAME = 'job.json';

export interface SuggestHost {
  job(): Job;
  readonly baseUri: string;
  transferring(): boolean;
  execute(command: Command): void;
  localFiles(): Record<string, Uint8Array>;
  /** The closest point of `side`'s body surface to `point` (the loaded body; throws when there is none). */
  snap(side: JobSide, point: Vec3): Promise<Vec3>;
  /** The diagonal of `side`'s loaded body, or null. */
  diagonal(side: JobSide): number | null;
  showError(error: unknown): void;
  /** Something shown changed (the state, the note, the marks). */
  changed(): void;
}

/** A body's frame as `body_frames` returns it (suggest.rs `BodyFrame::to_json`), or why there is none. */
type FrameJson = { origin: Vec3; left: Vec3; plan: string; symmetry_error: number; confidence: number } | { error: string };

export class SuggestController {
  state: 'idle' | 'running' | 'done' | 'failed' = 'idle';
  /** One line for the panel: what the last Suggest or Mirror did. */
  note = '';
  /** The suggestions placed, with their confidences (not part of the job file). */
  readonly marks = new SuggestionMarks();
  /** What the last Suggest took in the worker (`ms`, files fetched too) and in the solver (`coreMs`), for the e2e test's figures. */
  lastTimes: { ms: number; coreMs: number } | null = null;
  private template: Promise<SuggestTemplate> | null = null;
  private frames: { key: string; value: Promise<Record<JobSide, FrameJson>> } | null = null;

  constructor(private readonly host: SuggestHost, private readonly transfer: Pick<TransferClient, 'suggest'>) {}

  get running(): boolean {
    return this.state === 'running';
  }

  /** The bodies changed: the marks and the planes were for the old ones. */
  bodiesChanged(): void {
    this.marks.clear();
    this.frames = null;
  }

  /**
   * Suggests every template marker and loop the job lacks (markers by name; loops by name, or drawn on
   * the source only) and adds them as one undo step. What the user placed is kept as it is, unless
   * `replace` (the bar after a new body: "Suggest new ones"): then every marker and loop goes first,
   * in the same undo step.
   */
  async suggest(replace = false): Promise<boolean> {
    if (!this.mayStart('suggest')) return false;
    const job = this.host.job();
    this.begin(replace ? 'Suggesting new markers and loops on the target…' : 'Suggesting the missing markers and loops on the target…');
    try {
      const template = await this.templateFor(job);
      const clear = replace ? clearAnnotations(job) : null;
      const base = clear ? applyCommand(job, clear) : job;
      const plan = planSuggestion(base, template);
      if (!plan) return this.end('done', 'Nothing to suggest: the job has every marker and loop of the template (delete one, or Clear all, to have it suggested)');
      const answer = await this.ask({ ...this.request(plan.request), suggest: 'targets' });
      const report = (JSON.parse(answer.text) as { suggested: SuggestedReport }).suggested;
      const current = this.host.job();
      if (current !== job && (clear !== null || !samePlan(planSuggestion(current, template), plan))) {
        return this.end('failed', 'The job changed while the suggestion ran: press Suggest again');
      }
      const { command, placed } = suggestionCommand(clear ? base : current, plan, report);
      this.marks.add(placed);
      this.host.execute(clear ? { type: 'batch', label: `replace the markers and loops: ${command.type === 'batch' ? command.label : 'suggest'}`, commands: [clear, command] } : command);
      this.lastTimes = { ms: answer.ms, coreMs: answer.coreMs };
      const low = placed.filter((p) => p.low).length;
      const skipped = plan.skipped.length > 0 ? ` Not suggested: ${plan.skipped.join('; ')}.` : '';
      return this.end(
        'done',
        `Suggested ${counted(plan.markers.length, 'marker')} and ${counted(plan.loops.length, 'loop')} on the target (${report.body_plan ?? '?'} rule) in ${(answer.ms / 1000).toFixed(1)} s; ${low === 0 ? 'none flagged' : `${low} to check (below 0.5)`}. ${clear ? 'The old markers and loops were cleared (one undo brings them back).' : 'Your own markers and loops were kept.'}${skipped}`,
      );
    } catch (error) {
      return this.fail(error, 'suggest');
    }
  }

  /** Copies marker `index` across the symmetry planes (onto its l/r partner, or as a new pair). */
  async mirror(index: number): Promise<boolean> {
    if (!this.mayStart('mirror')) return false;
    const job = this.host.job();
    this.begin('Finding the symmetry planes…');
    try {
      const { target, source } = await this.planes(job);
      const plan = planMirror(job, index, target, source, this.host.diagonal('target') ?? 1);
      const snapped: MirrorPlan =
        plan.kind === 'move'
          ? { ...plan, to: await this.host.snap('target', plan.to) }
          : { kind: 'add', marker: { ...plan.marker, source: await this.host.snap('source', plan.marker.source), target: await this.host.snap('target', plan.marker.target) } };
      if (this.host.job() !== job) return this.end('failed', 'The job changed while the planes were found: press Mirror again');
      this.host.execute(mirrorCommand(job, snapped));
      const name = job.markers[index]?.name ?? `marker ${index + 1}`;
      return this.end('done', snapped.kind === 'move' ? `Mirrored ${name} onto ${snapped.name}` : `Mirrored ${name} as a new pair, ${snapped.marker.name}`);
    } catch (error) {
      return this.fail(error, 'mirror');
    }
  }

  /**
   * Mirrors loop `index`'s target points on the body's `from` side onto the other side (each moves
   * its nearest partner there; none added), one undo step.
   */
  async mirrorLoop(index: number, from: 'left' | 'right'): Promise<boolean> {
    if (!this.mayStart('mirror')) return false;
    const job = this.host.job();
    const loop = job.loops[index];
    if (!loop) return false;
    this.begin('Finding the symmetry planes…');
    try {
      const { target } = await this.planes(job);
      // "on the plane": within 1% of the body's diagonal, as for a marker
      const moves = planLoopMirror(loop.target, target, from, 0.01 * (this.host.diagonal('target') ?? 1));
      const other = from === 'left' ? 'right' : 'left';
      if (moves.length === 0) throw new Error(`loop "${loop.name}" has no target points on both the body's ${from} and its ${other}: nothing to mirror onto`);
      const snapped = await Promise.all(moves.map(async (move) => ({ ...move, to: await this.host.snap('target', move.to) })));
      if (this.host.job() !== job) return this.end('failed', 'The job changed while the planes were found: press Mirror again');
      this.host.execute(loopMirrorCommand(index, loop.name, snapped));
      return this.end('done', `Mirrored loop ${loop.name}: ${snapped.length} point${snapped.length === 1 ? '' : 's'} on the body's ${other} moved onto the mirror images of the ${from}`);
    } catch (error) {
      return this.fail(error, 'mirror');
    }
  }

  /** The target's symmetry plane (else the core's reason, thrown) and the source's (null without one). */
  private async planes(job: Job): Promise<{ target: Plane; source: Plane | null }> {
    const frames = await this.framesFor(job);
    const target = planeOf(frames.target);
    if (!target.plane) throw new Error(target.error); // the core's message names the target body and what it lacks
    return { target: target.plane, source: planeOf(frames.source).plane };
  }

  /** Not while another suggestion runs, nor during a transfer (it runs in the same worker: asking would cancel it). */
  private mayStart(what: 'suggest' | 'mirror'): boolean {
    if (this.running) return false;
    if (!this.host.transferring()) return true;
    this.host.showError(new Error(`Cannot ${what} while the transfer runs: wait for it or cancel it`));
    return false;
  }

  private begin(note: string): void {
    this.state = 'running';
    this.note = note;
    this.host.changed();
  }

  private end(state: 'done' | 'failed', note: string): boolean {
    this.state = state;
    this.note = note;
    this.host.changed();
    return state === 'done';
  }

  private fail(error: unknown, what: 'suggest' | 'mirror'): boolean {
    if (isCancelled(error)) return this.end('failed', `The ${what === 'suggest' ? 'suggestion' : 'mirror'} was cancelled (a transfer started); nothing changed`);
    // The job is the app's own: an input error reads "Cannot suggest: <what is wrong>" (the core names the body).
    const message = error instanceof Error ? error.message.replace(/^job\.json: /, '') : String(error);
    const internal = error instanceof SolverError && error.kind !== 'input' && error.kind !== 'fetch';
    this.host.showError(new Error(`Cannot ${what}${internal ? ' (internal error, please report)' : ''}: ${message}`));
    return this.end('failed', `Nothing changed: the ${what === 'suggest' ? 'suggestion' : 'mirror'} failed (see the error)`);
  }

  private ask(request: SuggestRequest): Promise<SuggestAnswer> {
    return this.transfer.suggest(request);
  }

  private request(job: Record<string, unknown>) {
    return { jobText: JSON.stringify(job), jobName: JOB_NAME, baseUri: this.host.baseUri, localFiles: this.host.localFiles() };
  }

  /** The template on the job's source body: the demo human's as it is, another body's suggested from it. */
  private async templateFor(job: Job): Promise<SuggestTemplate> {
    const human = await (this.template ??= this.loadTemplate());
    if (job.source_body.uri === human.sourceUri) return human;
    // the demo human's set moved onto the user's source body (the biped rule), then used from there
    const onSource = { ...job, source_body: { uri: human.sourceUri }, target_body: job.source_body, markers: [], loops: [] };
    const plan = planSuggestion(onSource, human) as SuggestPlan;
    let answer: SuggestAnswer;
    try {
      answer = await this.ask({ ...this.request(plan.request), suggest: 'targets' });
    } catch (error) {
      // its messages speak of "the target body": here that is the user's source
      if (error instanceof Error && !isCancelled(error)) {
        error.message = `the demo human's markers could not be placed on your source body ${job.source_body.uri} first (${error.message.replace(/^job\.json: /, '')})`;
      }
      throw error;
    }
    const report = (JSON.parse(answer.text) as { suggested: SuggestedReport }).suggested;
    const moved = applyCommand(onSource, suggestionCommand(onSource, plan, report).command);
    // what was suggested on the user's source (the targets of that job) is the template there
    return {
      sourceUri: job.source_body.uri,
      markers: moved.markers.map((marker) => ({ name: marker.name ?? '', source: marker.target })),
      loops: moved.loops.map((loop) => ({ name: loop.name, source: loop.target })),
    };
  }

  private async loadTemplate(): Promise<SuggestTemplate> {
    const url = resolveUri(TEMPLATE_JOB, this.host.baseUri);
    try {
      const response = await fetch(url);
      if (!response.ok) throw new Error(`HTTP ${response.status}`);
      const job = rebaseJob(parseJob(await response.text(), TEMPLATE_JOB), url, this.host.baseUri, BUILTIN_TEXTURES);
      return templateOf(job, job.source_body.uri);
    } catch (error) {
      this.template = null;
      throw new Error(`the marker template ${TEMPLATE_JOB} could not be read (${error instanceof Error ? error.message : String(error)})`);
    }
  }

  private framesFor(job: Job): Promise<Record<JobSide, FrameJson>> {
    const key = JSON.stringify([job.source_body.uri, job.target_body.uri, job.garments.map((g) => g.uri)]);
    if (this.frames?.key !== key) {
      const body = { version: 1, source_body: job.source_body, garments: job.garments.map((g) => ({ uri: g.uri })), target_body: job.target_body };
      const value = this.ask({ ...this.request(body), suggest: 'frames' }).then((answer) => JSON.parse(answer.text) as Record<JobSide, FrameJson>);
      this.frames = { key, value };
      value.catch(() => {
        if (this.frames?.value === value) this.frames = null;
      });
    }
    return this.frames.value;
  }
}

/** The plane of a frame, or why there is none. */
function planeOf(frame: FrameJson | undefined): { plane: Plane | null; error: string } {
  if (!frame) return { plane: null, error: 'no frame' };
  if ('error' in frame) return { plane: null, error: frame.error.replace(/^job\.json: /, '') };
  return { plane: { origin: frame.origin, normal: frame.left }, error: '' };
}

function samePlan(a: SuggestPlan | null, b: SuggestPlan): boolean {
  const shape = (p: SuggestPlan) => JSON.stringify([p.markers.map((m) => m.name), p.loops.map((l) => [l.name, l.fill])]);
  return a !== null && shape(a) === shape(b);
}

function counted(n: number, what: string): string {
  return `${n} ${what}${n === 1 ? '' : 's'}`;
}
