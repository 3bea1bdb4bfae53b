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

/** The stage a progress line starts (key and label), 'done', or null for a line that is not one. */
export function stageOfLine(line: string): { key: string; label: string } | 'done' | null {
  if (line === 'done') return 'done';
  const garment = /^garment (\d+) of \d+ \((.*)\): ([a-z][a-z ]*[a-z])/.exec(line);
  if (garment) return { key: `garment ${garment[1]} ${garment[3]}`, label: `${garment[2]}: ${garment[3]}` };
  const head = /^([a-z][a-z_ ]*?):/.exec(line);
  return head ? { key: head[1] as string, label: (head[1] as string).replace(/_/g, ' ') } : null;
}

/**
 * The stages after the line `line` arrived at `atMs` (a new array). A stage the plan does not have
 * (a newer solver's) is inserted after the last one started; lines that name no stage change nothing.
 */
export function advanceStages(stages: StageProgress[], line: string, atMs: number): StageProgress[] {
  const stage = stageOfLine(line);
  if (stage === null) return stages;
  let list = stages;
  let at: number;
  if (stage === 'done') at = list.length;
  else {
    at = list.findIndex((entry) => entry.key === stage.key);
    if (at < 0) {
      const lastStarted = list.reduce((last, entry, k) => (entry.state !== 'pending' ? k : last), -1);
      at = lastStarted + 1;
      list = [...list.slice(0, at), { key: stage.key, label: stage.label, state: 'pending', startedMs: null, durationMs: null }, ...list.slice(at)];
    }
  }
  return list.map((entry, k) => {
    if (k < at) {
      if (entry.state === 'done') return entry;
      const startedMs = entry.startedMs ?? atMs;
      return { ...entry, state: 'done', startedMs, durationMs: atMs - startedMs };
    }
    if (k === at) return entry.state === 'pending' ? { ...entry, state: 'running', startedMs: atMs } : entry;
    return entry;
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

/**
 * The progress strip's line and share while a transfer runs: the stage under way, how many of the
 * planned stages are done ("correspondence (3 of 5)"), and that share of stages as the bar's value.
 */
export function progressSummary(stages: StageProgress[]): { text: string; share: number } {
  const done = stages.filter((stage) => stage.state === 'done').length;
  const running = stages.find((stage) => stage.state === 'running');
  const total = Math.max(1, stages.length);
  const at = running ? `${running.label} (${stages.indexOf(running) + 1} of ${stages.length})` : done === stages.length && done > 0 ? 'showing the result' : 'starting';
  return { text: `Transferring: ${at}`, share: done / total };
}
