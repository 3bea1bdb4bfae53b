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

/**
 * The Node test build of the solver: the shipped one plus the features bench and debug-faults (the
 * fault hook `debug_panic`), built by `node scripts/setup.mjs --test`; never the command line's.
 */
export function testSolver() {
  return createRequire(import.meta.url)(path.join(ROOT, 'solver-wasm', 'pkg-node-test', 'garment_solver.js'));
}

/** A command line run that takes longer than this is a hang: it fails the test instead of CI. */
const CLI_TIMEOUT_MS = 5 * 60 * 1000;

/** Runs the command line; returns { status, stdout, stderr } (status null after a timeout). */
export function cli(...args) {
  const result = spawnSync(process.execPath, [path.join(ROOT, 'bin', 'garment-transfer.mjs'), ...args], { encoding: 'utf8', timeout: CLI_TIMEOUT_MS });
  const stderr = result.error?.code === 'ETIMEDOUT' ? `${result.stderr}\ntimed out after ${CLI_TIMEOUT_MS / 1000} s` : result.stderr;
  return { status: result.status, stdout: result.stdout, stderr };
}

export const readBytes = (file) => new Uint8Array(fs.readFileSync(file));
