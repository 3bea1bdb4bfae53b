// Typed errors of the solver client. The worker sends `WireError`s; `fromWire` makes them instances the
// UI can tell apart (`instanceof`), so bad input reads as the user's to fix and a crash as ours.
import type { ErrorKind, WireError } from './protocol';

export class SolverError extends Error {
  readonly kind: ErrorKind;
  readonly file: string | undefined;

  constructor(kind: ErrorKind, message: string, file?: string) {
    super(message);
    this.name = new.target.name;
    this.kind = kind;
    this.file = file;
  }
}

/** The core refused a file or a request (bad input: the message names the values at fault). */
export class MeshInputError extends SolverError {
  constructor(message: string, file?: string) {
    super('input', message, file);
  }
}

/** A file could not be fetched. */
export class FetchError extends SolverError {
  constructor(message: string, file?: string) {
    super('fetch', message, file);
  }
}

/** The wasm module could not be loaded or instantiated. */
export class SolverInitError extends SolverError {
  constructor(message: string) {
    super('init', message);
  }
}

/** A bug: the worker crashed, the core panicked, or a reply broke the protocol. */
export class SolverInternalError extends SolverError {
  constructor(message: string, file?: string) {
    super('internal', message, file);
  }
}

export function fromWire(error: WireError): SolverError {
  switch (error.kind) {
    case 'input':
      return new MeshInputError(error.message, error.file);
    case 'fetch':
      return new FetchError(error.message, error.file);
    case 'init':
      return new SolverInitError(error.message);
    case 'internal':
      return new SolverInternalError(error.message, error.file);
  }
}

/** One line for the page: what failed, and in which file. */
export function describeError(error: unknown): string {
  if (error instanceof SolverError) {
    // The core's messages usually name the file already; say it once.
    const where = error.file && !error.message.startsWith(error.file) ? `${error.file}: ` : '';
    const prefix =
      error.kind === 'input'
        ? 'Cannot load'
        : error.kind === 'fetch'
          ? 'Cannot fetch'
          : error.kind === 'init'
            ? 'The solver did not start'
            : 'Internal error (please report)';
    return `${prefix}: ${where}${error.message}`;
  }
  return error instanceof Error ? error.message : String(error);
}

/**
 * A failed transfer for the page. The job is the app's own, not a file the user loaded: an input
 * error of the job reads "Cannot transfer: <what is wrong>" (not "Cannot load: job.json: ..."); one
 * that names a mesh file keeps "Cannot load", and other failures are described as usual.
 */
export function transferFailure(error: unknown, jobName: string): Error {
  if (error instanceof SolverError && error.kind === 'input' && (error.file === undefined || error.file === jobName)) {
    const message = error.message.startsWith(`${jobName}: `) ? error.message.slice(jobName.length + 2) : error.message;
    return new Error(`Cannot transfer: ${message}`);
  }
  return new Error(describeError(error));
}

/**
 * The kind the core gave a thrown error (its `kind`, set by the core's `Error::kind_name`): `input` for
 * bad input, `internal` for anything else; none when the core named none, so the call site decides.
 */
export function coreKind(error: unknown): ErrorKind | undefined {
  const named = typeof error === 'object' && error !== null ? (error as { kind?: unknown }).kind : undefined;
  if (typeof named !== 'string') return undefined;
  return named === 'input' ? 'input' : 'internal';
}
