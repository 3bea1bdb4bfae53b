// `garment-transfer batch`: the plan (which jobs, in which order, on which lane, written where) and
// the lanes that run it. The solver itself runs in the worker side of bin/garment-transfer.mjs.
//
// Why this shape (issue 20): a Transferer keeps the last body pair's correspondence, which is most
// of a job's time (shirt onto the cow, 2 shared cores: 4.0 s of 5.1 s; the same job again 0.9 s).
// So each lane is one long-lived worker, and the jobs that share a body pair (source and target
// files, markers, options.correspondence, options.backend: the Transferer's own key) run one after
// the other on one lane. A group is never split over lanes: that would cost a correspondence per
// lane it touches. `--no-reuse` keeps the old way (a fresh worker per job), for the benchmark.

import crypto from 'node:crypto';
import fs from 'node:fs';
import path from 'node:path';
import { Worker } from 'node:worker_threads';

/** `I/N` with 0 <= I < N: this run's share of the batch; `undefined` when not given. */
export function parseShard(text) {
  if (text === undefined) return undefined;
  const match = /^(\d+)\/(\d+)$/.exec(text);
  const [index, count] = match ? [Number(match[1]), Number(match[2])] : [NaN, NaN];
  if (!match || count < 1 || index >= count) {
    throw new Error(`--shard is '${text}'; give I/N with 0 <= I < N, such as 0/10 (the Slurm array task id over the array size)`);
  }
  return { index, count };
}

/** Seconds > 0 (fractions allowed); `undefined` when not given. */
export function parseTimeout(text) {
  if (text === undefined) return undefined;
  const seconds = Number(text);
  if (!/^\s*[\d.]+\s*$/.test(text) || !Number.isFinite(seconds) || seconds <= 0) {
    throw new Error(`--timeout is '${text}'; give the most seconds one job may take, a number > 0`);
  }
  return seconds;
}

const stemOf = (jobFile) => path.basename(jobFile).replace(/\.job\.json$|\.json$/, '');
const sha256 = (data) => crypto.createHash('sha256').update(data).digest('hex');

/**
 * The body-pair key of a job: what the Transferer's correspondence depends on. A body is known by
 * its bytes (the same file under two paths is one body), or by its path when it cannot be read (the
 * job then fails on its own, in its own group).
 */
function bodyPairKey(jobFile, digests) {
  let job;
  try {
    job = JSON.parse(fs.readFileSync(jobFile, 'utf8'));
  } catch {
    return `unreadable:${jobFile}`;
  }
  const folder = path.dirname(jobFile);
  const body = (ref) => {
    const uri = ref?.uri;
    if (typeof uri !== 'string') return `missing:${jobFile}`;
    const file = /^[a-z]+:/i.test(uri) ? uri : path.resolve(folder, uri);
    if (!digests.has(file)) {
      try {
        digests.set(file, `sha256:${sha256(fs.readFileSync(file))}`);
      } catch {
        digests.set(file, `path:${file}`);
      }
    }
    return digests.get(file);
  };
  const options = job?.options ?? {};
  return sha256(JSON.stringify([body(job?.source_body), body(job?.target_body), job?.markers ?? [], options.correspondence ?? {}, options.backend ?? 'auto']));
}

/**
 * The whole batch as body-pair groups, before any sharding, so that every shard of a job array
 * computes the same plan: jobs sorted by path; output names from the stem, `<stem>-<8 hex digits of
 * the SHA-256 of the job file's absolute path>` where several jobs share a stem; groups in the order
 * of their first job.
 */
export function planBatch(jobFiles, outDir) {
  const files = [...new Set(jobFiles.map((f) => path.resolve(f)))].sort();
  const stemCount = new Map();
  for (const file of files) stemCount.set(stemOf(file), (stemCount.get(stemOf(file)) ?? 0) + 1);
  const digests = new Map();
  const groups = new Map();
  for (const file of files) {
    const stem = stemOf(file);
    const name = stemCount.get(stem) > 1 ? `${stem}-${sha256(file).slice(0, 8)}` : stem;
    const key = bodyPairKey(file, digests);
    if (!groups.has(key)) groups.set(key, []);
    groups.get(key).push({ jobFile: file, name, out: path.join(outDir, `${name}.glb`), report: path.join(outDir, `${name}.report.json`) });
  }
  return [...groups.values()].map((jobs, index) => ({ index, jobs }));
}

/**
 * Shard `index` of `count`: whole groups, the largest first onto the shard with the fewest jobs so
 * far (ties to the lowest shard, then the earlier group), so the shards are about even in jobs.
 */
export function shardOf(groups, { index, count }) {
  const load = new Array(count).fill(0);
  const mine = [];
  const order = [...groups].sort((a, b) => b.jobs.length - a.jobs.length || a.index - b.index);
  for (const group of order) {
    const shard = load.indexOf(Math.min(...load));
    load[shard] += group.jobs.length;
    if (shard === index) mine.push(group);
  }
  return mine.sort((a, b) => a.index - b.index);
}

/** A finished job's outputs: a whole .glb (its header's length is the file's) and a report that parses. */
export function outputsComplete(job) {
  try {
    const glb = fs.readFileSync(job.out);
    if (glb.length < 20 || glb.toString('latin1', 0, 4) !== 'glTF' || glb.readUInt32LE(8) !== glb.length) return false;
    const jsonLength = glb.readUInt32LE(12);
    JSON.parse(glb.toString('utf8', 20, 20 + jsonLength));
    JSON.parse(fs.readFileSync(job.report, 'utf8'));
    return true;
  } catch {
    return false;
  }
}

/** A solver progress line as `{stage, garment?}`: "garment 1 of 2 (shirt): fitting" is stage fitting, garment [1, 2]. */
export function stageOf(line) {
  const garment = /^garment (\d+) of (\d+) \([^)]*\): (\w+)/.exec(line);
  if (garment) return { stage: garment[3], garment: [Number(garment[1]), Number(garment[2])] };
  const stage = /^(\w+)/.exec(line);
  return { stage: stage ? stage[1] : 'progress' };
}

/**
 * One lane: a worker thread that runs jobs one at a time (`{type: 'job'}` in; `progress` and
 * `result` out). A job past `timeoutS` terminates the worker; the next job gets a fresh one.
 */
class Lane {
  constructor(script, workerOptions) {
    this.script = script;
    this.workerOptions = workerOptions;
    this.worker = null;
  }

  /** A worker that has loaded the solver (resolves once it says `ready`). */
  start() {
    return new Promise((resolve, reject) => {
      const worker = new Worker(this.script, this.workerOptions);
      // between jobs a worker has nothing running; should it stop anyway, the next job starts another
      worker.on('error', () => {});
      worker.on('exit', () => {
        if (this.worker === worker) this.worker = null;
      });
      const failed = (error) => reject(new Error(`the worker did not start (${error.message ?? error})`));
      worker.once('message', (m) => {
        worker.off('error', failed);
        if (m.type === 'ready') resolve(worker);
        else reject(new Error(m.error ?? 'the worker did not start'));
      });
      worker.once('error', failed);
    });
  }

  /** Runs one job; resolves `{status: 'ok' | 'failed' | 'timeout', cached?, error?}`, never rejects. */
  async run(job, { timeoutS, onProgress }) {
    if (!this.worker) {
      try {
        this.worker = await this.start();
      } catch (error) {
        return { status: 'failed', error: `${job.jobFile}: ${error.message}` };
      }
    }
    const worker = this.worker;
    return new Promise((resolve) => {
      let timer;
      const finish = (result, restart) => {
        clearTimeout(timer);
        worker.off('message', onMessage);
        worker.off('error', onError);
        worker.off('exit', onExit);
        if (restart) {
          this.worker = null;
          worker.terminate();
        }
        resolve(result);
      };
      const onMessage = (m) => {
        if (m.type === 'progress') onProgress(m.line);
        else if (m.type === 'result') {
          // a solver failure (not the input's) may leave the wasm instance unusable: a fresh one
          if (m.error) finish({ status: 'failed', error: m.error, kind: m.kind }, m.kind !== undefined && m.kind !== 'input');
          else finish({ status: 'ok', cached: m.cached }, false);
        }
      };
      const onError = (error) => finish({ status: 'failed', error: `${job.jobFile}: ${error.message}` }, true);
      const onExit = (code) => finish({ status: 'failed', error: `${job.jobFile}: the worker stopped (exit ${code})` }, true);
      worker.on('message', onMessage);
      worker.on('error', onError);
      worker.on('exit', onExit);
      if (timeoutS !== undefined) {
        timer = setTimeout(() => {
          for (const file of [job.out, job.report]) removePartials(file);
          finish({ status: 'timeout', error: `${job.jobFile}: stopped after the --timeout of ${timeoutS} s` }, true);
        }, timeoutS * 1000);
      }
      worker.postMessage({ type: 'job', jobFile: job.jobFile, out: job.out, report: job.report, withBody: job.withBody });
    });
  }

  async close() {
    if (this.worker) await this.worker.terminate();
    this.worker = null;
  }
}

/** The temporary files a stopped worker may have left beside `file` (`writeAtomically`'s names). */
function removePartials(file) {
  const folder = path.dirname(file);
  const prefix = `${path.basename(file)}.partial-`;
  let names = [];
  try {
    names = fs.readdirSync(folder);
  } catch {
    return;
  }
  for (const name of names) if (name.startsWith(prefix)) fs.rmSync(path.join(folder, name), { force: true });
}

/**
 * Runs the groups on `lanes` lanes, each group whole on one lane (the largest groups first);
 * `reuse: false` gives each job a fresh worker. `onEvent({type: 'progress' | 'result', job, ...})`
 * hears every line and every finished job. Resolves each job's result, in group order.
 */
export async function runLanes(groups, { lanes, script, workerOptions, timeoutS, reuse, onEvent }) {
  const queue = [...groups].sort((a, b) => b.jobs.length - a.jobs.length || a.index - b.index);
  const results = new Map();
  const laneLoop = async () => {
    const lane = new Lane(script, workerOptions);
    try {
      for (let group = queue.shift(); group; group = queue.shift()) {
        for (const job of group.jobs) {
          const started = performance.now();
          onEvent({ type: 'start', job });
          const result = await lane.run(job, { timeoutS, onProgress: (line) => onEvent({ type: 'progress', job, line }) });
          result.seconds = (performance.now() - started) / 1000;
          results.set(job, result);
          onEvent({ type: 'result', job, result });
          if (!reuse) await lane.close();
        }
      }
    } finally {
      await lane.close();
    }
  };
  await Promise.all(Array.from({ length: Math.max(1, Math.min(lanes, groups.length)) }, laneLoop));
  return groups.flatMap((g) => g.jobs.map((job) => ({ job, result: results.get(job) })));
}
