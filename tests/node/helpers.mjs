// Shared helpers for the Node tests of the wasm package and the command line.
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

export const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
export const ASSETS = path.join(ROOT, 'public', 'assets');
export const asset = (relative) => path.join(ASSETS, relative);

/** The Node build of the solver (built by `node scripts/setup.mjs --all`). */
export function solver() {
  return createRequire(import.meta.url)(path.join(ROOT, 'solver-wasm', 'pkg-node', 'garment_solver.js'));
}

/** Runs the command line; returns { status, stdout, stderr }. */
export function cli(...args) {
  const result = spawnSync(process.execPath, [path.join(ROOT, 'bin', 'garment-transfer.mjs'), ...args], { encoding: 'utf8' });
  return { status: result.status, stdout: result.stdout, stderr: result.stderr };
}

export const readBytes = (file) => new Uint8Array(fs.readFileSync(file));
