// Issue 20: `garment-transfer batch` at wardrobe scale. Jobs on one body pair share a lane and its
// Transferer, so each pair's correspondence is computed once; same-stem jobs get their own outputs;
// --resume, --shard, --timeout, --progress json and --summary do what --help says.
// The jobs are on MakeHuman's proxy bodies (730 and 1,570 triangles): about a second each here.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { ROOT, asset, cli } from './helpers.mjs';
import { planBatch, shardOf } from '../../bin/batch.mjs';

const work = fs.mkdtempSync(path.join(os.tmpdir(), 'gt-batch-'));
const preset = JSON.parse(fs.readFileSync(path.join(ROOT, 'public', 'presets', 'shirt-human-to-cow.job.json'), 'utf8'));

/** A human-to-human job: the preset's markers and loops on both proxies (they share MakeHuman's frame). */
function humanJob(file, source, target, garment, options) {
  const job = {
    version: 1,
    source_body: { uri: asset(`human/${source}`) },
    garments: [{ uri: asset(`garments/${garment}.obj`) }],
    target_body: { uri: asset(`human/${target}`) },
    markers: preset.markers.map((m) => ({ source: m.source, target: m.source })),
    loops: preset.loops.map((l) => ({ name: l.name, source: l.source, target: l.source })),
    ...(options ? { options } : {}),
  };
  fs.mkdirSync(path.dirname(file), { recursive: true });
  fs.writeFileSync(file, JSON.stringify(job));
  return file;
}

// two body pairs, and each garment's stem once in each pair's folder
const jobs = [
  humanJob(path.join(work, 'jobs', 'small-to-large', 'shirt.job.json'), 'makehuman_proxy741.obj', 'makehuman_proxy1591.obj', 'shirt'),
  humanJob(path.join(work, 'jobs', 'small-to-large', 'pants.job.json'), 'makehuman_proxy741.obj', 'makehuman_proxy1591.obj', 'pants'),
  humanJob(path.join(work, 'jobs', 'small-to-small', 'shirt.job.json'), 'makehuman_proxy741.obj', 'makehuman_proxy741.obj', 'shirt'),
  humanJob(path.join(work, 'jobs', 'small-to-small', 'pants.job.json'), 'makehuman_proxy741.obj', 'makehuman_proxy741.obj', 'pants'),
];
const out = path.join(work, 'out');

function glbIsWhole(file) {
  const bytes = fs.readFileSync(file);
  return bytes.toString('latin1', 0, 4) === 'glTF' && bytes.readUInt32LE(8) === bytes.length && Boolean(JSON.parse(bytes.toString('utf8', 20, 20 + bytes.readUInt32LE(12))).meshes);
}

const readSummary = (file) => JSON.parse(fs.readFileSync(file, 'utf8'));

test('two body pairs, four jobs: two correspondences, unique outputs, JSON progress lines', () => {
  const summaryFile = path.join(work, 'summary.json');
  const run = cli('batch', ...jobs, '--out-dir', out, '--threads', '2', '--progress', 'json', '--summary', summaryFile);
  assert.equal(run.status, 0, run.stderr);
  const lines = run.stdout.trim().split('\n').map((line) => JSON.parse(line)); // every line parses
  const stages = lines.filter((l) => l.event === 'stage');
  assert.ok(stages.some((l) => l.stage === 'correspondence') && stages.some((l) => l.stage === 'fitting'), 'stage lines');
  for (const l of lines) assert.ok(jobs.includes(l.job) && Number.isInteger(l.done) && l.total === 4, JSON.stringify(l));
  const ends = lines.filter((l) => l.event === 'job' && l.status !== 'running');
  assert.deepEqual(ends.map((l) => [l.status, l.done]).sort(), [['ok', 1], ['ok', 2], ['ok', 3], ['ok', 4]]);
  assert.equal(lines.filter((l) => l.status === 'running').length, 4, 'a line as each job starts');

  const summary = readSummary(summaryFile);
  assert.equal(summary.correspondences_computed, 2);
  assert.deepEqual(summary.totals, { ...summary.totals, jobs: 4, ok: 4, failed: 0, timed_out: 0, skipped: 0 });
  assert.equal(summary.body_pairs, 2);
  const outputs = new Set(summary.jobs.flatMap((j) => [j.out, j.report]));
  assert.equal(outputs.size, 8, 'same-stem jobs in two folders write eight different files');
  for (const j of summary.jobs) {
    assert.match(path.basename(j.out), /^(shirt|pants)-[0-9a-f]{8}\.glb$/, 'a shared stem gets the hash of its path');
    assert.ok(glbIsWhole(j.out), j.out);
    // the reports say the same as the summary: one computed correspondence per pair, then reused
    const cached = JSON.parse(fs.readFileSync(j.report, 'utf8')).correspondence.cached;
    assert.equal(cached, j.correspondence_cached, j.job);
  }
  for (const pair of ['small-to-large', 'small-to-small']) {
    const mine = summary.jobs.filter((j) => j.job.includes(`${path.sep}${pair}${path.sep}`));
    assert.deepEqual(mine.map((j) => j.correspondence_cached).sort(), [false, true], pair);
    assert.equal(new Set(mine.map((j) => j.body_pair)).size, 1, `${pair}: one group`);
  }
});

test('--resume skips complete jobs and reruns a truncated .glb and a missing report', () => {
  const summary = readSummary(path.join(work, 'summary.json'));
  const [truncated, reportless, ...complete] = summary.jobs;
  fs.writeFileSync(truncated.out, fs.readFileSync(truncated.out).subarray(0, 100));
  fs.rmSync(reportless.report);
  const before = complete.map((j) => fs.statSync(j.out).mtimeMs);
  const summaryFile = path.join(work, 'resumed.json');
  const run = cli('batch', ...jobs, '--out-dir', out, '--resume', '--summary', summaryFile);
  assert.equal(run.status, 0, run.stderr);
  const status = Object.fromEntries(readSummary(summaryFile).jobs.map((j) => [j.job, j.status]));
  assert.deepEqual([status[truncated.job], status[reportless.job], ...complete.map((j) => status[j.job])], ['ok', 'ok', 'skipped', 'skipped']);
  assert.deepEqual(complete.map((j) => fs.statSync(j.out).mtimeMs), before, 'skipped outputs untouched');
  assert.ok(glbIsWhole(truncated.out) && fs.existsSync(reportless.report));
});

test('--shard I/N partitions the jobs, body-pair groups whole, the same plan whatever the argument order', () => {
  // planning only reads bytes: three bodies, seven jobs in three pairs (sizes 3, 2, 2)
  const dir = path.join(work, 'plan');
  fs.mkdirSync(dir);
  for (const body of ['a', 'b', 'c']) fs.writeFileSync(path.join(dir, `${body}.obj`), `# body ${body}\n`);
  const pairs = { x: ['a', 'b', 3], y: ['a', 'c', 2], z: ['b', 'c', 2] };
  const files = Object.entries(pairs).flatMap(([name, [source, target, n]]) =>
    Array.from({ length: n }, (_, k) => {
      const file = path.join(dir, `${name}${k}.job.json`);
      fs.writeFileSync(file, JSON.stringify({ source_body: { uri: `${source}.obj` }, target_body: { uri: `${target}.obj` }, garments: [{ uri: `g${k}.obj` }], markers: [] }));
      return file;
    }),
  );
  const groups = planBatch(files, 'out');
  assert.deepEqual(groups.map((g) => g.jobs.map((j) => path.basename(j.jobFile, '.job.json'))), [['x0', 'x1', 'x2'], ['y0', 'y1'], ['z0', 'z1']]);
  assert.deepEqual(planBatch([...files].reverse(), 'out'), groups, 'argument order does not matter');
  for (const count of [1, 2, 3, 5]) {
    const shards = Array.from({ length: count }, (_, index) => shardOf(groups, { index, count }));
    const seen = shards.flat().flatMap((g) => g.jobs.map((j) => j.jobFile));
    assert.deepEqual([...seen].sort(), [...files].sort(), `${count} shards: every job once`);
    for (const shard of shards) for (const g of shard) assert.ok(groups.some((whole) => whole.jobs.length === g.jobs.length && whole.index === g.index), 'whole groups');
  }
  assert.deepEqual(shardOf(groups, { index: 0, count: 2 }).map((g) => g.index), [0], '3 jobs | 2 + 2');

  // and on the command line: shard 0/2 and 1/2 of the four real jobs (complete: --resume skips them)
  const ran = [0, 1].map((index) => {
    const file = path.join(work, `shard-${index}.json`);
    const run = cli('batch', ...jobs, '--out-dir', out, '--resume', '--shard', `${index}/2`, '--summary', file);
    assert.equal(run.status, 0, run.stderr);
    const summary = readSummary(file);
    assert.equal(summary.shard, `${index}/2`);
    return summary.jobs.map((j) => j.job);
  });
  assert.deepEqual([...ran[0], ...ran[1]].sort(), [...jobs].sort(), 'the two shards hold every job once');
  for (const shard of ran) assert.equal(new Set(shard.map((j) => path.basename(path.dirname(j)))).size, 1, 'one pair per shard');
});

test('--timeout stops a job past it; its lane gets a fresh worker and the other jobs complete', () => {
  // a job of about 30 s here (the cow preset with fifteen times the correspondence rounds), first in order
  const slow = JSON.parse(JSON.stringify(preset));
  for (const ref of [slow.source_body, slow.target_body, ...slow.garments]) ref.uri = path.resolve(ROOT, 'public', 'presets', ref.uri);
  slow.options = { correspondence: { iterations_per_step: 30 } };
  const slowFile = path.join(work, 'timeout', 'a', 'slow.job.json');
  fs.mkdirSync(path.dirname(slowFile), { recursive: true });
  fs.writeFileSync(slowFile, JSON.stringify(slow));
  const fast = [
    humanJob(path.join(work, 'timeout', 'b', 'shirt.job.json'), 'makehuman_proxy741.obj', 'makehuman_proxy1591.obj', 'shirt'),
    humanJob(path.join(work, 'timeout', 'c', 'shirt.job.json'), 'makehuman_proxy741.obj', 'makehuman_proxy741.obj', 'shirt'),
  ];
  const dir = path.join(work, 'timeout-out');
  const run = cli('batch', slowFile, ...fast, '--out-dir', dir, '--threads', '1', '--timeout', '6', '--summary', '-');
  assert.equal(run.status, 1, run.stderr);
  assert.match(run.stderr, /slow\.job\.json: stopped after the --timeout of 6 s/);
  // (a batch that waited for it would have it 'ok': the statuses below say it was stopped)
  const summary = JSON.parse(run.stdout);
  assert.deepEqual(summary.jobs.map((j) => [path.basename(path.dirname(j.job)), j.status]), [['a', 'timeout'], ['b', 'ok'], ['c', 'ok']]);
  assert.equal(summary.totals.timed_out, 1);
  for (const j of summary.jobs.slice(1)) assert.ok(glbIsWhole(j.out), j.out);
  assert.deepEqual(fs.readdirSync(dir).filter((f) => f.includes('slow') || f.includes('.partial-')), [], 'nothing of the stopped job left');
});

test('bad options: one line naming what is wrong, exit 2', () => {
  const cases = [
    [['--shard', '2/2'], /--shard is '2\/2'; give I\/N with 0 <= I < N/],
    [['--shard', 'first'], /--shard is 'first'/],
    [['--timeout', '-1'], /--timeout is '-1'/],
    [['--timeout', 'soon'], /--timeout is 'soon'/],
    [['--progress', 'xml'], /--progress is 'xml'; give text or json/],
    [['--threads', '0'], /--threads is '0'/],
    [['--colour'], /unknown option --colour/],
    [['--progress', 'json', '--summary', '-'], /both write standard output/],
  ];
  for (const [args, pattern] of cases) {
    const run = cli('batch', jobs[0], '--out-dir', out, ...args);
    assert.equal(run.status, 2, `${args.join(' ')}: ${run.stderr}`);
    assert.match(run.stderr.split('\n')[0], pattern, args.join(' '));
  }
});
