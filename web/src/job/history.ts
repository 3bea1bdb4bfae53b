// The job and its undo/redo history. `execute` applies a command and records it; undo applies its
// inverse. Listeners hear every change, with the command that made it (null for a load).
import { type Command, applyCommand, describeCommand, inverse } from './commands';
import { type Job, serialiseJob } from './job';

export type HistoryListener = (job: Job, command: Command | null) => void;

/**
 * Undo steps kept, at most (the oldest go first). Issue 23 measured 12 marker pairs and one loop at
 * about 75 actions: 200 holds a character and a half of placement, and the autosave stays small.
 */
export const MAX_UNDO_STEPS = 200;

/** The undo and redo stacks, oldest first, as the autosave keeps them. */
export interface HistorySteps {
  done: Command[];
  undone: Command[];
}

export class JobHistory {
  private current: Job;
  private readonly done: Command[] = [];
  private readonly undone: Command[] = [];
  private readonly listeners = new Set<HistoryListener>();

  constructor(job: Job) {
    this.current = job;
  }

  get job(): Job {
    return this.current;
  }

  get canUndo(): boolean {
    return this.done.length > 0;
  }

  get canRedo(): boolean {
    return this.undone.length > 0;
  }

  /** What undo would revert, for a button's title. */
  get undoLabel(): string | null {
    const last = this.done.at(-1);
    return last ? describeCommand(last) : null;
  }

  get redoLabel(): string | null {
    const next = this.undone.at(-1);
    return next ? describeCommand(next) : null;
  }

  subscribe(listener: HistoryListener): () => void {
    this.listeners.add(listener);
    return () => this.listeners.delete(listener);
  }

  /** Applies `command` as one undo step; drops the redo stack. */
  execute(command: Command): void {
    this.current = applyCommand(this.current, command);
    this.done.push(command);
    if (this.done.length > MAX_UNDO_STEPS) this.done.splice(0, this.done.length - MAX_UNDO_STEPS);
    this.undone.length = 0;
    this.emit(command);
  }

  /** The stacks as they are (copies), for the autosave. */
  steps(): HistorySteps {
    return { done: [...this.done], undone: [...this.undone] };
  }

  /**
   * Takes `steps` (saved with the current job) as the history: only when they are that job's, that is
   * when undoing every step and redoing them all gives the job back, and redoing the undone ones
   * applies. Returns whether they were taken; on false the history is as it was.
   */
  adoptSteps(steps: HistorySteps): boolean {
    const done = steps.done.slice(-MAX_UNDO_STEPS);
    const undone = steps.undone.slice(-MAX_UNDO_STEPS);
    try {
      let job = this.current;
      for (const command of [...done].reverse()) job = applyCommand(job, inverse(command));
      for (const command of done) job = applyCommand(job, command);
      if (serialiseJob(job) !== serialiseJob(this.current)) return false;
      for (const command of [...undone].reverse()) job = applyCommand(job, command);
    } catch {
      return false;
    }
    this.done.splice(0, this.done.length, ...done);
    this.undone.splice(0, this.undone.length, ...undone);
    this.emit(null);
    return true;
  }

  undo(): boolean {
    const command = this.done.pop();
    if (!command) return false;
    const reverse = inverse(command);
    this.current = applyCommand(this.current, reverse);
    this.undone.push(command);
    this.emit(reverse);
    return true;
  }

  redo(): boolean {
    const command = this.undone.pop();
    if (!command) return false;
    this.current = applyCommand(this.current, command);
    this.done.push(command);
    this.emit(command);
    return true;
  }

  /** Starts over from `job` with an empty history (opening a preset, a link, a saved session). */
  reset(job: Job): void {
    this.current = job;
    this.done.length = 0;
    this.undone.length = 0;
    this.emit(null);
  }

  private emit(command: Command | null): void {
    for (const listener of this.listeners) listener(this.current, command);
  }
}
