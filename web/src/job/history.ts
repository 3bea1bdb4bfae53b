// The job and its undo/redo history. `execute` applies a command and records it; undo applies its
// inverse. Listeners hear every change, with the command that made it (null for a load).
import { type Command, applyCommand, describeCommand, inverse } from './commands';
import type { Job } from './job';

export type HistoryListener = (job: Job, command: Command | null) => void;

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
    this.undone.length = 0;
    this.emit(command);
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
