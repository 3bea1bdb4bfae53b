// End to end: the app in headless Chromium against the Vite dev server (and, last, the production
// build served from a sub-path). The user's workflow (workflow.mjs) runs in the same suite; it writes
// docs/screenshots/ and docs/screenshot.png.
import assert from 'node:assert/strict';
import { mkdirSync, mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { after, before, describe, test } from 'node:test';
import {
  assertSolverPackageBuilt,
  buildSite,
  launchBrowser,
  openApp,
  repoDir,
  screenshotStats,
  serveStatic,
  startVite,
  viewportRects,
} from './harness.mjs';
import { workflowTests } from './workflow.mjs';

/** Each viewport must be drawn on: a good share of non-background pixels, and shading, not flat fill. */
async function assertViewportsDrawn(page, png) {
  const stats = await screenshotStats(page, png, await viewportRects(page));
  for (const [index, side] of ['source', 'target'].entries()) {
    const { coverage, distinctColours } = stats[index];
    assert.ok(coverage > 0.06, `${side} viewport: only ${(coverage * 100).toFixed(1)}% of pixels drawn on`);
    assert.ok(distinctColours > 100, `${side} viewport: only ${distinctColours} distinct colours`);
  }
  return stats;
}

async function figure(page, side, mesh, label) {
  return page.locator(`[data-testid="figures-${side}"] [data-mesh="${mesh}"] dd[data-figure="${label}"]`).innerText();
}

describe('the app on the dev server', { timeout: 300_000 }, () => {
  let vite;
  let browser;
  const env = {};

  before(async () => {
    assertSolverPackageBuilt();
    vite = await startVite();
    browser = await launchBrowser();
    Object.assign(env, { vite, browser });
  });

  after(async () => {
    await browser?.close();
    await vite?.stop();
  });

  test('shows the human with the shirt and the cow, lit and textured, with their figures', async () => {
    const { page, ready, errors, problems } = await openApp(browser.context, vite.url);
    assert.equal(ready, 'true', `the app did not get ready: ${errors}`);
    assert.deepEqual(problems, []);

    const png = await page.screenshot();
    mkdirSync(join(repoDir, 'docs/screenshots'), { recursive: true });
    writeFileSync(join(repoDir, 'docs/screenshots/00-open.png'), png);
    await assertViewportsDrawn(page, png);

    assert.equal(await figure(page, 'source', 'makehuman_base', 'vertices'), '13,380');
    assert.match(await figure(page, 'source', 'shirt', 'UVs'), /wedges/);
    assert.match(await figure(page, 'target', 'spot', 'vertices'), /^[\d,]+$/);
    assert.match(await figure(page, 'target', 'spot', 'UVs'), /wedges/);
    assert.equal(await page.locator('footer a', { hasText: 'Credits' }).getAttribute('href'), 'CREDITS.md');
    await page.close();
  });

  test('draws only on demand: no frame while nothing changes, one after the camera moves', async () => {
    const { page, ready } = await openApp(browser.context, vite.url);
    assert.equal(ready, 'true');
    // Count the frames each canvas draws, by wrapping the WebGL draw call.
    const framesWhileIdle = await page.evaluate(async () => {
      let draws = 0;
      for (const canvas of document.querySelectorAll('canvas')) {
        const gl = canvas.getContext('webgl2');
        const drawElements = gl.drawElements.bind(gl);
        gl.drawElements = (...args) => {
          draws++;
          return drawElements(...args);
        };
      }
      window.__draws = () => draws;
      await new Promise((done) => setTimeout(done, 500));
      return draws;
    });
    assert.equal(framesWhileIdle, 0, 'the viewports kept drawing while nothing changed');
    const box = await page.locator('[data-testid="viewport-target"]').boundingBox();
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width / 2 + 60, box.y + box.height / 2, { steps: 4 });
    await page.mouse.up();
    await page.waitForTimeout(200);
    assert.ok((await page.evaluate(() => window.__draws())) > 0, 'orbiting the camera drew no frame');
    await page.close();
  });

  test('shows a file the solver refuses as an error in the page, naming the file', async () => {
    const page = await browser.context.newPage();
    await browser.context.route('**/spot.obj', (route) => route.fulfill({ status: 200, body: 'v 0 0 0\nf 1 2 3\n' }));
    try {
      await page.goto(vite.url);
      await page.waitForFunction(() => document.body.dataset.ready !== 'false', null, { timeout: 120_000 });
      assert.equal(await page.evaluate(() => document.body.dataset.ready), 'error');
      const errors = await page.locator('#errors').innerText();
      assert.match(errors, /Cannot load: spot\.obj\b/);
      assert.equal(await page.locator('#side-target').getAttribute('data-state'), 'error');
      assert.equal(await page.locator('#side-source').getAttribute('data-state'), 'ready');
    } finally {
      await browser.context.unroute('**/spot.obj');
      await page.close();
    }
  });

  test('switches to another preset in place, reloading the target and keeping the source as it was', async () => {
    const { page, ready } = await openApp(browser.context, vite.url);
    assert.equal(ready, 'true');
    await page.evaluate(() => {
      window.__sourceStates = [];
      new MutationObserver(() => window.__sourceStates.push(document.querySelector('#side-source').dataset.state)).observe(
        document.querySelector('#side-source'),
        { attributes: true, attributeFilter: ['data-state'] },
      );
    });
    await page.selectOption('#preset-select', 'fox');
    // the change handler sets ready to "false" before it returns, so this waits for the new preset
    await page.waitForFunction(() => document.body.dataset.ready !== 'false', null, { timeout: 120_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.ready), 'true');
    assert.match(page.url(), /[?&]preset=fox/);
    assert.equal(await page.locator('[data-testid="figures-target"] [data-mesh]').count(), 1);
    assert.match(await figure(page, 'target', 'Fox', 'texture in file'), /yes/);
    assert.equal(await figure(page, 'source', 'makehuman_base', 'vertices'), '13,380');
    const sourceStates = await page.evaluate(() => window.__sourceStates);
    assert.ok(!sourceStates.includes('loading'), `the unchanged source side was reloaded: ${sourceStates}`);
    assert.equal(await page.locator('[data-testid="viewport-target"] canvas').count(), 1);
    await page.close();
  });

  test('loads the fox (glTF binary, its own texture) as the target', async () => {
    const { page, ready, errors } = await openApp(browser.context, `${vite.url}?preset=fox`);
    assert.equal(ready, 'true', `the fox did not load: ${errors}`);
    await assertViewportsDrawn(page, await page.screenshot());
    assert.match(await page.locator('[data-testid="figures-target"]').innerText(), /vertices/);
    await page.close();
  });

  workflowTests(env);
});

describe('the production build', { timeout: 300_000 }, () => {
  test('works when served from a sub-path of a plain static host', async () => {
    assertSolverPackageBuilt();
    const outDir = mkdtempSync(join(tmpdir(), 'garment-build-'));
    let server;
    let browser;
    try {
      await buildSite(outDir);
      server = await serveStatic(outDir, '/some/project/');
      browser = await launchBrowser();
      const { page, ready, errors, problems } = await openApp(browser.context, server.url);
      assert.equal(ready, 'true', `the built app did not get ready: ${errors}`);
      assert.deepEqual(problems, []);
      await assertViewportsDrawn(page, await page.screenshot());
      assert.equal(await figure(page, 'source', 'makehuman_base', 'vertices'), '13,380');
      // Relative links resolve under the sub-path too.
      const credits = await page.evaluate(async () => {
        const response = await fetch(document.querySelector('footer a').href);
        return { status: response.status, text: await response.text() };
      });
      assert.equal(credits.status, 200);
      assert.match(credits.text, /spot|Spot/);
    } finally {
      await browser?.close();
      await server?.stop();
      rmSync(outDir, { recursive: true, force: true });
    }
  });
});
