// End to end, rigging (issue 9): the shirt moved onto the skinned fox plays the fox's clips. After a
// transfer of the fox job, the target viewport shows a timeline with the fox's clips; choosing Walk
// and moving the time moves the garment (its skinned centroid, read from the panel). Writes
// docs/rigging/app-walk.png.
import assert from 'node:assert/strict';
import { after, before, describe, test } from 'node:test';
import { join } from 'node:path';
import { assertSolverPackageBuilt, launchBrowser, openApp, repoDir, seekAnimation, startVite } from './harness.mjs';

describe('animation timeline on a skinned target', { timeout: 400_000 }, () => {
  let vite;
  let browser;
  before(async () => {
    assertSolverPackageBuilt();
    vite = await startVite();
    browser = await launchBrowser();
  });
  after(async () => {
    await browser?.close();
    await vite?.stop();
  });

  test('the fox job: the clip list appears and the garment moves between two frames', async () => {
    const { page, ready, errors, problems } = await openApp(browser.context, `${vite.url}?preset=fox`);
    assert.equal(ready, 'true', `the fox did not load: ${errors}`);
    // The shipped fox job (markers and loops), with its URIs made relative to the page.
    await page.evaluate(async () => {
      const text = await (await fetch('presets/shirt-human-to-fox.job.json')).text();
      const job = { texture_weights: [], options: {}, ...JSON.parse(text.replaceAll('"../assets/', '"assets/')) };
      await window.garmentApp.app.open(job);
    });
    await page.waitForFunction(() => document.body.dataset.ready === 'true', null, { timeout: 120_000 });
    const transferred = await page.evaluate(() => window.garmentApp.app.transfer());
    assert.equal(transferred, true, await page.locator('#errors').innerText());
    await page.waitForSelector('#animation-panel:not([hidden])', { timeout: 60_000 });
    const clips = await page.locator('#animation-clip option').allInnerTexts();
    assert.deepEqual(clips.map((c) => c.split(' (')[0]), ['Rest', 'Survey', 'Walk', 'Run']);

    await page.selectOption('#animation-clip', 'Walk');
    const centroidAt = async (time) => {
      await seekAnimation(page, time);
      return page.evaluate(() => document.querySelector('#animation-panel').dataset.garmentCentroid.split(',').map(Number));
    };
    const a = await centroidAt(0.05);
    const b = await centroidAt(0.4);
    assert.equal(a.length, 3);
    assert.ok(a.every(Number.isFinite) && b.every(Number.isFinite), `${a} / ${b}`);
    await page.waitForTimeout(300); // one frame drawn at 0.4 s
    await page.screenshot({ path: join(repoDir, 'docs', 'rigging', 'app-walk.png') });
    const moved = Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    assert.ok(moved > 0.1, `the garment's centroid moved by only ${moved} between 0.05 s and 0.4 s of Walk`);
    // Play runs the clock; Pause stops it.
    await page.click('#animation-play');
    await page.waitForFunction(() => Number(document.querySelector('#animation-panel').dataset.time) > 0.45, null, { timeout: 20_000 });
    await page.click('#animation-play');
    assert.equal(await page.evaluate(() => document.querySelector('#animation-panel').dataset.playing), 'false');
    assert.deepEqual(problems, []);
  });
});
