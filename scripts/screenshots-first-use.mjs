// Screenshots of what issue 23 fixed, as a new user meets it: `node scripts/screenshots-first-use.mjs
// OUT_DIR TAG` writes OUT_DIR/issue23-<item>-TAG.png for this checkout (run it from a checkout of the
// build before the fix with TAG "before", and here with "after"; docs/screenshots/ holds both).
// Each step uses only what both builds have (the Demo menu, Transfer, drops), so it runs on either.
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { dropFiles, launchBrowser, openApp, repoDir, startVite } from '../tests/e2e/harness.mjs';

const [outDir, tag] = process.argv.slice(2);
if (!outDir || !tag) throw new Error('usage: node scripts/screenshots-first-use.mjs OUT_DIR TAG');
mkdirSync(outDir, { recursive: true });

const vite = await startVite();
const browser = await launchBrowser();
const shoot = async (page, name) => writeFileSync(join(outDir, `issue23-${name}-${tag}.png`), await page.screenshot({ scale: 'css' }));
const ready = (page) => page.waitForFunction(() => document.body.dataset.ready !== 'false', null, { timeout: 120_000 });
const transferred = (page) => page.waitForFunction(() => !['running', 'idle'].includes(document.body.dataset.transfer), null, { timeout: 180_000 });
const settle = (page) => page.waitForTimeout(1500);
const fox = readFileSync(join(repoDir, 'public/assets/quadrupeds/fox/Fox.glb'));
try {
  // 1: the cow transferred, then the fox demo picked: is Result ↓ still offered?
  let { page } = await openApp(browser.context, `${vite.url}?preset=cow`);
  await page.click('#transfer');
  await transferred(page);
  await page.selectOption('#preset-select', 'fox');
  await settle(page);
  await ready(page);
  await page.locator('#export-result').hover({ force: true });
  await shoot(page, '1-download-after-switch');
  // 2: the fox demo as it opens: its markers and loops (or none)
  await page.mouse.move(0, 400);
  await shoot(page, '2-fox-demo');
  await page.close();

  // 4: the cow's result as drawn (the download's print: two or three big cells on the cow)
  ({ page } = await openApp(browser.context, `${vite.url}?preset=cow`));
  await page.click('#transfer');
  await transferred(page);
  await settle(page);
  await shoot(page, '4-print-preview');
  await page.close();

  // 3: a new target (the fox) dropped on the cow demo's markers; then Transfer
  ({ page } = await openApp(browser.context, `${vite.url}?preset=cow`));
  await dropFiles(page, '#side-target', { 'Fox.glb': fox });
  await page.waitForFunction(() => JSON.parse(window.garmentApp.jobJson()).target_body.uri === 'Fox.glb', null, { timeout: 60_000 });
  await ready(page);
  await settle(page);
  await shoot(page, '3-new-target');
  await page.click('#transfer');
  await transferred(page);
  await shoot(page, '3-transfer-error');
  await page.close();

  // 5: a job file dropped (the status line), then the progress during a transfer with the panel scrolled
  ({ page } = await openApp(browser.context, `${vite.url}?preset=cow`));
  await dropFiles(page, 'main', { 'fox.job.json': readFileSync(join(repoDir, 'public/presets/shirt-human-to-fox.job.json')) });
  await page.waitForFunction(() => /Fox\.glb$/.test(JSON.parse(window.garmentApp.jobJson()).target_body.uri), null, { timeout: 60_000 });
  await ready(page);
  await settle(page);
  await shoot(page, '5-status-after-job-drop');
  await dropFiles(page, '#side-target', { 'half.glb': fox.subarray(0, fox.length / 2) });
  await page.waitForFunction(() => /half\.glb/.test(document.querySelector('#errors').textContent), null, { timeout: 60_000 });
  await settle(page);
  await shoot(page, '5-truncated-drop');
  await page.click('.errors .error button');
  await page.click('#transfer');
  await page.waitForSelector('#stages .stage[data-stage="correspondence"][data-state="running"]', { timeout: 60_000 });
  await shoot(page, '5-progress-during-transfer');
  await transferred(page);
  await page.close();
} finally {
  await browser.close();
  await vite.stop();
}
