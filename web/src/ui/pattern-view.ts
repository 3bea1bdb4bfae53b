// The Pattern view (issue 22): the result on screen cut into sewing-pattern panels by the solver
// (`pattern.rs`, in the session worker), shown as its SVG sheet beside the result, with the units
// (metres per model unit: the job's `options.units`, else asked), the seam allowance, the cut depth
// and the downloads (the SVG sheet, the PDF tiled on A4 or letter). The pattern follows the same rule
// as Result ↓: it is of the result on screen, and goes (view closed, downloads disabled, the worker's
// copy freed) when that result leaves the view.
//
// The worker gets the result's glb as a mesh of its own (the whole file: every garment of a layered
// result, as `garment-transfer pattern OUT.glb` reads it), loaded again when the glb changes (a brush
// re-solve rewrites its UVs, along which the panels are cut). The units are kept in the view, not
// written into the job: a job edit (`job.replace`) would take the result off the view.
import { stemOf } from '../app';
import type { Job } from '../job/job';
import type { Paper, Pattern, PatternFigures, PatternSettings, SeamRequest } from '../solver/protocol';

/** The unit presets offered beside the number: metres per model unit. */
export const UNIT_PRESETS = [
  { label: 'cm', metres: 0.01 },
  { label: 'm', metres: 1 },
  { label: 'inch', metres: 0.0254 },
] as const;

/** What the user typed in the view's fields. */
export interface PatternInput {
  units: string;
  allowanceCm: string;
  cutDepth: string;
}

export const MAX_CUT_DEPTH = 3;
const MAX_ALLOWANCE_CM = 10;

/** The job's `options.units` when it is a usable number (> 0), else null. */
export function jobUnits(job: Job): number | null {
  const units = job.options.units;
  return typeof units === 'number' && Number.isFinite(units) && units > 0 ? units : null;
}

/** The settings the fields give, or what is wrong with them (in the user's words). */
export function readPatternSettings(input: PatternInput): { settings: PatternSettings } | { problem: string } {
  const units = input.units.trim();
  if (units === '') return { problem: 'How many metres is one model unit? The job does not say (options.units): pick cm, m or inch, or type the number.' };
  const metresPerUnit = Number(units);
  if (!Number.isFinite(metresPerUnit)) return { problem: `Units: '${units}' is not a number; give metres per model unit (0.01 for a model in centimetres).` };
  if (metresPerUnit <= 0) return { problem: `Units: ${units} metres per model unit is not a size; give a number > 0 (0.01 for a model in centimetres).` };
  const allowance = Number(input.allowanceCm.trim());
  if (input.allowanceCm.trim() === '' || !Number.isFinite(allowance) || allowance < 0 || allowance > MAX_ALLOWANCE_CM) {
    return { problem: `Seam allowance: '${input.allowanceCm.trim()}' is not a width from 0 to ${MAX_ALLOWANCE_CM} cm.` };
  }
  const cutDepth = Number(input.cutDepth);
  if (!Number.isInteger(cutDepth) || cutDepth < 0 || cutDepth > MAX_CUT_DEPTH) return { problem: `Cut depth: '${input.cutDepth}' is not a whole number from 0 to ${MAX_CUT_DEPTH}.` };
  return { settings: { metresPerUnit, seamAllowanceM: allowance / 100, cutDepth } };
}

/** What the pattern is called (its panels are named after it, "shirt panel 1"): the garments' names. */
export function patternName(job: Job): string {
  return job.garments.map((garment) => stemOf(garment.uri)).join('-') || 'garment';
}

/** One line of what the sheet holds: panels, seams, its size, and how far the flattening stretched. */
export function patternSummary(figures: PatternFigures): string {
  const [width, height] = figures.sheet_m;
  const panels = figures.panels.length;
  const seams = figures.seams.length;
  const range = (values: number[]) => `${Math.min(...values).toFixed(3)}-${Math.max(...values).toFixed(3)}`;
  const distortion = panels > 0 ? `; per panel: area |log| ${range(figures.panels.map((p) => p.area_log_mean))}, edge error p95 ${range(figures.panels.map((p) => p.edge_error_p95))}` : '';
  return `${panels} panel${panels === 1 ? '' : 's'}, ${seams} seam${seams === 1 ? '' : 's'}, sheet ${(100 * width).toFixed(1)} x ${(100 * height).toFixed(1)} cm${distortion}`;
}

/** The result glb the view is of (the one Result ↓ downloads), or null when none is on screen. */
export interface PatternHost {
  readonly job: Job;
  readonly resultOnScreen: { glb: Uint8Array } | null;
  subscribe(listener: () => void): () => void;
  /** The user's seams with the worker's ids of the source garments they are on (none: undefined). */
  seamRequest(): SeamRequest | undefined;
}

/** The part of the solver client the view uses (its worker runs the pattern). */
export interface PatternSolver {
  loadMesh(name: string, bytes: Uint8Array): Promise<{ id: number }>;
  freeMesh(id: number): Promise<void>;
  pattern(id: number, settings: PatternSettings): Promise<Pattern>;
  patternPdf(id: number, settings: PatternSettings, paper: Paper): Promise<Uint8Array>;
}

/** The view's parts, found by `data-pattern` inside `root`. */
function part<T extends HTMLElement>(root: HTMLElement, name: string): T {
  const found = root.querySelector<T>(`[data-pattern="${name}"]`);
  if (!found) throw new Error(`the pattern view has no [data-pattern="${name}"]`);
  return found;
}

/**
 * Wires the Pattern button (`open`) and the view (`root`, hidden until opened) to `host`'s result.
 * Settings are applied as they change (a new sheet once the worker has it, the last one waiting);
 * a bad field says what is wrong and keeps the sheet shown and what was typed.
 */
export function mountPatternView(open: HTMLButtonElement, root: HTMLElement, host: PatternHost, solver: PatternSolver): void {
  const units = part<HTMLInputElement>(root, 'units');
  const unitsNote = part<HTMLElement>(root, 'units-note');
  const allowance = part<HTMLInputElement>(root, 'allowance');
  const depth = part<HTMLSelectElement>(root, 'depth');
  const paper = part<HTMLSelectElement>(root, 'paper');
  const message = part<HTMLElement>(root, 'message');
  const summary = part<HTMLElement>(root, 'summary');
  const sheet = part<HTMLElement>(root, 'sheet');
  const svgLink = part<HTMLAnchorElement>(root, 'svg');
  const pdfButton = part<HTMLButtonElement>(root, 'pdf');
  for (let k = 0; k <= MAX_CUT_DEPTH; k++) depth.add(new Option(k === 0 ? 'to the bounds (darts)' : `${k} (halved, no darts)`, String(k)));
  const presetButtons = UNIT_PRESETS.map((preset) => {
    const button = Object.assign(document.createElement('button'), { type: 'button', textContent: preset.label, title: `one model unit is ${preset.metres} m` });
    button.addEventListener('click', () => {
      units.value = String(preset.metres);
      onSettings();
    });
    return button;
  });
  part<HTMLElement>(root, 'unit-presets').append(...presetButtons);
  const zoom = part<HTMLSelectElement>(root, 'zoom');
  // fit: the whole sheet in the view; 2x-16x: that many times the view's width, scrolled (the names
  // and seam letters are 5-7 mm high: legible from about 16x on the cow's 3.3 m sheet, 8x on the fox's 1.2 m)
  const applyZoom = () => {
    sheet.dataset.zoom = zoom.value;
    const svg = sheet.querySelector('svg');
    if (svg) svg.style.width = zoom.value === '0' ? '' : `${100 * Number(zoom.value)}%`;
  };
  zoom.addEventListener('change', applyZoom);

  /** The result the view is of, its copy in the worker, and the sheet drawn for it. */
  let glb: Uint8Array | null = null;
  let name = 'garment';
  let meshId: Promise<number> | null = null;
  let drawn: { settings: PatternSettings; pattern: Pattern } | null = null;
  let svgUrl = '';
  /** The target body the typed units were given for: another character's result asks again. */
  let unitsFor: string | null = null;
  let busy = false;
  let queued = false;

  const setMessage = (text: string, kind: 'problem' | 'note' = 'problem') => {
    message.textContent = text;
    message.dataset.kind = kind;
    message.hidden = text === '';
  };

  const showSheet = (next: typeof drawn) => {
    drawn = next;
    if (svgUrl) URL.revokeObjectURL(svgUrl);
    svgUrl = next ? URL.createObjectURL(new Blob([next.pattern.svg], { type: 'image/svg+xml' })) : '';
    if (svgUrl) svgLink.href = svgUrl;
    else svgLink.removeAttribute('href');
    svgLink.setAttribute('aria-disabled', String(!next));
    pdfButton.disabled = !next;
    summary.textContent = next ? patternSummary(next.pattern.figures) : '';
    if (!next) {
      sheet.replaceChildren();
      return;
    }
    // the solver's own SVG (its texts escaped), parsed as SVG and put in the page as it is
    const parsed = new DOMParser().parseFromString(next.pattern.svg, 'image/svg+xml').documentElement;
    sheet.replaceChildren(document.importNode(parsed, true));
    applyZoom();
  };

  const dropResult = () => {
    const id = meshId;
    glb = null;
    meshId = null;
    if (id) void id.then((n) => solver.freeMesh(n)).catch(() => {});
    showSheet(null);
  };

  /** The worker's copy of the result, loaded once per glb. */
  const resultMesh = (): Promise<number> | null => {
    if (!glb) return null;
    meshId ??= solver.loadMesh(`${name}.glb`, glb.slice()).then((loaded) => loaded.id);
    return meshId;
  };

  /** The seams the last pattern was asked with (JSON), so that only a change of them asks again. */
  let triedSeams = 'null';
  const same = (a: PatternSettings, b: PatternSettings) =>
    a.metresPerUnit === b.metresPerUnit && a.seamAllowanceM === b.seamAllowanceM && a.cutDepth === b.cutDepth && JSON.stringify(a.seams?.seams) === JSON.stringify(b.seams?.seams);

  /** Draws the sheet for the fields as they are; one pattern in flight, the latest fields waiting. */
  const onSettings = () => {
    for (const [k, button] of presetButtons.entries()) button.setAttribute('aria-pressed', String(units.value.trim() !== '' && Number(units.value) === UNIT_PRESETS[k]?.metres));
    if (root.hidden || !glb) return;
    const read = readPatternSettings({ units: units.value, allowanceCm: allowance.value, cutDepth: depth.value });
    if ('problem' in read) {
      const kept = drawn ? ` The sheet shown is still at ${drawn.settings.metresPerUnit} m per unit.` : '';
      setMessage(read.problem + kept, units.value.trim() === '' && !drawn ? 'note' : 'problem');
      return;
    }
    unitsFor = host.job.target_body.uri;
    // the user's seams (Seams tool) are cut too: a seam marked or deleted makes the pattern again
    const seams = host.seamRequest();
    triedSeams = JSON.stringify(seams?.seams ?? null);
    const settings: PatternSettings = seams ? { ...read.settings, seams } : read.settings;
    if (drawn && same(drawn.settings, settings)) {
      setMessage('');
      return;
    }
    if (busy) {
      queued = true;
      return;
    }
    busy = true;
    const forGlb = glb;
    setMessage('Cutting the pattern…', 'note');
    root.dataset.pattern = 'working';
    const id = resultMesh();
    void (id ?? Promise.reject(new Error('no result')))
      .then((n) => solver.pattern(n, settings))
      .then(
        (pattern) => {
          if (glb !== forGlb) return;
          showSheet({ settings, pattern });
          setMessage('');
          root.dataset.pattern = 'shown';
        },
        (error: unknown) => {
          if (glb !== forGlb) return;
          setMessage(`The pattern could not be made: ${error instanceof Error ? error.message : String(error)}`);
          root.dataset.pattern = 'failed';
        },
      )
      .finally(() => {
        busy = false;
        if (queued) {
          queued = false;
          onSettings();
        }
      });
  };

  /** The result changed (a new one, a re-solved one, or none): the view follows it. */
  const reflect = () => {
    const result = host.resultOnScreen;
    open.disabled = result === null;
    if (result?.glb === glb) {
      // the same result: a seam marked or deleted cuts it again
      if (result && !root.hidden && JSON.stringify(host.seamRequest()?.seams ?? null) !== triedSeams) onSettings();
      return;
    }
    dropResult();
    if (!result) {
      root.hidden = true;
      open.setAttribute('aria-pressed', 'false');
      delete root.dataset.pattern;
      return;
    }
    glb = result.glb;
    name = patternName(host.job);
    svgLink.download = `pattern-${name}.svg`;
    const fromJob = jobUnits(host.job);
    if (fromJob !== null) {
      units.value = String(fromJob);
      unitsNote.textContent = "from the job's options.units";
    } else {
      if (unitsFor !== host.job.target_body.uri) units.value = '';
      unitsNote.textContent = 'the job does not say (options.units)';
    }
    onSettings();
  };

  open.addEventListener('click', () => {
    root.hidden = !root.hidden;
    open.setAttribute('aria-pressed', String(!root.hidden));
    if (!root.hidden) {
      onSettings();
      if (units.value.trim() === '') units.focus();
    }
  });
  const close = () => {
    root.hidden = true;
    open.setAttribute('aria-pressed', 'false');
  };
  part<HTMLButtonElement>(root, 'close').addEventListener('click', close);
  // Esc inside the view closes it (the page's own Esc shortcut is not given keys typed in a field)
  root.addEventListener('keydown', (event) => {
    if (event.key === 'Escape') close();
  });
  for (const field of [units, allowance, depth]) field.addEventListener('change', onSettings);

  pdfButton.addEventListener('click', () => {
    const shown = drawn;
    const id = resultMesh();
    if (!shown || !id) return;
    const chosen = paper.value as Paper;
    pdfButton.disabled = true;
    setMessage(`Tiling the sheet on ${chosen === 'a4' ? 'A4' : 'letter'} pages…`, 'note');
    void id
      .then((n) => solver.patternPdf(n, shown.settings, chosen))
      .then(
        (bytes) => {
          if (drawn !== shown) return;
          const url = URL.createObjectURL(new Blob([bytes as BlobPart], { type: 'application/pdf' }));
          const link = Object.assign(document.createElement('a'), { href: url, download: `pattern-${name}-${chosen}.pdf` });
          link.click();
          setTimeout(() => URL.revokeObjectURL(url), 60_000);
          setMessage('');
        },
        (error: unknown) => setMessage(`The PDF could not be made: ${error instanceof Error ? error.message : String(error)}`),
      )
      .finally(() => (pdfButton.disabled = drawn === null));
  });

  host.subscribe(reflect);
  reflect();
}
