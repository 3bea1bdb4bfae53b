#!/usr/bin/env node
// Startup benchmark (issue 6): time from navigation to an interactive demo, and what the page
// downloads. Builds the site (vite build), serves it on localhost from a plain static server, and
// opens it `runs` times in headless Chromium, each in a fresh profile (cold HTTP cache, cold wasm
// code cache), with the flags of the e2e tests (SwiftShader: no GPU here). "Interactive" is the app's
// own signal: both sides loaded and drawn once (`body[data-ready=true]`, mark `app:ready`), when a
// click places a marker. The page's marks split the time: script start, each side's meshes back
// from the solver worker, the first frame. The wasm's fetch + compile is timed alone in a blank
// page, as it happens inside the worker where the page's timeline cannot see it.
//
//   node scripts/bench-startup.mjs [--runs N]      (also section 5 of `npm run bench`)
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import zlib from 'node:zlib';
import { fileURLToPath } from 'node:url';
import { buildSite, launchBrowser, serveStatic } from '../tests/e2e/harness.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');

function walk(dir) {
  return fs.readdirSync(dir, { withFileTypes: true }).flatMap((entry) => {
    const full = path.join(dir, entry.name);
    return entry.isDirectory() ? walk(full) : [full];
  });
}

const median = (values) => [...values].sort((a, b) => a - b)[Math.floor(values.length / 2)];
const kib = (bytes) => `${(bytes / 1024).toFixed(0)} KiB`;

/** Medians of `runs` cold loads of the built app, and its gzip sizes. */
export async function benchStartup(runs = 3) {
  const outDir = fs.mkdtempSync(path.join(os.tmpdir(), 'garment-bench-site-'));
  let server;
  try {
    await buildSite(outDir);
    const files = walk(outDir);
    const sizeOf = (filter) =>
      files.filter(filter).reduce(
        (sum, file) => {
          const bytes = fs.readFileSync(file);
          return { raw: sum.raw + bytes.length, gzip: sum.gzip + zlib.gzipSync(bytes, { level: 9 }).length, count: sum.count + 1 };
        },
        { raw: 0, gzip: 0, count: 0 },
      );
    const wasm = sizeOf((f) => f.endsWith('.wasm'));
    const js = sizeOf((f) => f.endsWith('.js'));
    const css = sizeOf((f) => f.endsWith('.css'));
    const presetMeshes = ['human/makehuman_base.obj', 'garments/shirt.obj', 'quadrupeds/spot/spot.obj', 'quadrupeds/spot/spot.png'];
    const meshes = sizeOf((f) => presetMeshes.some((m) => f.endsWith(path.join('assets', m))));
    const wasmFile = path.relative(outDir, files.find((f) => f.endsWith('.wasm')) ?? '');

    server = await serveStatic(outDir, '/');
    const samples = [];
    for (let run = 0; run < runs; run++) {
      const browser = await launchBrowser();
      try {
        const page = await browser.context.newPage();
        await page.goto(`${server.url}?preset=cow`);
        await page.waitForFunction(() => document.body.dataset.ready !== 'false', null, { timeout: 120_000 });
        const ready = await page.evaluate(() => document.body.dataset.ready);
        if (ready !== 'true') throw new Error(`the app did not get ready: ${await page.locator('#errors').innerText()}`);
        const marks = await page.evaluate(() => {
          const at = (name) => performance.getEntriesByName(name)[0]?.startTime ?? null;
          const navigation = performance.getEntriesByType('navigation')[0];
          return {
            html: navigation?.responseEnd ?? null,
            script: at('app:script'),
            source: at('app:source-meshes'),
            target: at('app:target-meshes'),
            ready: at('app:ready'),
          };
        });
        // The wasm alone, in this cold profile's second page: fetch + compile, as the worker does.
        const wasmMs = await page.evaluate(async (url) => {
          const started = performance.now();
          await WebAssembly.compileStreaming(fetch(`${url}?cold=${Math.random()}`));
          return performance.now() - started;
        }, new URL(wasmFile, server.url).href);
        samples.push({ ...marks, wasmMs });
        await page.close();
      } finally {
        await browser.close();
      }
    }
    const pick = (key) => median(samples.map((s) => s[key]));
    return { runs, wasm, js, css, meshes, html: pick('html'), script: pick('script'), source: pick('source'), target: pick('target'), ready: pick('ready'), wasmMs: pick('wasmMs'), samples };
  } finally {
    await server?.stop();
    fs.rmSync(outDir, { recursive: true, force: true });
  }
}

export function printStartup(r) {
  const ms = (x) => (x == null ? '-' : `${x.toFixed(0)} ms`);
  console.log(`== startup: the built app on localhost, cow preset, headless Chromium (SwiftShader), cold profile, median of ${r.runs} ==`);
  console.log(`  navigation -> interactive demo (both sides drawn): ${ms(r.ready)}   [runs: ${r.samples.map((s) => ms(s.ready)).join(', ')}]`);
  console.log(`  html ${ms(r.html)}, app script running ${ms(r.script)}, source meshes back ${ms(r.source)}, target meshes back ${ms(r.target)}, first frames ${ms(r.ready)}`);
  const meshesWait = Math.max(r.source ?? 0, r.target ?? 0) - (r.script ?? 0);
  const framesWait = (r.ready ?? 0) - Math.max(r.source ?? 0, r.target ?? 0);
  console.log(`  split: before the app runs ${ms(r.script)}, solver start + mesh import ${ms(meshesWait)} (wasm fetch + compile alone: ${ms(r.wasmMs)}), geometry + first frames ${ms(framesWait)}`);
  console.log(`  sizes (gzip -9): wasm ${kib(r.wasm.gzip)} (${kib(r.wasm.raw)} raw), JS ${kib(r.js.gzip)} in ${r.js.count} files (${kib(r.js.raw)} raw), CSS ${kib(r.css.gzip)}; the preset's meshes and image ${kib(r.meshes.gzip)} (${kib(r.meshes.raw)} raw)\n`);
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const at = process.argv.indexOf('--runs');
  const runs = at >= 0 ? Number(process.argv[at + 1]) : 3;
  if (!Number.isInteger(runs) || runs < 1) {
    console.error('bench-startup: --runs needs a positive whole number');
    process.exit(2);
  }
  printStartup(await benchStartup(runs));
}
