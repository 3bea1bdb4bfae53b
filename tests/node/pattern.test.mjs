// `garment-transfer pattern` (issue 22): the shirt transferred onto the cow as sewing pattern panels,
// from the file the transfer wrote, and its refusals of bad input.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { ROOT, cli } from './helpers.mjs';

const PRESET = path.join(ROOT, 'public', 'presets', 'shirt-human-to-cow.job.json');
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'gt-pattern-'));
const glb = path.join(work, 'shirt-on-cow.glb');

test('the shirt on the cow becomes panels on one sheet: flat without flips, seams paired, 10 cm square', () => {
  const run = cli('transfer', PRESET, '--out', glb);
  assert.equal(run.status, 0, run.stderr);
  const svg = path.join(work, 'pattern.svg');
  const report = path.join(work, 'pattern.json');
  const pdf = path.join(work, 'pattern.pdf');
  const made = cli('pattern', glb, '--svg', svg, '--pdf', pdf, '--paper', 'letter', '--units', '1', '--report', report);
  assert.equal(made.status, 0, made.stderr);
  assert.match(made.stderr, /pattern: \d+ panels, \d+ seams/);
  const figures = JSON.parse(fs.readFileSync(report, 'utf8'));
  assert.ok(figures.panels.length >= 4, `${figures.panels.length} panels`);
  for (const p of figures.panels) {
    assert.equal(p.flipped, 0, `${p.name}: ${p.flipped} flipped`);
    assert.ok(p.within_bounds && p.area_log_mean <= 0.02 && p.edge_error_p95 <= 0.03, `${p.name}: area ${p.area_log_mean}, edge p95 ${p.edge_error_p95}`);
    assert.ok(p.width_m > 0 && p.height_m > 0 && p.width_m <= figures.sheet_m[0] && p.height_m <= figures.sheet_m[1], p.name);
  }
  assert.ok(figures.seams.length >= 4, `${figures.seams.length} seams`);
  for (const s of figures.seams) {
    const [a, b] = s.lengths_m;
    assert.ok(Math.abs(s.ease - Math.abs(a - b) / ((a + b) / 2)) < 1e-9, `seam ${s.label}: the ease is the two sides' difference`);
  }
  const pages = fs.readFileSync(pdf, 'latin1');
  assert.ok(pages.startsWith('%PDF-'), 'a PDF');
  assert.match(pages, /\/MediaBox \[0 0 612 792\]/, 'US letter pages, 612 x 792 pt');
  assert.ok(/ 283\.46\d* 283\.46\d* re/.test(pages), 'the 10 cm square is 283.46 pt each way');
  const sheet = fs.readFileSync(svg, 'utf8');
  assert.match(sheet, /^<svg xmlns="http:\/\/www.w3.org\/2000\/svg" width="[\d.]+mm"/);
  assert.ok(sheet.includes('width="100" height="100"'), 'the calibration square is 100 sheet millimetres');
  assert.equal((sheet.match(/class="cut"/g) ?? []).length, (sheet.match(/class="sew"/g) ?? []).length, 'a cutting line around every sewing line');
  for (const s of figures.seams) assert.ok(sheet.includes(`>${s.label}<`) && sheet.includes(`>${s.label}'<`), `seam ${s.label} labelled on both panels`);
  // true scale: the same garment read as centimetres is 100 times smaller (no allowance, which is in metres)
  const size = (units) => {
    const out = path.join(work, `size-${units}.json`);
    assert.equal(cli('pattern', glb, '--svg', path.join(work, `size-${units}.svg`), '--units', units, '--allowance', '0', '--report', out).status, 0);
    // the larger extent, largest first: the packing may turn a panel one way at one size and the
    // other at another (the gap between panels is in metres)
    return JSON.parse(fs.readFileSync(out, 'utf8')).panels.map((p) => Math.max(p.width_m, p.height_m)).sort((a, b) => b - a);
  };
  const [metre, centimetre] = [size('1'), size('0.01')];
  assert.equal(centimetre.length, metre.length, 'the same panels at either size');
  metre.forEach((h, k) => assert.ok(Math.abs(centimetre[k] / h / 0.01 - 1) < 1e-3, `panel ${k + 1}: ${centimetre[k]} m at 0.01 m a unit, ${h} m at 1 m`));
});

test('pattern refuses what it cannot size or read, saying what is wrong', () => {
  const svg = path.join(work, 'refused.svg');
  const noUnits = cli('pattern', PRESET.replace('.job.json', '.missing.glb'), '--svg', svg);
  assert.equal(noUnits.status, 2);
  assert.match(noUnits.stderr, /size of a model unit is not known; pass --units/);
  const badPaper = cli('pattern', glb, '--svg', svg, '--units', '1', '--paper', 'a3');
  assert.equal(badPaper.status, 2);
  assert.match(badPaper.stderr, /--paper is 'a3'; give a4 or letter/);
  const badDepth = cli('pattern', glb, '--svg', svg, '--units', '1', '--cut-depth', '1.5');
  assert.equal(badDepth.status, 2);
  assert.match(badDepth.stderr, /--cut-depth is '1\.5'; give a whole number from 0 to 8/);
  const badUnits = cli('pattern', glb, '--svg', svg, '--units', 'metre');
  assert.equal(badUnits.status, 2);
  assert.match(badUnits.stderr, /--units \(metres per model unit\) is 'metre'/);
  const missing = cli('pattern', path.join(work, 'nothing.glb'), '--svg', svg, '--units', '1');
  assert.equal(missing.status, 1);
  assert.match(missing.stderr, /nothing\.glb: cannot read the file \(no such file\)/);
  const job = path.join(work, 'bad-units.job.json');
  fs.writeFileSync(job, JSON.stringify({ options: { units: -1 } }));
  const fromJob = cli('pattern', glb, '--svg', svg, '--job', job);
  assert.equal(fromJob.status, 1);
  assert.match(fromJob.stderr, /options\.units is -1/);
  assert.ok(!fs.existsSync(svg), 'nothing written on a refusal');
});

test("the job's user seams (garments[i].seams) are cut too; a bad one is refused naming the garment and the seam", () => {
  if (!fs.existsSync(glb)) assert.equal(cli('transfer', PRESET, '--out', glb).status, 0);
  const preset = JSON.parse(fs.readFileSync(PRESET, 'utf8'));
  const shirt = path.resolve(path.dirname(PRESET), preset.garments[0].uri);
  // a closed seam of four shirt vertices, on its front (as the Seams tool marks one in the app)
  const vertices = fs.readFileSync(shirt, 'utf8').split('\n').filter((l) => l.startsWith('v ')).map((l) => l.split(/\s+/).slice(1, 4).map(Number));
  const ring = [[-0.87, 2.72, -0.26], [0.87, 2.72, -0.26], [0.66, 3.92, 1.63], [-0.66, 3.92, 1.63]].map((p) => vertices.reduce((a, v) => (Math.hypot(...v.map((x, k) => x - p[k])) < Math.hypot(...a.map((x, k) => x - p[k])) ? v : a)));
  const job = (seams) => {
    const file = path.join(work, `seams-${seams.length}-${seams[0]?.length ?? 0}.job.json`);
    const garments = [{ ...preset.garments[0], uri: shirt, seams }];
    fs.writeFileSync(file, JSON.stringify({ ...preset, source_body: { uri: path.resolve(path.dirname(PRESET), preset.source_body.uri) }, target_body: { uri: path.resolve(path.dirname(PRESET), preset.target_body.uri) }, garments }));
    return file;
  };
  const panels = (...extra) => {
    const report = path.join(work, 'seams.json');
    const run = cli('pattern', glb, '--svg', path.join(work, 'seams.svg'), '--units', '1', '--report', report, ...extra);
    assert.equal(run.status, 0, run.stderr);
    return JSON.parse(fs.readFileSync(report, 'utf8')).panels.length;
  };
  const plain = panels();
  const cut = panels('--job', job([[...ring, ring[0]]]));
  console.log(`# shirt on the cow: ${plain} panels, ${cut} with a closed seam of 4 points`);
  assert.ok(cut > plain, `${plain} -> ${cut} panels`);
  const off = cli('pattern', glb, '--svg', path.join(work, 'off.svg'), '--units', '1', '--job', job([[ring[0], [100, 100, 100]]]));
  assert.equal(off.status, 1);
  assert.match(off.stderr, /seams-1-2\.job\.json: garment 0 \(shirt\) seam 0: point 1 .* is off the garment/);
});
