// The job panel beside the viewports: the file slots, the marker list and the loop table. Each is
// rebuilt from the app's state when what it shows changed (a few dozen rows at most): the app emits
// on every progress line of a transfer, and rebuilding the lists each time cost the main thread
// ~40 ms of DOM work and garbage per transfer, in the tasks the long-task test measures.
import type { App } from '../app';
import { stemOf } from '../app';
import { checkLine } from '../job/suggestions';
import { loopColor, markerColor, markerKey } from '../viewport/annotations';
import { renderReport } from './report';
import { renderStages } from './progress';

const decimal = new Intl.NumberFormat('en-US', { maximumSignificantDigits: 4 });

export interface PanelDom {
  slots: HTMLElement;
  markerList: HTMLElement;
  markerCount: HTMLElement;
  loopBody: HTMLElement;
  /** Issue 17: the Suggest button, its note, and the list of low-confidence suggestions to check. */
  suggest: HTMLButtonElement;
  suggestNote: HTMLElement;
  suggestCheck: HTMLElement;
  stages: HTMLElement;
  report: HTMLElement;
}

const shownKeys = new WeakMap<HTMLElement, unknown>();

/** True when `container` already shows `key` (a string, or an object compared by identity). */
function unchanged(container: HTMLElement, key: unknown): boolean {
  if (shownKeys.get(container) === key) return true;
  shownKeys.set(container, key);
  return false;
}

export function renderSlots(dom: PanelDom, app: App): void {
  const job = app.job;
  if (unchanged(dom.slots, JSON.stringify([job.source_body, job.garments, job.target_body, app.files.names()]))) return;
  const rows: [string, string, string[]][] = [
    ['source body', 'source_body', [job.source_body.uri]],
    ['garments', 'garments', job.garments.map((garment) => garment.uri)],
    ['target body', 'target_body', [job.target_body.uri]],
  ];
  dom.slots.replaceChildren(
    ...rows.flatMap(([label, slot, uris]) => {
      const term = document.createElement('dt');
      term.textContent = label;
      const detail = document.createElement('dd');
      detail.dataset.slot = slot;
      detail.textContent = uris.map((uri) => stemOf(uri) + (app.files.has(uri) ? ' (dropped)' : '')).join(', ');
      detail.title = uris.join('\n');
      return [term, detail];
    }),
  );
}

export function renderMarkers(dom: PanelDom, app: App): void {
  const job = app.job;
  const selected = app.tool === 'marker' ? app.markerTool.selected : null;
  const marks = job.markers.map((marker) => app.suggestions.marks.ofMarker(marker));
  const busy = app.suggestions.running || app.transferring;
  if (unchanged(dom.markerList, JSON.stringify([job.markers, app.highlight.marker, selected, marks, busy]))) return;
  dom.markerCount.textContent = `${job.markers.length}`;
  dom.markerList.replaceChildren(
    ...job.markers.map((marker, index) => {
      const row = document.createElement('li');
      row.dataset.marker = String(index);
      if (app.highlight.marker === index || selected === index) row.classList.add('hot');
      const swatch = document.createElement('span');
      swatch.className = 'swatch';
      swatch.style.background = markerColor(markerKey(marker));
      swatch.textContent = String(index + 1);
      const name = document.createElement('input');
      name.className = 'name';
      name.value = marker.name ?? '';
      name.placeholder = `marker ${index + 1}`;
      name.setAttribute('aria-label', `name of marker ${index + 1}`);
      name.addEventListener('change', () => {
        const to = name.value.trim() || undefined;
        if (to !== marker.name) app.execute({ type: 'marker.rename', index, from: marker.name, to });
      });
      const remove = document.createElement('button');
      remove.type = 'button';
      remove.className = 'remove';
      remove.textContent = '×';
      remove.title = `Delete marker ${index + 1}`;
      remove.addEventListener('click', () => app.execute({ type: 'marker.delete', index, marker }));
      row.addEventListener('pointerenter', () => app.setHighlight({ marker: index }));
      row.addEventListener('pointerleave', () => app.setHighlight({ marker: null }));
      const mark = marks[index];
      const parts: HTMLElement[] = [swatch, name];
      if (mark) {
        // a suggestion not moved since: its confidence (issue 17)
        const confidence = document.createElement('span');
        confidence.className = `confidence${mark.low ? ' low' : ''}`;
        confidence.textContent = mark.confidence.toFixed(2);
        confidence.title = mark.low ? `suggested with low confidence (${mark.confidence.toFixed(2)}): check it on the target, drag it where it belongs` : `suggested, confidence ${mark.confidence.toFixed(2)}`;
        parts.push(confidence);
      }
      const mirror = document.createElement('button');
      mirror.type = 'button';
      mirror.className = 'mirror';
      mirror.textContent = '⇋';
      mirror.disabled = busy;
      mirror.title = `Mirror ${marker.name ?? `marker ${index + 1}`} to the other side across the symmetry plane (one undo step)`;
      mirror.addEventListener('click', () => void app.suggestions.mirror(index));
      row.append(...parts, mirror, remove);
      return row;
    }),
  );
}

export function renderLoops(dom: PanelDom, app: App): void {
  const job = app.job;
  const lengthText = (index: number, side: 'source' | 'target') => {
    const measured = app.loopMeasurement(index, side);
    if (measured.error) return { text: 'error', title: measured.error };
    if (measured.pending) return { text: '…', title: 'measuring' };
    if (measured.length === null) return { text: '–', title: `draw at least 2 points on the ${side}` };
    return { text: decimal.format(measured.length), title: '' };
  };
  const measurements = job.loops.map((_, index) => [app.loopMeasurement(index, 'source'), app.loopMeasurement(index, 'target')]);
  const active = app.tool === 'loop' ? app.loopTool.active : null;
  const loopMarks = job.loops.map((loop) => app.suggestions.marks.ofLoop(loop));
  const busy = app.suggestions.running || app.transferring;
  if (unchanged(dom.loopBody, JSON.stringify([job.loops, measurements, active, loopMarks, busy]))) return;
  dom.loopBody.replaceChildren(
    ...job.loops.map((loop, index) => {
      const row = document.createElement('tr');
      row.dataset.loop = String(index);
      if (app.tool === 'loop' && app.loopTool.active === index) row.classList.add('active');
      const nameCell = document.createElement('td');
      const swatch = document.createElement('span');
      swatch.className = 'swatch small';
      swatch.style.background = loopColor(index);
      const name = document.createElement('input');
      name.value = loop.name;
      name.size = 7;
      name.setAttribute('aria-label', `name of loop ${index + 1}`);
      name.addEventListener('change', () => {
        const to = name.value.trim();
        if (to && to !== loop.name) app.execute({ type: 'loop.rename', index, from: loop.name, to });
      });
      nameCell.append(swatch, name);
      const mark = app.suggestions.marks.ofLoop(loop);
      if (mark) {
        name.size = 4; // room for the confidence: the table fits the panel
        const confidence = document.createElement('span');
        confidence.className = `confidence${mark.low ? ' low' : ''}`;
        confidence.textContent = ` ${mark.confidence.toFixed(2)}`;
        confidence.title = `target suggested, confidence ${mark.confidence.toFixed(2)}${mark.low ? ': check it' : ''}`;
        nameCell.append(confidence);
      }
      const measureCell = document.createElement('td');
      const measure = document.createElement('select');
      measure.setAttribute('aria-label', `measure of loop ${index + 1}`);
      for (const [value, label] of [['geodesic', 'geo'], ['tape', 'tape']]) measure.add(new Option(label, value));
      measure.value = loop.measure ?? 'geodesic';
      measure.addEventListener('change', () => {
        const to = measure.value === 'geodesic' ? undefined : (measure.value as 'tape');
        app.execute({ type: 'loop.measure', index, from: loop.measure, to });
      });
      measureCell.append(measure);
      const cells = (['source', 'target'] as const).map((side) => {
        const cell = document.createElement('td');
        const { text, title } = lengthText(index, side);
        cell.textContent = text;
        cell.title = title || `${loop[side].length} points`;
        cell.dataset.length = side;
        return cell;
      });
      const ratioCell = document.createElement('td');
      ratioCell.dataset.ratio = '';
      const source = app.loopMeasurement(index, 'source').length;
      const target = app.loopMeasurement(index, 'target').length;
      ratioCell.textContent = source && target ? decimal.format(target / source) : '–';
      const removeCell = document.createElement('td');
      const mirror = document.createElement('button');
      mirror.type = 'button';
      mirror.className = 'mirror';
      mirror.textContent = '⇋';
      mirror.disabled = busy || loop.target.length < 2;
      mirror.title = `Mirror loop "${loop.name}" on the target: its points on the body's left move their partners on the right onto their mirror images (Shift: right onto left); one undo step`;
      mirror.addEventListener('click', (event) => void app.suggestions.mirrorLoop(index, event.shiftKey ? 'right' : 'left'));
      const remove = document.createElement('button');
      remove.type = 'button';
      remove.className = 'remove';
      remove.textContent = '×';
      remove.title = `Delete loop "${loop.name}"`;
      remove.addEventListener('click', () => app.execute({ type: 'loop.delete', index, loop }));
      removeCell.append(mirror, remove);
      row.addEventListener('pointerenter', () => app.setHighlight({ loop: index }));
      row.addEventListener('pointerleave', () => app.setHighlight({ loop: null }));
      row.addEventListener('click', (event) => {
        if (event.target instanceof HTMLInputElement || event.target instanceof HTMLSelectElement || event.target === remove || event.target === mirror) return;
        app.loopTool.active = index;
        app.redraw();
      });
      row.append(nameCell, measureCell, ...cells, ratioCell, removeCell);
      return row;
    }),
  );
}

/** The Suggest button, what it did last, and the suggestions of low confidence still to check. */
export function renderSuggest(dom: PanelDom, app: App): void {
  const suggestions = app.suggestions;
  dom.suggest.disabled = suggestions.running || app.transferring;
  dom.suggest.textContent = suggestions.running ? 'Suggesting…' : 'Suggest';
  if (dom.suggestNote.textContent !== suggestions.note) dom.suggestNote.textContent = suggestions.note;
  const toCheck = suggestions.marks.toCheck(app.job);
  if (unchanged(dom.suggestCheck, JSON.stringify(toCheck))) return;
  dom.suggestCheck.replaceChildren(
    ...toCheck.map((entry) => {
      const item = document.createElement('li');
      item.textContent = checkLine(entry);
      item.dataset[entry.kind] = String(entry.index);
      item.addEventListener('pointerenter', () => app.setHighlight(entry.kind === 'marker' ? { marker: entry.index } : { loop: entry.index }));
      item.addEventListener('pointerleave', () => app.setHighlight({ marker: null, loop: null }));
      return item;
    }),
  );
}

export function renderTransfer(dom: PanelDom, app: App): void {
  if (!unchanged(dom.stages, app.stages)) renderStages(dom.stages, app.stages);
  const report = app.transferState === 'done' ? (app.lastResult?.report ?? null) : null;
  if (!unchanged(dom.report, report)) renderReport(dom.report, report);
}
