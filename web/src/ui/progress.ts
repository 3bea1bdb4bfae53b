// The transfer's progress: one bar per stage, from the solver's progress lines ("scale: ...",
// "garment 1 of 2 (shirt): fitting", "done"). A stage is running from its line until the next one;
// its bar then fills and shows how long it took. The solver gives no progress within a stage, so a
// running bar is an animated stripe, not a made-up share.

export interface StageProgress {
  key: string;
  label: string;
  state: 'pending' | 'running' | 'done';
  startedMs: number | null;
  durationMs: number | null;
}

/** The stages a job with `garmentNames` goes through, in order, all pending. */
export function plannedStages(garmentNames: string[]): StageProgress[] {
  const stage = (key: string, label: string): StageProgress => ({ key, label, state: 'pending', startedMs: null, durationMs: null });
  return [
    stage('load', 'load'),
    stage('scale', 'scale'),
    stage('correspondence', 'correspondence'),
    ...garmentNames.flatMap((name, k) => [
      stage(`garment ${k + 1} shape transfer`, `${name}: shape transfer`),
      stage(`garment ${k + 1} fitting`, `${name}: fitting`),
    ]),
  ];
}

/** The stage key of a progress line, or 'done', or null for a line this page does not know. */
export function stageOfLine(line: string): string | null {
  if (line === 'done') return 'done';
  const garment = /^garment (\d+) of \d+ \(.*\): (shape transfer|fitting)/.exec(line);
  if (garment) return `garment ${garment[1]} ${garment[2]}`;
  const head = /^(load|scale|correspondence)\b/.exec(line);
  return head ? (head[1] as string) : null;
}

/** The stages after the line `line` arrived at `atMs` (a new array; unknown lines change nothing). */
export function advanceStages(stages: StageProgress[], line: string, atMs: number): StageProgress[] {
  const key = stageOfLine(line);
  if (key === null) return stages;
  const at = key === 'done' ? stages.length : stages.findIndex((stage) => stage.key === key);
  if (at < 0) return stages;
  return stages.map((stage, k) => {
    if (k < at) {
      if (stage.state === 'done') return stage;
      const startedMs = stage.startedMs ?? atMs;
      return { ...stage, state: 'done', startedMs, durationMs: atMs - startedMs };
    }
    if (k === at) return stage.state === 'pending' ? { ...stage, state: 'running', startedMs: atMs } : stage;
    return stage;
  });
}

export function renderStages(container: HTMLElement, stages: StageProgress[]): void {
  container.replaceChildren(
    ...stages.map((stage) => {
      const row = document.createElement('div');
      row.className = 'stage';
      row.dataset.stage = stage.key;
      row.dataset.state = stage.state;
      const label = document.createElement('span');
      label.className = 'stage-label';
      label.textContent = stage.label;
      const bar = document.createElement('progress');
      bar.max = 1;
      if (stage.state === 'done') bar.value = 1;
      else if (stage.state === 'pending') bar.value = 0;
      else bar.removeAttribute('value'); // indeterminate while running
      bar.setAttribute('aria-label', `${stage.label} progress`);
      const time = document.createElement('span');
      time.className = 'stage-time';
      time.textContent = stage.durationMs === null ? '' : `${Math.round(stage.durationMs)} ms`;
      row.append(label, bar, time);
      return row;
    }),
  );
}
