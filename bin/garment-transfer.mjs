#!/usr/bin/env node
// garment-transfer command line: the same wasm solver as the browser app, on files.
//
//   garment-transfer inspect FILE [--json]    a mesh's figures (welded vertices, triangles, parts, openings...)
//   garment-transfer transfer JOB.json --out OUT.glb [--report REPORT.json] [--with-body] [--deformed-body BODY.glb]
//   garment-transfer batch JOB... --out-dir DIR [...]   many jobs on long-lived worker threads (bin/batch.mjs)
//   garment-transfer pattern OUT.glb --svg PATTERN.svg [...]   sewing pattern panels
//   garment-transfer suggest JOB.json --out COMPLETE.job.json   the job with its left-out targets suggested
//   garment-transfer --version | help [VERB] | VERB --help
//
// Exit status: 0 on success; 1 with one line on standard error for bad input; 2 for bad usage; 3 when
// the solver itself failed (a solve that did not converge, a NaN, an internal error: the core's
// error `kind` is not `input`), which is not the user's input to fix.

import fs from 'node:fs';
import path from 'node:path';
import os from 'node:os';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';
import { isMainThread, parentPort, threadId, workerData } from 'node:worker_threads';
import { outputsComplete, parseShard, parseTimeout, planBatch, runLanes, shardOf, stageOf } from './batch.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const USAGES = {
  inspect: `garment-transfer inspect FILE... [--json]
  print a mesh's figures (.obj, .glb, .gltf): welded vertices, triangles, components, boundary loops,
  non-manifold edges, closed or not, UVs, bounding box; --json prints them as JSON`,
  transfer: `garment-transfer transfer JOB.json --out OUT.glb [--report REPORT.json] [--with-body] [--deformed-body BODY.glb]
  run one job: the transferred garments as one .glb, the report (JSON), optionally the source body
  deformed into the target's shape; --with-body appends the target body to OUT.glb. One of --out,
  --report, --deformed-body may be '-' (standard output); progress goes to standard error`,
  batch: `garment-transfer batch JOB.json... --out-dir DIR [--threads N] [--with-body] [--resume]
                       [--timeout SECONDS] [--progress text|json] [--summary FILE|-] [--shard I/N] [--no-reuse]
  run many jobs on N long-lived worker threads (default: the cores, at most the body pairs). Jobs
  that share a body pair (source and target files, markers, options.correspondence and backend) run
  one after another on one worker, so each pair's correspondence is computed once.
  outputs: DIR/<stem>.glb and DIR/<stem>.report.json, <stem> the job file's name without .job.json;
    where several jobs share a stem, <stem>-<8 hex digits of the SHA-256 of the job file's absolute path>
  --resume            skip a job whose .glb and report are already complete (whole and parseable)
  --timeout SECONDS   stop a job that runs longer (its worker is replaced), report it failed, go on
  --progress json     JSON lines on standard output: a job starting, each of its stages, its end:
                      {"event":"job"|"stage","job","status"|"stage","done","total",...}; text (default) on standard error
  --summary FILE|-    a JSON summary: each job's status, outputs, seconds, whether its correspondence
                      was reused; totals; correspondences computed ('-': one line on standard output)
  --shard I/N         run only shard I of N (0 <= I < N): the same split on every machine, body-pair
                      groups kept whole, for a job array (Slurm --array, a Kubernetes indexed Job)
  --no-reuse          a fresh worker for every job (the old way; the correspondence is never reused)`,
  suggest: `garment-transfer suggest JOB.json --out COMPLETE.job.json [--report SUGGESTED.json]
  the job with every marker target and loop target it leaves out suggested on the target body (by
  the marker's or loop's name; each with a confidence, low ones named on standard error); the mesh
  paths are rewritten relative to COMPLETE.job.json. One of --out, --report may be '-' (standard output)`,
  pattern: `garment-transfer pattern OUT.glb --svg PATTERN.svg [--pdf PATTERN.pdf] [--paper a4|letter] [--job JOB.json]
                         [--units M] [--allowance M] [--cut-depth N] [--report FIGURES.json]
  the garment of OUT.glb (written without --with-body) as sewing pattern panels on one SVG sheet,
  and tiled on pages in a PDF; M: metres per model unit (or the job's options.units), the seam
  allowance in metres (default 0.01); N: cut a panel that flattens badly in two, up to N times
  (default 0). The job's user seams (garments[i].seams) are cut too. One of --svg, --pdf, --report
  may be '-' (standard output)`,
};
const USAGE = `usage:
${Object.values(USAGES).map((u) => `  ${u.split('\n')[0]}`).join('\n')}
  garment-transfer --version
  garment-transfer help [VERB]             VERB --help says more`;

class UsageError extends Error {}

const solverEntry = () => path.join(ROOT, 'solver-wasm', 'pkg-node', 'garment_solver.js');

/** Loads the Node build of the solver, or says how to make it. */
function loadSolver() {
  const entry = solverEntry();
  if (!fs.existsSync(entry)) {
    throw new Error(`the solver is not built yet (${path.relative(process.cwd(), entry)} is missing): run \`npm run setup -- --all\``);
  }
  return createRequire(import.meta.url)(entry);
}

/** Side files (.bin, .mtl, images) are looked up next to the mesh file, never above its folder. */
function sideFileResolver(meshPath) {
  const folder = path.dirname(path.resolve(meshPath));
  return (name) => {
    const candidate = path.resolve(folder, name);
    if (!candidate.startsWith(folder + path.sep)) return undefined;
    try {
      return new Uint8Array(fs.readFileSync(candidate));
    } catch {
      return undefined;
    }
  };
}

export function loadMesh(session, file) {
  let bytes;
  try {
    checkFileSize(file);
    bytes = fs.readFileSync(file);
  } catch (error) {
    throw new Error(`${file}: cannot read the file (${error.code === 'ENOENT' ? 'no such file' : error.code ?? error.message})`);
  }
  return session.load_mesh(path.basename(file), new Uint8Array(bytes), sideFileResolver(file));
}

/** The solver's size limits (`mesh_limits`): checked on the file's size before it is read. */
function meshLimits() {
  return JSON.parse(loadSolver().mesh_limits());
}

function checkFileSize(file) {
  const { size } = fs.statSync(file);
  const limits = meshLimits();
  if (size > limits.max_file_bytes) {
    const mb = (bytes) => Math.floor(bytes / (1024 * 1024));
    throw new Error(`${file}: the file is ${mb(size)} MB; the limit is ${mb(limits.max_file_bytes)} MB: decimate the mesh or split it`);
  }
}

const number = (n) => n.toLocaleString('en-US');
const vector = (v) => `(${v.map((x) => Number(x.toPrecision(6))).join(', ')})`;

function formatFigures(f, file) {
  const rows = [
    ['vertices (welded)', number(f.vertices)],
    ['triangles', number(f.triangles)],
    ['components', number(f.components)],
    ['boundary loops', number(f.boundary_loops)],
    ['non-manifold edges', number(f.non_manifold_edges)],
    ['closed', f.closed ? 'yes' : 'no'],
    ['degenerate triangles', number(f.degenerate_triangles)],
    ['UVs', f.has_uvs ? `yes (${number(f.uv_wedges)} wedges)` : 'no'],
    ['texture', f.has_texture ? 'yes' : 'no'],
    ['bounding box', `${vector(f.bbox_min)} to ${vector(f.bbox_max)}`],
    ['diagonal', String(Number(f.diagonal.toPrecision(6)))],
  ];
  const lines = [file, ...rows.map(([k, v]) => `  ${k.padEnd(22)}${v}`)];
  for (const warning of f.warnings) lines.push(`  warning: ${warning}`);
  return lines.join('\n');
}

function inspect(args) {
  if (wantsHelp(args)) return help('inspect');
  const json = args.includes('--json');
  const files = args.filter((a) => a !== '--json');
  const unknown = files.find((a) => a.startsWith('--'));
  if (unknown) throw new UsageError(`inspect: unknown option ${unknown}`);
  if (files.length === 0) throw new UsageError('inspect: name a mesh file');
  const { Session } = loadSolver();
  const session = new Session();
  const all = files.map((file) => {
    const id = loadMesh(session, file);
    const figures = JSON.parse(session.inspect(id));
    session.free_mesh(id);
    return { file, figures };
  });
  if (json) console.log(JSON.stringify(all.length === 1 ? all[0].figures : all.map((a) => a.figures), null, 2));
  else console.log(all.map((a) => formatFigures(a.figures, a.file)).join('\n\n'));
}

/** `pattern OUT.glb --svg PATTERN.svg`: the transferred garment as sewing pattern panels (issue 22). */
function pattern(args) {
  if (wantsHelp(args)) return help('pattern');
  const { positional, options } = parseOptions(args, ['--svg', '--pdf', '--paper', '--job', '--units', '--allowance', '--cut-depth', '--report'], []);
  oneStandardOutput(options, ['svg', 'pdf', 'report']);
  const paper = options.paper ?? 'a4';
  if (!['a4', 'letter'].includes(paper)) throw new UsageError(`pattern: --paper is '${paper}'; give a4 or letter`);
  if (positional.length !== 1) throw new UsageError('pattern: name one transferred garment file (OUT.glb)');
  if (!options.svg) throw new UsageError('pattern: --svg PATTERN.svg is required');
  const number = (text, what) => {
    const value = Number(text);
    if (!Number.isFinite(value) || value <= 0) throw new UsageError(`pattern: ${what} is '${text}'; give a number > 0`);
    return value;
  };
  let units = options.units === undefined ? undefined : number(options.units, '--units (metres per model unit)');
  let jobFile;
  if (options.job) {
    let job;
    try {
      job = JSON.parse(fs.readFileSync(options.job, 'utf8'));
    } catch (error) {
      throw new Error(`${options.job}: cannot read the job (${error.code ?? error.message})`);
    }
    units ??= job?.options?.units;
    jobFile = job;
    if (units !== undefined && !(Number.isFinite(units) && units > 0)) throw new Error(`${options.job}: options.units is ${JSON.stringify(units)}; give metres per model unit, a number > 0`);
  }
  if (units === undefined) throw new UsageError('pattern: the size of a model unit is not known; pass --units M (metres per model unit, 0.01 for centimetres) or a --job whose options.units says it');
  const allowance = options.allowance === undefined ? 0.01 : Number(options.allowance);
  if (!Number.isFinite(allowance) || allowance < 0) throw new UsageError(`pattern: --allowance is '${options.allowance}'; give metres >= 0`);
  const depth = options['cut-depth'] === undefined ? 0 : Number(options['cut-depth']);
  if (!Number.isInteger(depth) || depth < 0 || depth > 8) throw new UsageError(`pattern: --cut-depth is '${options['cut-depth']}'; give a whole number from 0 to 8`);
  const { Session } = loadSolver();
  const session = new Session();
  const id = loadMesh(session, positional[0]);
  // the job's user seams (garments[i].seams) are on its garments as loaded: each garment read too
  const garments = Array.isArray(jobFile?.garments) ? jobFile.garments : [];
  let seams = '';
  if (garments.some((g) => Array.isArray(g?.seams) && g.seams.length > 0)) {
    const ids = garments.map((g) => loadMesh(session, path.resolve(path.dirname(options.job), String(g.uri))));
    seams = JSON.stringify({ garments: ids, seams: garments.map((g) => g.seams ?? []) });
  }
  let result;
  try {
    result = JSON.parse(session.pattern(id, units, allowance, depth, seams));
  } catch (error) {
    // a bad seam is the job's: say which file
    if (seams && error instanceof Error && / seam \d+/.test(error.message)) error.message = `${options.job}: ${error.message}`;
    throw error;
  }
  const pdf = options.pdf ? session.pattern_pdf(id, units, allowance, depth, seams, paper) : undefined;
  writeAtomically(options.svg, result.svg);
  if (pdf) writeAtomically(options.pdf, pdf);
  if (options.report) writeAtomically(options.report, JSON.stringify(result.figures, null, 2));
  const f = result.figures;
  console.error(`pattern: ${f.panels.length} panels, ${f.seams.length} seams, sheet ${(100 * f.sheet_m[0]).toFixed(1)} x ${(100 * f.sheet_m[1]).toFixed(1)} cm -> ${options.svg}${pdf ? `, ${options.pdf} (${paper})` : ''}`);
}

/** Parses `--flag value` and `--switch` options; refuses unknown ones. */
function parseOptions(args, valued, switches) {
  const positional = [];
  const options = {};
  for (let i = 0; i < args.length; i++) {
    const a = args[i];
    if (valued.includes(a)) {
      if (i + 1 >= args.length || args[i + 1].startsWith('--')) throw new UsageError(`${a} needs a value`);
      options[a.slice(2)] = args[++i];
    } else if (switches.includes(a)) options[a.slice(2)] = true;
    else if (a.startsWith('--')) throw new UsageError(`unknown option ${a}`);
    else positional.push(a);
  }
  return { positional, options };
}

/** `--help` or `-h` among a verb's arguments. */
const wantsHelp = (args) => args.includes('--help') || args.includes('-h');

function help(verb) {
  if (verb === undefined) {
    let limits = '';
    try {
      limits = `\nlimits: ${meshLimits().text} (checked before a file is read)`;
    } catch {
      // the solver is not built: the usage alone
    }
    console.log(USAGE + limits);
  } else if (USAGES[verb]) console.log(`usage: ${USAGES[verb]}`);
  else throw new UsageError(`help: no command '${verb}' (${Object.keys(USAGES).join(', ')})`);
}

/** At most one of the named outputs may be `-`: standard output holds one file. */
function oneStandardOutput(options, names) {
  const dashes = names.filter((n) => options[n] === '-');
  if (dashes.length > 1) throw new UsageError(`only one output may be '-' (standard output); ${dashes.map((n) => `--${n}`).join(' and ')} both are`);
}

/** The version of the package this file came with (package.json beside bin/). */
function version() {
  return JSON.parse(fs.readFileSync(path.join(ROOT, 'package.json'), 'utf8')).version;
}

/**
 * Writes through a temporary file and a rename, so nothing half-written is left at `file`; `-` is
 * standard output. The temporary name holds the process and the thread (batch lanes share a pid).
 */
function writeAtomically(file, bytes) {
  if (file === '-') {
    process.stdout.write(bytes);
    return;
  }
  const temporary = `${file}.partial-${process.pid}-${threadId}`;
  try {
    fs.writeFileSync(temporary, bytes);
    fs.renameSync(temporary, file);
  } catch (error) {
    fs.rmSync(temporary, { force: true });
    throw new Error(`${file}: cannot write (${error.code ?? error.message})`);
  }
}

/** The size limit on the meshes a job names, before any is read (the solver refuses bad JSON itself). */
function checkJobFileSizes(text, folder) {
  let job;
  try {
    job = JSON.parse(text);
  } catch {
    return;
  }
  const uris = [job?.source_body?.uri, job?.target_body?.uri, ...(Array.isArray(job?.garments) ? job.garments.map((g) => g?.uri) : [])];
  for (const uri of uris) {
    if (typeof uri !== 'string' || /^[a-z]+:/i.test(uri)) continue;
    const file = path.resolve(folder, uri);
    if (fs.existsSync(file)) checkFileSize(file);
  }
}

let sharedTransferer = null;
/** This thread's `Transferer`: it keeps the last body pair's correspondence for the next job. */
function transferer() {
  const { Transferer } = loadSolver();
  sharedTransferer ??= new Transferer();
  return sharedTransferer;
}

/**
 * Runs one job file; writes `out`, then `report` and `deformedBody` when named. Returns `{cached}`:
 * whether this thread's Transferer reused the correspondence of the job before.
 */
/** A job file's text, or an error naming it. */
function readJobFile(jobFile) {
  try {
    return fs.readFileSync(jobFile, 'utf8');
  } catch (error) {
    throw new Error(`${jobFile}: cannot read the job file (${error.code === 'ENOENT' ? 'no such file' : error.code ?? error.message})`);
  }
}

/** The files a job names, relative to its folder: bytes, `undefined` for a missing file or a URL. */
function jobResolver(folder) {
  return (uri) => {
    if (/^[a-z]+:/i.test(uri)) return undefined; // URLs are for the browser
    try {
      return new Uint8Array(fs.readFileSync(path.resolve(folder, uri)));
    } catch (error) {
      if (error.code === 'ENOENT') return undefined; // said as missing
      throw new Error(error.code ?? error.message); // said as "could not be read (EACCES)"
    }
  };
}

function runJob(jobFile, { out, report, deformedBody, withBody, progress }) {
  const text = readJobFile(jobFile);
  const folder = path.dirname(path.resolve(jobFile));
  const resolve = jobResolver(folder);
  checkJobFileSizes(text, folder);
  const output = transferer().transfer(text, path.basename(jobFile), resolve, progress, Boolean(withBody));
  try {
    const reportText = output.report();
    writeAtomically(out, output.glb());
    if (report) writeAtomically(report, reportText);
    if (deformedBody) writeAtomically(deformedBody, output.deformed_body_glb());
    return { cached: JSON.parse(reportText).correspondence?.cached === true };
  } finally {
    output.free();
  }
}

/** `suggest JOB.json --out COMPLETE.job.json`: the job's left-out targets suggested (issue 17). */
function suggest(args) {
  if (wantsHelp(args)) return help('suggest');
  const { positional, options } = parseOptions(args, ['--out', '--report'], []);
  oneStandardOutput(options, ['out', 'report']);
  if (positional.length !== 1) throw new UsageError('suggest: name one job file');
  if (!options.out) throw new UsageError('suggest: --out COMPLETE.job.json is required');
  const jobFile = positional[0];
  const text = readJobFile(jobFile);
  const folder = path.dirname(path.resolve(jobFile));
  const resolve = jobResolver(folder);
  checkJobFileSizes(text, folder);
  const { suggest_job } = loadSolver();
  const { job: completedText, suggested } = JSON.parse(suggest_job(text, path.basename(jobFile), resolve));
  const job = JSON.parse(completedText);
  // mesh paths relative to the completed job's folder (URLs and data URIs stay)
  const outFolder = options.out === '-' ? process.cwd() : path.dirname(path.resolve(options.out));
  const moved = (uri) => (/^[a-z]+:/i.test(uri) || path.isAbsolute(uri) ? uri : path.relative(outFolder, path.resolve(folder, uri)).split(path.sep).join('/'));
  for (const ref of [job.source_body, job.target_body, ...job.garments]) ref.uri = moved(ref.uri);
  writeAtomically(options.out, `${JSON.stringify(job, null, 2)}\n`);
  if (options.report) writeAtomically(options.report, JSON.stringify(suggested, null, 2));
  console.error(suggested.summary);
}

function transfer(args) {
  if (wantsHelp(args)) return help('transfer');
  const { positional, options } = parseOptions(args, ['--out', '--report', '--deformed-body'], ['--with-body']);
  oneStandardOutput(options, ['out', 'report', 'deformed-body']);
  if (positional.length !== 1) throw new UsageError('transfer: name one job file');
  if (!options.out) throw new UsageError('transfer: --out OUT.glb is required');
  const started = Date.now();
  runJob(positional[0], {
    out: options.out,
    report: options.report,
    deformedBody: options['deformed-body'],
    withBody: options['with-body'],
    progress: (line) => console.error(`[${((Date.now() - started) / 1000).toFixed(1)} s] ${line}`),
  });
}

/** `batch`: the jobs grouped by body pair on long-lived worker lanes (bin/batch.mjs). */
async function batch(args) {
  if (wantsHelp(args)) return help('batch');
  const { positional, options } = parseOptions(args, ['--out-dir', '--threads', '--timeout', '--progress', '--summary', '--shard'], ['--with-body', '--resume', '--no-reuse']);
  if (positional.length === 0) throw new UsageError('batch: name at least one job file');
  if (!options['out-dir']) throw new UsageError('batch: --out-dir DIR is required');
  if (options['out-dir'] === '-') throw new UsageError("batch: --out-dir is a folder; '-' (standard output) is for one file");
  const progressMode = options.progress ?? 'text';
  if (!['text', 'json'].includes(progressMode)) throw new UsageError(`batch: --progress is '${progressMode}'; give text or json`);
  if (progressMode === 'json' && options.summary === '-') throw new UsageError("batch: --progress json and --summary - both write standard output; give the summary a file");
  let shard, timeoutS;
  try {
    shard = parseShard(options.shard);
    timeoutS = parseTimeout(options.timeout);
  } catch (error) {
    throw new UsageError(`batch: ${error.message}`);
  }
  const threadsGiven = options.threads !== undefined;
  const threads = threadsGiven ? Number(options.threads) : (os.availableParallelism?.() ?? os.cpus().length);
  if (!Number.isInteger(threads) || threads < 1) throw new UsageError(`batch: --threads is '${options.threads}'; give a whole number >= 1`);
  if (!fs.existsSync(solverEntry())) loadSolver(); // says how to build it, before any worker starts
  const reuse = !options['no-reuse'];
  const withBody = Boolean(options['with-body']);
  const outDir = options['out-dir'];
  fs.mkdirSync(outDir, { recursive: true });
  if (options.summary && options.summary !== '-' && !fs.existsSync(path.dirname(path.resolve(options.summary)))) {
    throw new Error(`${options.summary}: cannot write the summary (no folder ${path.dirname(options.summary)})`);
  }

  const allGroups = planBatch(positional, outDir);
  let groups = shard ? shardOf(allGroups, shard) : allGroups;
  for (const job of groups.flatMap((g) => g.jobs)) job.withBody = withBody;
  const started = performance.now();
  const jobs = groups.flatMap((g) => g.jobs);
  const skipped = new Set(options.resume ? jobs.filter(outputsComplete) : []);
  groups = groups.map((g) => ({ ...g, jobs: g.jobs.filter((j) => !skipped.has(j)) })).filter((g) => g.jobs.length);
  // without reuse a job's group buys nothing, and every job may take any lane (the old way)
  const lanesOf = reuse ? groups : groups.flatMap((g) => g.jobs.map((job, k) => ({ index: g.index + k / g.jobs.length, jobs: [job] })));

  const total = jobs.length;
  let done = skipped.size;
  const seconds = () => Number(((performance.now() - started) / 1000).toFixed(3));
  const emit = (record) => {
    if (progressMode === 'json') process.stdout.write(`${JSON.stringify({ ...record, done, total, t: seconds() })}\n`);
  };
  for (const job of skipped) {
    emit({ event: 'job', job: job.jobFile, status: 'skipped', out: job.out, report: job.report });
    if (progressMode === 'text') console.error(`skipped (complete): ${job.jobFile} -> ${job.out}`);
  }
  const results = await runLanes(lanesOf, {
    lanes: threads,
    script: fileURLToPath(import.meta.url),
    workerOptions: { workerData: { lane: true } },
    timeoutS,
    reuse,
    onEvent: ({ type, job, line, result }) => {
      if (type === 'start') emit({ event: 'job', job: job.jobFile, status: 'running' });
      else if (type === 'progress') emit({ event: 'stage', job: job.jobFile, ...stageOf(line), message: line });
      else if (type === 'result') {
        done++;
        emit({ event: 'job', job: job.jobFile, status: result.status, out: job.out, report: job.report, seconds: Number(result.seconds.toFixed(3)), correspondence_cached: result.cached ?? null, ...(result.error ? { error: result.error } : {}) });
        if (result.status === 'ok') {
          if (progressMode === 'text') console.error(`done: ${job.jobFile} -> ${job.out} (${result.seconds.toFixed(1)} s${result.cached ? ', correspondence reused' : ''})`);
        } else console.error(`garment-transfer: ${result.error}`);
      }
    },
  });

  const byJob = new Map(results.map((r) => [r.job, r.result]));
  const groupOf = new Map(allGroups.flatMap((g) => g.jobs.map((j) => [j.jobFile, g.index])));
  const rows = jobs.map((job) => {
    const result = skipped.has(job) ? { status: 'skipped' } : byJob.get(job);
    return {
      job: job.jobFile,
      body_pair: groupOf.get(job.jobFile),
      status: result.status,
      out: job.out,
      report: job.report,
      seconds: result.seconds === undefined ? null : Number(result.seconds.toFixed(3)),
      correspondence_cached: result.cached ?? null,
      ...(result.error ? { error: result.error } : {}),
    };
  });
  const count = (status) => rows.filter((r) => r.status === status).length;
  const summary = {
    version: 1,
    shard: shard ? `${shard.index}/${shard.count}` : null,
    reuse,
    lanes: Math.max(1, Math.min(threads, lanesOf.length)),
    body_pairs: new Set(rows.map((r) => r.body_pair)).size,
    correspondences_computed: rows.filter((r) => r.status === 'ok' && r.correspondence_cached === false).length,
    totals: { jobs: rows.length, ok: count('ok'), failed: count('failed'), timed_out: count('timeout'), skipped: count('skipped'), seconds: seconds() },
    jobs: rows,
  };
  if (options.summary) writeAtomically(options.summary, options.summary === '-' ? `${JSON.stringify(summary)}\n` : `${JSON.stringify(summary, null, 2)}\n`);
  const failed = summary.totals.failed + summary.totals.timed_out;
  if (failed) throw new Error(`${failed} of ${rows.length} jobs failed`);
}

// A batch lane: loads the solver once, then runs the jobs it is sent on this thread's Transferer.
if (!isMainThread && workerData?.lane) {
  try {
    transferer();
    parentPort.postMessage({ type: 'ready' });
  } catch (error) {
    parentPort.postMessage({ type: 'failed', error: error.message });
  }
  parentPort.on('message', (job) => {
    try {
      const progress = (line) => parentPort.postMessage({ type: 'progress', line });
      const { cached } = runJob(job.jobFile, { out: job.out, report: job.report, withBody: job.withBody, progress });
      parentPort.postMessage({ type: 'result', cached });
    } catch (error) {
      // the job's path where the message does not name the job (a solver failure names no file)
      const message = error.message.includes(path.basename(job.jobFile)) ? error.message : `${job.jobFile}: ${error.message}`;
      parentPort.postMessage({ type: 'result', error: message, kind: error?.kind });
    }
  });
}

export async function main(argv) {
  const [command, ...rest] = argv;
  try {
    switch (command) {
      case 'batch':
        await batch(rest);
        return 0;
      case 'inspect':
        inspect(rest);
        return 0;
      case 'transfer':
        transfer(rest);
        return 0;
      case 'pattern':
        pattern(rest);
        return 0;
      case 'suggest':
        suggest(rest);
        return 0;
      case '--version':
        if (rest.length) throw new UsageError(`--version takes no arguments (got ${rest[0]})`);
        console.log(version());
        return 0;
      case 'help':
      case '--help':
      case '-h':
        help(rest[0]);
        return 0;
      default:
        throw new UsageError(command ? `unknown command '${command}'` : 'name a command');
    }
  } catch (error) {
    if (error instanceof UsageError) {
      // a verb's mistake names the verb and shows the verb's usage
      const verb = Object.hasOwn(USAGES, command) ? command : undefined;
      const message = verb && !error.message.startsWith(`${verb}:`) ? `${verb}: ${error.message}` : error.message;
      console.error(`garment-transfer: ${message}\n${verb ? `usage: ${USAGES[verb]}` : USAGE}`);
      return 2;
    }
    console.error(`garment-transfer: ${error.message}`);
    return error?.kind !== undefined && error.kind !== 'input' ? 3 : 1;
  }
}

if (isMainThread && process.argv[1] && fs.realpathSync(process.argv[1]) === fileURLToPath(import.meta.url)) {
  main(process.argv.slice(2)).then((code) => {
    process.exitCode = code;
  });
}
