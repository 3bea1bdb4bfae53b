// Work whose failure the user need not act on (freeing a mesh the solver no longer needs, storing a
// dropped file for the autosave), run without waiting: a failure is said in the console with what
// failed, never swallowed (issue 19).

/** Lets `promise` run; if it fails, warns with `what` and the reason. */
export function inBackground(promise: Promise<unknown>, what: string): void {
  promise.catch((error: unknown) => console.warn(`garment-transfer: ${what} failed:`, error instanceof Error ? error.message : error));
}
