// The UVs solved again while the user brushes texture weights (issue 19: was part of app.ts): during
// a stroke, live re-solves one at a time with the latest dabs waiting, while they stay quick; when
// the stroke ends, a final solve that the download and the report follow. What a solve is applied
// to, and what a failure falls back to, is the host's.
import type { WeightDab } from '../job/job';
import type { TextureSolve } from '../solver/result-edits';

/** Live re-solves stop once one takes longer than this (ms). Live re-solves during a stroke took
 * 30-40 ms each here (the first after a transfer ~140 ms; a stroke's final solve, to convergence,
 * 0.5-0.7 s). */
const LIVE_BUDGET_MS = 300;

export interface TextureResolveHost {
  /** Whether the texture editor can solve (it lives with the last transfer's worker). */
  available(): boolean;
  /** Solves the UVs with `dabs` in the texture editor. */
  solve(dabs: WeightDab[]): Promise<TextureSolve>;
  /** Shows `solved` (final: the stroke is committed); false when there is no result to put it on. */
  apply(solved: TextureSolve, final: boolean, ms: number): boolean;
  /** A final solve failed (or the editor is gone): the host makes the result another way. */
  failedFinal(error: unknown): void;
  /** Whether a stroke is still going (a queued live solve runs only then). */
  stroking(): boolean;
}

export class TextureResolves {
  private busy = false;
  private queued: WeightDab[] | null = null;
  /** The last live solve's time; Infinity once a solve failed (no more live solves for this result). */
  private liveMs = 0;
  private liveSolves = 0;
  private seq = 0;
  private applied = 0;

  constructor(private readonly host: TextureResolveHost) {}

  /** A new result: live solves start again (its first solves are slower). */
  reset(): void {
    this.liveSolves = 0;
  }

  /** Solves with `dabs` and shows them; `final`: the stroke is committed. */
  async solve(dabs: WeightDab[], final: boolean): Promise<void> {
    const seq = ++this.seq;
    const started = performance.now();
    let solved: TextureSolve;
    try {
      solved = await this.host.solve(dabs);
    } catch (error) {
      // The editor is gone, or its solve failed (it can, after many warm re-solves: see
      // docs/texture/README.md): no more live solves for this result, and the stroke's
      // result comes from the host's fallback.
      this.liveMs = Infinity;
      if (final) this.host.failedFinal(error);
      return;
    }
    const ms = performance.now() - started;
    if (!final) {
      this.liveMs = ms;
      this.liveSolves++;
    }
    if (seq < this.applied) return; // a later solve is already shown
    if (this.host.apply(solved, final, ms)) this.applied = seq;
  }

  /** During a stroke: re-solves live while solves are quick, one in flight, the latest dabs waiting. */
  live(dabs: WeightDab[]): void {
    const quick = this.liveSolves < 2 || this.liveMs <= LIVE_BUDGET_MS;
    if (!this.host.available() || !quick) return;
    if (this.busy) {
      this.queued = dabs;
      return;
    }
    this.busy = true;
    void this.solve(dabs, false).finally(() => {
      this.busy = false;
      const next = this.queued;
      this.queued = null;
      if (next && this.host.stroking()) this.live(next);
    });
  }
}
