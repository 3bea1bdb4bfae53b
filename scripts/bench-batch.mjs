// Batch at wardrobe scale (issue 20): 10 garments x 3 targets through `garment-transfer batch`,
// the old way (`--no-reuse`: a fresh worker and wasm instance per job, so every job computes its
// correspondence) against the new one (long-lived lanes, jobs grouped by body pair), in one run.
//
//   node scripts/bench-batch.mjs [--garments N] [--threads N] [--keep DIR]
//
// The targets are the presets' bodies (cow, fox, female human) with their markers and loops; the
// garments are the shirt with a texture-weight dab of a different weight each (the correspondence
// key ignores the garment and its texture weights). Prints a table; `--keep DIR` keeps the jobs and
// the outputs there. A few minutes on 2 cores: not part of `npm run bench`.
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const args = process.argv.slice(2);
const option = (name, fallback) => {
  const at = args.indexOf(name);
  return at < 0 ? fallback : args[at + 1];
};
for (const a of args) if (a.startsWith('--') && !['--garments', '--threads', '--keep'].includes(a)) throw new Error(`bench-batch: unknown option ${a}`);
const garments = Number(option('--garments', '10'));
const threads = option('--threads', undefined);
if (!Number.isInteger(garments) || garments < 1) throw new Error(`bench-batch: --garments is '${option('--garments')}'; give a whole number >= 1`);
const work = option('--keep', undefined) ?? fs.mkdtempSync(path.join(os.tmpdir(), 'gt-bench-batch-'));
fs.mkdirSync(work, { recursive: true });

const presets = path.join(root, 'public', 'presets');
const targets = { cow: 'shirt-human-to-cow', fox: 'shirt-human-to-fox', female: 'shirt-and-pants-human-to-female' };
const jobs = [];
for (const [target, name] of Object.entries(targets)) {
  const preset = JSON.parse(fs.readFileSync(path.join(presets, `${name}.job.json`), 'utf8'));
  const absolute = (ref) => ({ ...ref, uri: path.resolve(presets, ref.uri) });
  const shirt = { uri: path.join(root, 'public', 'assets', 'garments', 'shirt.obj'), texture: 'checker' };
  const folder = path.join(work, 'jobs', target);
  fs.mkdirSync(folder, { recursive: true });
  for (let k = 0; k < garments; k++) {
    // the dab sits on the shirt's chest (MakeHuman units: about 8 tall)
    const job = { ...preset, source_body: absolute(preset.source_body), target_body: absolute(preset.target_body), garments: [shirt], texture_weights: [{ garment: 0, center: [0, 4.9, 1.2], radius: 0.6, weight: 1 + k }] };
    const file = path.join(folder, `shirt-${k}.job.json`);
    fs.writeFileSync(file, JSON.stringify(job));
    jobs.push(file);
  }
}

function batch(mode, extra) {
  const summary = path.join(work, `${mode}.summary.json`);
  const started = performance.now();
  const run = spawnSync(process.execPath, [path.join(root, 'bin', 'garment-transfer.mjs'), 'batch', ...jobs, '--out-dir', path.join(work, mode), '--summary', summary, ...(threads ? ['--threads', threads] : []), ...extra], { encoding: 'utf8' });
  const seconds = (performance.now() - started) / 1000;
  if (run.status !== 0) throw new Error(`bench-batch: the ${mode} batch failed (exit ${run.status}):\n${run.stderr}`);
  return { mode, seconds, ...JSON.parse(fs.readFileSync(summary, 'utf8')) };
}

console.log(`batch of ${jobs.length} jobs (${garments} garments x ${Object.keys(targets).length} targets) on ${os.cpus().length} cores (${os.cpus()[0]?.model ?? 'unknown CPU'}), load ${os.loadavg()[0].toFixed(1)}; jobs in ${work}`);
const rows = [batch('one-worker-per-job', ['--no-reuse']), batch('reused-lanes', [])];
console.log('\n| batch | lanes | wall time | correspondences computed | jobs ok | median job |');
console.log('|---|---|---|---|---|---|');
for (const r of rows) {
  const times = r.jobs.map((j) => j.seconds).sort((a, b) => a - b);
  console.log(`| ${r.mode} | ${r.lanes} | ${r.seconds.toFixed(1)} s | ${r.correspondences_computed} | ${r.totals.ok} of ${r.totals.jobs} | ${times[Math.floor(times.length / 2)].toFixed(1)} s |`);
}
console.log(`\nspeed-up: ${(rows[0].seconds / rows[1].seconds).toFixed(2)}x`);
if (!option('--keep', undefined)) fs.rmSync(work, { recursive: true, force: true });
