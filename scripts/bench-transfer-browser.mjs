#!/usr/bin/env node
// scripts/bench-transfer-browser.mjs: the main thread's long tasks during a transfer in the browser
// app (issue 24; the e2e suite once bounded them at 100 ms, a figure that belongs here). Opens the
// cow preset on the Vite dev server (as the e2e suite does) in headless Chromium (SwiftShader: no
// GPU), runs Transfer `runs` times, each in a fresh page, and reports the long tasks (the browser's
// PerformanceObserver 'longtask': main-thread tasks of 50 ms or more) between the click and
// `body[data-transfer=done]`: how many, the longest, their sum, and which part of the run they fell
// in (while the worker solves, or while the page shows the result: the app's marks transfer:received,
// transfer:shown, transfer:drawn). Prints figures only; never passes or fails on them.
//
//   node scripts/bench-transfer-browser.mjs [--runs N]      (also a section of `npm run bench`)
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { launchBrowser, openApp, startVite } from '../tests/e2e/harness.mjs';

const median = (values) => [...values].sort((a, b) => a - b)[Math.floor(values.length / 2)];

/** One transfer of the cow preset in a fresh page: its long tasks and marks, in ms from the click. */
async function oneTransfer(context, url) {
  const { page, ready, errors } = await openApp(context, `${url}?preset=cow`);
  try {
    if (ready !== 'true') throw new Error(`the app did not get ready: ${errors}`);
    await page.evaluate(() => {
      window.__bench = { longTasks: [], clicked: null, finished: null };
      new PerformanceObserver((list) => {
        for (const entry of list.getEntries()) window.__bench.longTasks.push({ start: entry.startTime, duration: entry.duration });
      }).observe({ type: 'longtask' });
      new MutationObserver(() => {
        if (document.body.dataset.transfer !== 'running' && window.__bench.finished === null) window.__bench.finished = performance.now();
      }).observe(document.body, { attributes: true, attributeFilter: ['data-transfer'] });
      window.__bench.clicked = performance.now();
      document.querySelector('#transfer').click();
    });
    await page.waitForFunction(() => window.__bench.finished !== null, null, { timeout: 300_000 });
    const state = await page.evaluate(() => document.body.dataset.transfer);
    if (state !== 'done') throw new Error(`the transfer ended ${state}: ${await page.locator('#errors').innerText()}`);
    return await page.evaluate(() => {
      const { longTasks, clicked, finished } = window.__bench;
      const mark = (name) => {
        const entries = performance.getEntriesByName(name).filter((e) => e.startTime >= clicked);
        return entries.length ? entries[entries.length - 1].startTime - clicked : null;
      };
      const tasks = longTasks.filter((t) => t.start + t.duration >= clicked && t.start <= finished).map((t) => ({ start: t.start - clicked, duration: t.duration }));
      return { total: finished - clicked, received: mark('transfer:received'), shown: mark('transfer:shown'), drawn: mark('transfer:drawn'), tasks };
    });
  } finally {
    await page.close();
  }
}

/** `runs` transfers of the cow preset in the app: per run, the transfer's time and its main-thread long tasks. */
export async function benchTransferBrowser(runs = 3) {
  const vite = await startVite();
  const browser = await launchBrowser();
  try {
    const samples = [];
    for (let run = 0; run < runs; run++) {
      const r = await oneTransfer(browser.context, vite.url);
      const during = (from, to) => r.tasks.filter((t) => t.start >= (from ?? -Infinity) && t.start < (to ?? Infinity));
      const solving = during(null, r.received);
      const showing = during(r.received, null);
      const max = (tasks) => (tasks.length ? Math.max(...tasks.map((t) => t.duration)) : 0);
      const sum = (tasks) => tasks.reduce((s, t) => s + t.duration, 0);
      samples.push({
        total: r.total,
        solve: r.received,
        show: r.received == null ? null : r.total - r.received,
        count: r.tasks.length,
        max: max(r.tasks),
        sum: sum(r.tasks),
        solvingCount: solving.length,
        solvingMax: max(solving),
        showingCount: showing.length,
        showingMax: max(showing),
        durations: r.tasks.map((t) => Math.round(t.duration)),
      });
    }
    const pick = (key) => median(samples.map((s) => s[key] ?? 0));
    const keys = ['total', 'solve', 'show', 'count', 'max', 'sum', 'solvingCount', 'solvingMax', 'showingCount', 'showingMax'];
    return { runs, ...Object.fromEntries(keys.map((k) => [k, pick(k)])), samples };
  } finally {
    await browser.close();
    await vite.stop();
  }
}

export function printTransferBrowser(r) {
  const ms = (x) => (x == null ? '-' : `${x.toFixed(0)} ms`);
  console.log(`== transfer in the browser app: the main thread's long tasks (>= 50 ms), cow preset, Vite dev server, headless Chromium (SwiftShader), median of ${r.runs} ==`);
  console.log(`  transfer (click -> done) ${ms(r.total)}: the worker solving ${ms(r.solve)}, the page showing the result ${ms(r.show)}`);
  console.log(`  long tasks during the transfer: count ${r.count}, longest ${ms(r.max)}, sum ${ms(r.sum)}`);
  console.log(`    while the worker solves: count ${r.solvingCount}, longest ${ms(r.solvingMax)}; while the page shows the result: count ${r.showingCount}, longest ${ms(r.showingMax)}`);
  console.log(`  runs (longest / count / transfer): ${r.samples.map((s) => `${ms(s.max)} / ${s.count} / ${ms(s.total)}`).join(', ')}; every long task: ${r.samples.map((s) => `[${s.durations.join(', ')}]`).join(' ')}\n`);
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const at = process.argv.indexOf('--runs');
  const runs = at >= 0 ? Number(process.argv[at + 1]) : 3;
  if (!Number.isInteger(runs) || runs < 1) {
    console.error('bench-transfer-browser: --runs needs a positive whole number');
    process.exit(2);
  }
  printTransferBrowser(await benchTransferBrowser(runs));
}
