// End to end (issue 7): the solver backend setting. Choosing GPU writes the job's options.backend;
// the page says before the run that the browser's solver has no GPU path (naming SwiftShader's WebGPU
// adapter here), the transfer still runs, on the CPU, and the report's Solver section says so; undo
// puts the setting back.
import assert from 'node:assert/strict';
import { describe, test } from 'node:test';
import { openApp, withAppServer } from './harness.mjs';

describe('the solver backend setting', { timeout: 300_000 }, () => {
  const server = withAppServer();

  test('GPU is chosen, explained as unavailable in the browser, and the transfer runs on the CPU saying why', async () => {
    const { page, ready, errors, problems } = await openApp(server.browser.context, server.vite.url);
    assert.equal(ready, 'true', `the app did not get ready: ${errors}`);
    const select = page.locator('#backend-select');
    assert.deepEqual(await select.locator('option').evaluateAll((options) => options.map((o) => o.value)), ['auto', 'cpu', 'gpu']);
    assert.equal(await select.inputValue(), 'auto');

    await select.selectOption('gpu');
    const job = JSON.parse(await page.evaluate(() => window.garmentApp.jobJson()));
    assert.equal(job.options.backend, 'gpu');
    // the adapter is asked for once GPU is chosen: SwiftShader's, in this headless Chromium
    await page.waitForFunction(() => document.querySelector('#backend-note').dataset.webgpu !== undefined);
    const note = await page.locator('#backend-note').innerText();
    assert.match(note, /^GPU unavailable in the browser: .*synchronously in wasm/);
    assert.match(note, /WebGPU adapter here: |this browser has no WebGPU|WebGPU found no adapter/);
    assert.match(note, /The CPU runs instead/);

    await page.click('#transfer');
    await page.waitForFunction(() => document.body.dataset.transfer !== 'running', null, { timeout: 180_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'done', await page.locator('#errors').innerText());
    const figure = (label) => page.locator(`[data-testid="report"] dd[data-figure="${label}"]`).innerText();
    assert.equal(await figure('backend'), 'cpu-pcg');
    assert.equal(await figure('asked for'), 'gpu');
    assert.match(await figure('why'), /asks for the GPU, but this build has no GPU path.*the CPU ran/);

    await page.click('#undo');
    assert.equal(await select.inputValue(), 'auto');
    assert.equal(JSON.parse(await page.evaluate(() => window.garmentApp.jobJson())).options.backend, undefined);
    assert.deepEqual(problems, []);
    await page.close();
  });
});
