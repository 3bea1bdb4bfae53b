// The transfer report (SPEC section 4) as rows for reading: timings, loop ratios, the scale field,
// the correspondence and each garment's quality figures. Unknown or missing figures are skipped, so a
// report from a newer solver still shows what this page knows.

export interface ReportSection {
  title: string;
  rows: [label: string, value: string][];
}

import { solverSection } from './backend';

const decimal = new Intl.NumberFormat('en-US', { maximumSignificantDigits: 4 });
const integer = new Intl.NumberFormat('en-US', { maximumFractionDigits: 0 });

const TIMING_STAGES = ['load', 'scale', 'correspondence', 'shape_transfer', 'fitting', 'texture', 'total'] as const;
const CORRESPONDENCE = [
  ['marker_residual_max', 'marker residual (max)'],
  ['distance_mean', 'distance (mean, / D)'],
  ['distance_p95', 'distance (p95, / D)'],
  ['flipped_triangles', 'flipped triangles (share)'],
  ['flipped_under_garments', 'flipped under garments'],
  ['area_ratio', 'area ratio'],
] as const;
const GARMENT_METRICS = [
  ['penetration_rate', 'penetration rate'],
  ['max_penetration', 'max penetration (/ D)'],
  ['clearance_error', 'clearance error (/ D)'],
  ['edge_stretch', 'edge stretch (p95)'],
  ['texture_anisotropy', 'texture anisotropy'],
  ['texture_scale_spread', 'texture scale spread'],
  ['uv_flips', 'UV flips'],
  ['pushed_out', 'vertices pushed out'],
] as const;

function num(value: unknown): number | null {
  return typeof value === 'number' && Number.isFinite(value) ? value : null;
}

function obj(value: unknown): Record<string, unknown> {
  return typeof value === 'object' && value !== null && !Array.isArray(value) ? (value as Record<string, unknown>) : {};
}

function format(value: unknown): string | null {
  const n = num(value);
  if (n !== null) return decimal.format(n);
  if (Array.isArray(value) && value.every((v) => num(v) !== null)) return value.map((v) => decimal.format(v as number)).join(', ');
  if (typeof value === 'string') return value;
  return null;
}

export function reportSections(report: Record<string, unknown>): ReportSection[] {
  const sections: ReportSection[] = [];
  const timings = obj(report.timings_ms);
  const timingRows = TIMING_STAGES.flatMap((stage): [string, string][] => {
    const ms = num(timings[stage]);
    return ms === null ? [] : [[stage.replace('_', ' '), `${integer.format(ms)} ms`]];
  });
  if (timingRows.length > 0) sections.push({ title: 'Timings', rows: timingRows });

  const loops = Array.isArray(report.loops) ? report.loops.map(obj) : [];
  if (loops.length > 0) {
    sections.push({
      title: 'Loops (target / source)',
      rows: loops.map((loop) => {
        const source = num(loop.source_length);
        const target = num(loop.target_length);
        const ratio = num(loop.ratio);
        const lengths = source !== null && target !== null ? ` (${decimal.format(target)} / ${decimal.format(source)})` : '';
        return [String(loop.name ?? '?'), `${ratio === null ? '?' : decimal.format(ratio)}${lengths}`];
      }),
    });
  }

  const scale = obj(report.scale);
  const scaleRows = (['min', 'mean', 'max'] as const).flatMap((key): [string, string][] => {
    const v = num(scale[key]);
    return v === null ? [] : [[`scale ${key}`, decimal.format(v)]];
  });
  if (scaleRows.length > 0) sections.push({ title: 'Scale field', rows: scaleRows });

  const correspondence = obj(report.correspondence);
  const correspondenceRows = CORRESPONDENCE.flatMap(([key, label]): [string, string][] => {
    const v = format(correspondence[key]);
    return v === null ? [] : [[label, v]];
  });
  if (correspondenceRows.length > 0) sections.push({ title: 'Correspondence', rows: correspondenceRows });

  const metrics = Array.isArray(report.metrics) ? report.metrics.map(obj) : [];
  for (const garment of metrics) {
    const rows = GARMENT_METRICS.flatMap(([key, label]): [string, string][] => {
      const v = format(garment[key]);
      return v === null ? [] : [[label, v]];
    });
    // The texture stage reports the figures with the old UVs (before) and the re-solved ones (after).
    const before = obj(garment.texture_before);
    const after = obj(garment.texture_after);
    for (const [key, label] of [
      ['texture_anisotropy', 'anisotropy, old UVs → new'],
      ['texture_scale_spread', 'scale spread, old UVs → new'],
    ] as const) {
      const was = num(before[key]);
      const now = num(after[key]);
      if (was !== null && now !== null) rows.push([label, `${decimal.format(was)} → ${decimal.format(now)}`]);
    }
    const hems = garment.hem_planarity;
    if (Array.isArray(hems)) {
      const value = format(hems);
      if (value !== null) rows.push(['hem planarity (per opening)', value]);
    }
    sections.push({ title: `Garment: ${String(garment.garment ?? '?')}`, rows });
  }
  const solver = solverSection(report); // issue 7: which backend ran and why, first (under the setting)
  if (solver) sections.unshift(solver);
  return sections;
}

export function renderReport(container: HTMLElement, report: Record<string, unknown> | null): void {
  if (!report) {
    container.replaceChildren();
    return;
  }
  container.replaceChildren(
    ...reportSections(report).map((section) => {
      const block = document.createElement('section');
      const title = document.createElement('h4');
      title.textContent = section.title;
      const list = document.createElement('dl');
      for (const [label, value] of section.rows) {
        const term = document.createElement('dt');
        term.textContent = label;
        const detail = document.createElement('dd');
        detail.textContent = value;
        detail.dataset.figure = label;
        list.append(term, detail);
      }
      block.append(title, list);
      return block;
    }),
  );
}
