#!/usr/bin/env node
// scripts/bench-large-browser.mjs: the whole transfer onto a 1M-triangle target in the browser app
// (issue 7), headless Chromium against the Vite dev server, with the wasm memory of each stage. Not
// part of the test suite (a few minutes on 2 cores); `node scripts/bench-large-browser.mjs`.
//
// What it does, as a user would: opens the app, drops the female preset's job (shirt and trousers;
// its target makehuman_female), then drops makehuman_female Loop-subdivided to 1.77M triangles (made
// here, never stored: scripts/large-mesh.mjs) on the target side, and runs Transfer. Memory: the
// transfer worker posts the solver's `memory_stats` with each progress line (the heap's peak during
// the stage, what it holds at the end, the wasm linear memory); the session worker, which holds the
// meshes shown, is read once the target is loaded. Writes docs/gpu/large-target.png.
//
//   node scripts/bench-large-browser.mjs [--target female|base] [--triangles N] [--json FILE] [--screenshot PNG]

import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { launchBrowser, openApp, startVite } from '../tests/e2e/harness.mjs';
import { makeLargeTarget, printStages } from './bench-large.mjs';
import { largeJob } from './large-mesh.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const MiB = 2 ** 20;
const args = process.argv.slice(2);
const arg = (name, fallback) => { const k = args.indexOf(name); return k >= 0 ? args[k + 1] : fallback; };
const target = arg('--target', 'female');
const triangles = Number(arg('--triangles', '1000000'));
const FILE = `${target}-large.obj`;

const made = makeLargeTarget(target, triangles);
// the job as the page names files: preset URIs relative to the page, the large target by file name
const job = largeJob(ROOT, target);
for (const ref of [job.source_body, ...job.garments]) ref.uri = ref.uri.replace(/^\.\.\//, '');
const firstJob = { ...job, target_body: { uri: target === 'base' ? 'assets/human/makehuman_base.obj' : 'assets/human/makehuman_female.obj' } };

const vite = await startVite();
const browser = await launchBrowser();
let failed = false;
try {
  // every progress message of the transfer worker, with its heap figures
  await browser.context.addInitScript(() => {
    window.__progress = [];
    const Native = window.Worker;
    window.Worker = class extends Native {
      constructor(...rest) {
        super(...rest);
        this.addEventListener('message', (event) => {
          const data = event.data;
          if (data && data.type === 'progress' && data.memory) window.__progress.push({ line: data.line, atMs: data.atMs, memory: data.memory });
        });
      }
    };
  });
  await browser.context.route('**/__large/*', (route) => route.fulfill({ status: 200, contentType: 'text/plain', body: Buffer.from(made.bytes) }));
  const { page, ready, errors } = await openApp(browser.context, vite.url);
  if (ready !== 'true') throw new Error(`the app did not get ready: ${errors}`);
  const drop = (name, text, url) =>
    page.evaluate(
      async ({ name, text, url }) => {
        const bytes = url ? new Uint8Array(await (await fetch(url)).arrayBuffer()) : new TextEncoder().encode(text);
        const transfer = new DataTransfer();
        transfer.items.add(new File([bytes], name));
        const side = document.querySelector('#side-target');
        for (const type of ['dragenter', 'dragover', 'drop']) side.dispatchEvent(new DragEvent(type, { bubbles: true, cancelable: true, dataTransfer: transfer }));
      },
      { name, text, url },
    );
  const settled = () => page.waitForFunction(() => document.body.dataset.ready === 'true', null, { timeout: 600_000 });
  await drop('large.job.json', JSON.stringify(firstJob));
  await page.waitForTimeout(200);
  await settled();
  let started = performance.now();
  await drop(FILE, null, `${vite.url}__large/${FILE}`);
  await page.waitForFunction((stem) => document.querySelector(`[data-testid="figures-target"] [data-mesh="${stem}"]`) !== null, FILE.replace(/\.obj$/, ''), { timeout: 600_000 });
  await settled();
  // the loops on the large target are measured once it shows
  await page.waitForFunction(() => [...document.querySelectorAll('#loop-list td[data-length="target"]')].every((cell) => /\d|error/.test(cell.textContent)), null, { timeout: 600_000 });
  const loadMs = performance.now() - started;
  const figures = await page.locator('[data-testid="figures-target"]').innerText();
  const loopCells = await page.locator('#loop-list td[data-length="target"]').allInnerTexts();
  const pageErrors = await page.locator('#errors').innerText();
  // the session worker's heap (it holds both sides' meshes, render buffers and the loop editors)
  const session = page.workers().find((w) => !w.url().includes('transfer'));
  const sessionHeap = session
    ? await session.evaluate(async () => {
        // the same module URL as the worker's own import, so the same wasm instance
        const source = await (await fetch(self.location.href)).text();
        const specifier = source.match(/["']([^"']*garment_solver\.js[^"']*)["']/)?.[1];
        if (!specifier) return { error: 'the worker names no garment_solver.js' };
        const core = await import(new URL(specifier, self.location.href).href);
        return JSON.parse(core.memory_stats(false));
      }).catch((e) => ({ error: e.message }))
    : { error: `no session worker among ${page.workers().map((w) => w.url()).join(', ')}` };

  started = performance.now();
  await page.click('#transfer');
  await page.waitForFunction(() => document.body.dataset.transfer !== 'running', null, { timeout: 1_200_000 });
  const transferMs = performance.now() - started;
  const state = await page.evaluate(() => document.body.dataset.transfer);
  const progress = await page.evaluate(() => window.__progress);
  const shown = await page.evaluate(() => window.garmentApp.app.lastResult?.report ?? null);
  const report = typeof shown === 'string' ? JSON.parse(shown) : shown;
  const shot = path.resolve(arg('--screenshot', path.join(ROOT, 'docs', 'gpu', 'large-target.png')));
  fs.mkdirSync(path.dirname(shot), { recursive: true });
  await page.screenshot({ path: shot });

  console.log(`== the app in headless Chromium: ${made.triangles.toLocaleString('en-US')}-triangle target (${target} Loop-subdivided ${made.levels}x, OBJ ${(made.bytes.length / 1e6).toFixed(1)} MB), shirt and trousers ==`);
  console.log(`  drop to shown, loops measured: ${(loadMs / 1000).toFixed(1)} s; target figures: ${figures.replace(/\s+/g, ' ').slice(0, 160)}`);
  console.log(`  target loop lengths: ${loopCells.join(', ')}${pageErrors ? `; page errors: ${pageErrors}` : ''}`);
  if (sessionHeap && !sessionHeap.error) console.log(`  session worker (both sides shown): heap ${(sessionHeap.live_bytes / MiB).toFixed(0)} MiB held, peak ${(sessionHeap.peak_bytes / MiB).toFixed(0)} MiB, linear memory ${(sessionHeap.linear_memory_bytes / MiB).toFixed(0)} MiB`);
  else console.log(`  session worker heap: not read (${sessionHeap.error})`);
  console.log(`  transfer: ${state} in ${(transferMs / 1000).toFixed(1)} s (click to result shown)${state === 'done' ? '' : `: ${await page.locator('#errors').innerText()}`}`);
  const stages = [];
  let previous = { line: 'load (fetch, read and weld the meshes)', atMs: 0 };
  for (const p of progress) {
    stages.push({ stage: previous.line, ms: p.atMs - previous.atMs, peak_mib: p.memory.peak_bytes / MiB, held_mib: p.memory.live_bytes / MiB, linear_mib: p.memory.linear_memory_bytes / MiB });
    previous = p;
  }
  if (stages.length > 0) {
    const peak = printStages(stages);
    console.log(`  transfer worker: heap peak ${peak.toFixed(0)} MiB, wasm linear memory ${stages.at(-1).linear_mib.toFixed(0)} MiB of wasm32's 4,096`);
  }
  if (report) {
    const c = report.correspondence;
    console.log(`  report: solver ${report.solver?.backend}; ${(report.metrics ?? []).map((g) => `${g.garment} penetration ${(100 * g.penetration_rate).toFixed(2)}%, edge stretch ${g.edge_stretch.toFixed(2)}`).join('; ')}; correspondence flipped ${(100 * c.flipped_triangles).toFixed(1)}%`);
  }
  const json = arg('--json');
  if (json) fs.writeFileSync(json, JSON.stringify({ target, triangles: made.triangles, loadMs, transferMs, state, sessionHeap, stages, timings_ms: report?.timings_ms }, null, 2));
  failed = state !== 'done';
} finally {
  await browser.close();
  await vite.stop();
}
process.exitCode = failed ? 1 : 0;
