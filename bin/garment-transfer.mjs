#!/usr/bin/env node
// garment-transfer command line: the same wasm solver as the browser app, on files.
//
//   garment-transfer inspect FILE [--json]    a mesh's figures (welded vertices, triangles, parts, openings...)
//   garment-transfer help                     this text
//
// Exit status: 0 on success; 1 with one line on standard error for bad input; 2 for bad usage.

import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const USAGE = `usage:
  garment-transfer inspect FILE [--json]   print a mesh's figures (.obj, .glb, .gltf)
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
    bytes = fs.readFileSync(file);
  } catch (error) {
    throw new Error(`${file}: cannot read the file (${error.code === 'ENOENT' ? 'no such file' : error.code ?? error.message})`);
  }
  return session.load_mesh(path.basename(file), new Uint8Array(bytes), sideFileResolver(file));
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

export function main(argv) {
  const [command, ...rest] = argv;
  try {
    switch (command) {
      case 'inspect':
        inspect(rest);
        return 0;
      case 'help':
      case '--help':
      case '-h':
        console.log(USAGE);
        return 0;
      default:
        throw new UsageError(command ? `unknown command '${command}'` : 'name a command');
    }
  } catch (error) {
    if (error instanceof UsageError) {
      console.error(`garment-transfer: ${error.message}\n${USAGE}`);
      return 2;
    }
    console.error(`garment-transfer: ${error.message}`);
    return 1;
  }
}

if (process.argv[1] && fs.realpathSync(process.argv[1]) === fileURLToPath(import.meta.url)) {
  process.exitCode = main(process.argv.slice(2));
}
