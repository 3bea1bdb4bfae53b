// End to end: a layered job (trousers under a shirt, each with its own print) is drawn after the
// transfer as one view per garment, each with the print the job gives it. (It was drawn as one mesh
// with the first garment's print: the shirt came out striped like the trousers.)
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { describe, test } from 'node:test';
import { openApp, withAppServer } from './harness.mjs';

describe('a layered result', { timeout: 300_000 }, () => {
  const server = withAppServer();

  test('shows every garment with its own print', async () => {
    const { page, ready, errors, problems } = await openApp(server.browser.context, server.vite.url);
    assert.equal(ready, 'true', `the app did not get ready: ${errors}`);
    const text = readFileSync(new URL('../../public/presets/shirt-and-pants-human-to-cow.job.json', import.meta.url), 'utf8');
    const prints = JSON.parse(text).garments.map((g) => g.texture);
    assert.equal(prints.length, 2);
    assert.notEqual(prints[0], prints[1], 'the preset gives its garments different prints');
    await page.evaluate((job) => {
      const files = new DataTransfer();
      files.items.add(new File([job], 'shirt-and-pants-human-to-cow.job.json'));
      for (const type of ['dragenter', 'dragover', 'drop']) {
        document.querySelector('main').dispatchEvent(new DragEvent(type, { bubbles: true, cancelable: true, dataTransfer: files }));
      }
    }, text);
    await page.waitForFunction(() => JSON.parse(window.garmentApp.jobJson()).garments.length === 2, null, { timeout: 60_000 });
    await page.waitForFunction(() => document.body.dataset.ready === 'true', null, { timeout: 120_000 });
    await page.click('#transfer');
    await page.waitForFunction(() => document.body.dataset.transfer !== 'running', null, { timeout: 180_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'done', await page.locator('#errors').innerText());
    assert.deepEqual(await page.evaluate(() => window.garmentApp.app.resultPrints), prints);
    assert.deepEqual(problems, []);
  });
});
