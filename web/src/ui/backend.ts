// The solver backend setting (issue 7): auto / CPU / GPU, kept in the job's `options.backend` (SPEC
// section 2), so it travels with the job file, the share link and the autosave, and the command line
// honours it. The report's `solver` section says which backend ran and why.
//
// In this page the solver runs every stage synchronously in wasm (in a Worker), and WebGPU can only
// be waited on asynchronously, so the browser's solver has no GPU path: whatever is chosen, the CPU
// runs, and the setting says so before the run (naming the browser's WebGPU adapter, when it has
// one) and the report after. GPU stays selectable: a job saved with it runs its solves on the GPU
// in a native build with the `gpu` feature (`cargo run --features gpu --example run_job`).
import type { Job } from '../job/job';
import type { ReportSection } from './report';

export const BACKENDS = ['auto', 'cpu', 'gpu'] as const;
export type BackendChoice = (typeof BACKENDS)[number];

const LABELS: Record<BackendChoice, string> = { auto: 'auto', cpu: 'CPU', gpu: 'GPU' };

/** The job's backend choice (`auto` when the job names none, or names one this page does not know). */
export function backendOf(job: Job): BackendChoice {
  const value = job.options.backend;
  return (BACKENDS as readonly unknown[]).includes(value) ? (value as BackendChoice) : 'auto';
}

/** `job` with `choice` as its backend; `auto`, the default, leaves the option out of the file. */
export function withBackend(job: Job, choice: BackendChoice): Job {
  const { backend: _previous, ...rest } = job.options;
  return { ...job, options: choice === 'auto' ? rest : { ...rest, backend: choice } };
}

/** What this browser offers: its WebGPU adapter's name, or why there is none. */
export type WebGpuProbe = { adapter: string } | { adapter: null; reason: string };

/** The part of `navigator.gpu` the probe uses. */
interface GpuLike {
  requestAdapter(): Promise<{ info?: { vendor?: string; architecture?: string; description?: string; device?: string } } | null>;
}

/** Asks the browser for a WebGPU adapter (never throws). */
export async function probeWebGpu(gpu: GpuLike | undefined = (globalThis.navigator as { gpu?: GpuLike } | undefined)?.gpu): Promise<WebGpuProbe> {
  if (!gpu) return { adapter: null, reason: 'this browser has no WebGPU' };
  try {
    const adapter = await gpu.requestAdapter();
    if (!adapter) return { adapter: null, reason: 'WebGPU found no adapter' };
    const info = adapter.info ?? {};
    const name = [info.description, info.vendor, info.architecture, info.device].filter((part) => part).join(' ');
    return { adapter: name || 'an unnamed adapter' };
  } catch (error) {
    return { adapter: null, reason: `WebGPU failed: ${error instanceof Error ? error.message : String(error)}` };
  }
}

const NO_GPU_PATH = "this page's solver runs every stage synchronously in wasm, where WebGPU cannot be waited on";

/** The line under the setting: what will run, and why. */
export function backendNote(choice: BackendChoice, probe: WebGpuProbe | null): string {
  const browser = probe === null ? '' : probe.adapter !== null ? ` (WebGPU adapter here: ${probe.adapter})` : ` (${probe.reason})`;
  if (choice === 'cpu') return 'The CPU runs every solve.';
  if (choice === 'auto') return `The CPU runs here: ${NO_GPU_PATH}${browser}. Natively, auto takes a hardware GPU for large systems.`;
  return `GPU unavailable in the browser: ${NO_GPU_PATH}${browser}. The CPU runs instead and the report says so; a native build of the solver with the gpu feature runs this job's solves on the GPU.`;
}

function text(value: unknown): string | null {
  return typeof value === 'string' && value !== '' ? value : null;
}

/** The report's solver section: the backend that ran, what was asked, why, and the adapter. */
export function solverSection(report: Record<string, unknown>): ReportSection | null {
  const solver = report.solver;
  if (typeof solver !== 'object' || solver === null) return null;
  const fields = solver as Record<string, unknown>;
  const rows: [string, string][] = [];
  for (const [key, label] of [['backend', 'backend'], ['requested', 'asked for'], ['why', 'why'], ['adapter', 'adapter']] as const) {
    const value = text(fields[key]);
    if (value !== null) rows.push([label, value]);
  }
  const solves = Array.isArray(fields.solves) ? fields.solves.length : 0;
  if (solves > 0) rows.push(['routed solves', String(solves)]);
  return rows.length > 0 ? { title: 'Solver', rows } : null;
}

/** What the setting needs of the app. */
export interface BackendHost {
  readonly job: Job;
  execute(command: { type: 'job.replace'; from: Job; to: Job }): void;
}

/**
 * Fills `select` with the choices, writes a change into the job (one undo step), and keeps `note`
 * saying what will run. Returns `reflect`, to call when the job changed (undo, a new job).
 */
export function mountBackendSetting(select: HTMLSelectElement, note: HTMLElement, host: BackendHost, probe: () => Promise<WebGpuProbe> = probeWebGpu): () => void {
  for (const choice of BACKENDS) select.add(new Option(choice === 'gpu' ? 'GPU (not in the browser)' : LABELS[choice], choice));
  let probed: WebGpuProbe | null = null;
  let probing = false;
  const reflect = () => {
    const choice = backendOf(host.job);
    if (select.value !== choice) select.value = choice;
    select.dataset.backend = choice;
    note.textContent = backendNote(choice, probed);
    if (choice === 'gpu') ask();
  };
  // the adapter is asked for only once someone looks at the setting (asking starts WebGPU)
  const ask = () => {
    if (probed !== null || probing) return;
    probing = true;
    void probe().then((result) => {
      probed = result;
      note.dataset.webgpu = result.adapter ? 'adapter' : 'none';
      reflect();
    });
  };
  select.addEventListener('focus', ask);
  select.addEventListener('change', () => {
    const choice = select.value as BackendChoice;
    if (choice === backendOf(host.job)) return;
    host.execute({ type: 'job.replace', from: host.job, to: withBackend(host.job, choice) });
  });
  reflect();
  return reflect;
}
