#!/usr/bin/env node
// garment-transfer command line: the same wasm solver as the browser app, on files.
//
//   garment-transfer inspect FILE [--json]    a mesh's figures (welded vertices, triangles, parts, openings...)
//   garment-transfer transfer JOB.json --out OUT.glb [--report REPORT.json] [--with-body] [--deformed-body BODY.glb]
//   garment-transfer batch JOB... --out-dir DIR [--with-body] [--threads N]   many jobs on worker threads
//   garment-transfer help                     this text
//
// Exit status: 0 on success; 1 with one line on standard error for bad input; 2 for bad usage; 3 when
// the solver itself failed (a solve that did not converge, a NaN, an internal error: the core's
// error `kind` is not `input`), which is not the user's input to fix.

import fs from 'node:fs';
import path from 'node:path';
import os from 'node:os';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';
import { Worker, isMainThread, parentPort, workerData } from 'node:worker_threads';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const USAGE = `usage:
  garment-transfer inspect FILE [--json]   print a mesh's figures (.obj, .glb, .gltf)
  garment-transfer transfer JOB.json --out OUT.glb [--report REPORT.json] [--with-body] [--deformed-body BODY.glb]
  garment-transfer batch JOB.json... --out-dir DIR [--with-body] [--threads N]
  garment-transfer pattern OUT.glb --svg PATTERN.svg [--pdf PATTERN.pdf] [--paper a4|letter] [--job JOB.json]
                           [--units M] [--allowance M] [--cut-depth N] [--report FIGURES.json]
                                           the garment of OUT.glb (written without --with-body) as sewing
                                           pattern panels on one SVG sheet, and tiled on pages in a PDF;
                                           M: metres per model unit (or the job's options.units), the
                                           seam allowance in metres (default 0.01); N: cut a panel that
                                           flattens badly in two, up to N times (default 0)
  garment-transfer help`;

class UsageError extends Error {}

/** Loads the Node build of the solver, or says how to make it. */
function loadSolver() {
  const entry = path.join(ROOT, 'solver-wasm', 'pkg-node', 'garment_solver.js');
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
  const { positional, options } = parseOptions(args, ['--svg', '--pdf', '--paper', '--job', '--units', '--allowance', '--cut-depth', '--report'], []);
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
  if (units === undefined && options.job) {
    let job;
    try {
      job = JSON.parse(fs.readFileSync(options.job, 'utf8'));
    } catch (error) {
      throw new Error(`${options.job}: cannot read the job (${error.code ?? error.message})`);
    }
    units = job?.options?.units;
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
  const result = JSON.parse(session.pattern(id, units, allowance, depth));
  const pdf = options.pdf ? session.pattern_pdf(id, units, allowance, depth, paper) : undefined;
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
      if (i + 1 >= args.length || args[i + 1].startsWith('--')) throw new UsageError(`${a} needs a file name`);
      options[a.slice(2)] = args[++i];
    } else if (switches.includes(a)) options[a.slice(2)] = true;
    else if (a.startsWith('--')) throw new UsageError(`unknown option ${a}`);
    else positional.push(a);
  }
  return { positional, options };
}

/** Writes through a temporary file and a rename, so nothing half-written is left at `file`. */
function writeAtomically(file, bytes) {
  const temporary = `${file}.partial-${process.pid}`;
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

/** Runs one job file; writes `out`, and `report` / `deformedBody` when named. */
function runJob(jobFile, { out, report, deformedBody, withBody, progress }) {
  let text;
  try {
    text = fs.readFileSync(jobFile, 'utf8');
  } catch (error) {
    throw new Error(`${jobFile}: cannot read the job file (${error.code === 'ENOENT' ? 'no such file' : error.code ?? error.message})`);
  }
  const folder = path.dirname(path.resolve(jobFile));
  const resolve = (uri) => {
    if (/^[a-z]+:/i.test(uri)) return undefined; // URLs are for the browser
    try {
      return new Uint8Array(fs.readFileSync(path.resolve(folder, uri)));
    } catch {
      return undefined;
    }
  };
  checkJobFileSizes(text, folder);
  const { transfer_job } = loadSolver();
  const output = transfer_job(text, path.basename(jobFile), resolve, progress, Boolean(withBody));
  try {
    writeAtomically(out, output.glb());
    if (report) writeAtomically(report, output.report());
    if (deformedBody) writeAtomically(deformedBody, output.deformed_body_glb());
  } finally {
    output.free();
  }
}

function transfer(args) {
  const { positional, options } = parseOptions(args, ['--out', '--report', '--deformed-body'], ['--with-body']);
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

/** `batch`: each job on a worker thread (one wasm instance each), at most `--threads` at once. */
async function batch(args) {
  const { positional, options } = parseOptions(args, ['--out-dir', '--threads'], ['--with-body']);
  if (positional.length === 0) throw new UsageError('batch: name at least one job file');
  if (!options['out-dir']) throw new UsageError('batch: --out-dir DIR is required');
  const threads = options.threads ? Number(options.threads) : Math.max(1, Math.min(positional.length, os.availableParallelism?.() ?? os.cpus().length));
  if (!Number.isInteger(threads) || threads < 1) throw new UsageError('batch: --threads needs a positive whole number');
  fs.mkdirSync(options['out-dir'], { recursive: true });
  const queue = positional.map((jobFile) => {
    const stem = path.basename(jobFile).replace(/\.job\.json$|\.json$/, '');
    return { jobFile, out: path.join(options['out-dir'], `${stem}.glb`), report: path.join(options['out-dir'], `${stem}.report.json`), withBody: Boolean(options['with-body']) };
  });
  let failed = 0;
  const runOne = (job) =>
    new Promise((resolve) => {
      const worker = new Worker(fileURLToPath(import.meta.url), { workerData: job });
      let settled = false;
      const finish = (error) => {
        if (settled) return;
        settled = true;
        if (error) {
          failed++;
          console.error(`garment-transfer: ${error}`);
        } else console.error(`done: ${job.jobFile} -> ${job.out}`);
        resolve();
      };
      worker.on('message', (m) => finish(m.error));
      worker.on('error', (e) => finish(`${job.jobFile}: ${e.message}`));
      worker.on('exit', (code) => finish(code === 0 ? null : `${job.jobFile}: the worker stopped (exit ${code})`));
    });
  const lanes = Array.from({ length: Math.min(threads, queue.length) }, async () => {
    while (queue.length) await runOne(queue.shift());
  });
  await Promise.all(lanes);
  if (failed) throw new Error(`${failed} of ${positional.length} jobs failed`);
}

if (!isMainThread && workerData?.jobFile) {
  try {
    runJob(workerData.jobFile, { ...workerData, progress: undefined });
    parentPort.postMessage({});
  } catch (error) {
    parentPort.postMessage({ error: error.message });
  }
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
      case 'help':
      case '--help':
      case '-h': {
        let limits = '';
        try {
          limits = `\nlimits: ${meshLimits().text} (checked before a file is read)`;
        } catch {
          // the solver is not built: the usage alone
        }
        console.log(USAGE + limits);
        return 0;
      }
      default:
        throw new UsageError(command ? `unknown command '${command}'` : 'name a command');
    }
  } catch (error) {
    if (error instanceof UsageError) {
      console.error(`garment-transfer: ${error.message}\n${USAGE}`);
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
