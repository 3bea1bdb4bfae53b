// End to end, issue 18's live marker editing: after a transfer, a target marker dragged by its label
// previews the garment while the pointer is still down (the preview arrives before any final
// result can start), the full transfer follows the release, and the move is one undo step. A test
// of behaviour, not of time. Writes docs/screenshots/issue18-marker-drag-*.png.
import assert from 'node:assert/strict';
import { join } from 'node:path';
import { describe, test } from 'node:test';
import { openApp, repoDir, withAppServer } from './harness.mjs';

const SHOTS = join(repoDir, 'docs', 'screenshots');

/** The first result garment's vertex positions as drawn in the target view. */
const garmentPositions = (page) =>
  page.evaluate(() => Array.from(window.garmentApp.app.result.previewable[0].view.object.geometry.getAttribute('position').array));

/** Mean and largest distance between two flat xyz arrays of the same length. */
function difference(a, b) {
  assert.equal(a.length, b.length, 'the garment changed its vertex count');
  let sum = 0;
  let most = 0;
  for (let k = 0; k < a.length; k += 3) {
    const d = Math.hypot(a[k] - b[k], a[k + 1] - b[k + 1], a[k + 2] - b[k + 2]);
    sum += d;
    most = Math.max(most, d);
  }
  return { mean: sum / (a.length / 3), most };
}

describe('a marker dragged over the result previews the garment (issue 18)', { timeout: 900_000 }, () => {
  const server = withAppServer();

  test('the preview arrives while the pointer is down, the full transfer follows the release, one undo step', async () => {
    const { page, ready, errors, problems } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    await page.click('#transfer');
    await page.waitForFunction(() => !['running', 'idle'].includes(document.body.dataset.transfer), null, { timeout: 240_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'done');
    assert.equal(await page.evaluate(() => window.garmentApp.app.result.previews), true, 'the result cannot take previews');
    const transferred = await garmentPositions(page);

    // The label, in front and shown, of the target marker nearest the garment's centroid (a marker
    // under the garment, so that its move shows on it), whose dot has the body 30 px to its left.
    const spot = await page.evaluate(() => {
      const app = window.garmentApp.app;
      const drawn = app.result.previewable[0].view.object;
      drawn.updateWorldMatrix(true, false);
      const position = drawn.geometry.getAttribute('position');
      const m = drawn.matrixWorld.elements;
      const garment = Array.from({ length: position.count }, (_, k) => {
        const [x, y, z] = [position.getX(k), position.getY(k), position.getZ(k)];
        return { x: m[0] * x + m[4] * y + m[8] * z + m[12], y: m[1] * x + m[5] * y + m[9] * z + m[13], z: m[2] * x + m[6] * y + m[10] * z + m[14] };
      });
      const centre = ['x', 'y', 'z'].reduce((c, a) => ({ ...c, [a]: garment.reduce((sum, v) => sum + v[a], 0) / garment.length }), {});
      const job = JSON.parse(window.garmentApp.jobJson());
      const candidates = [];
      for (const label of document.querySelectorAll('[data-testid="labels-target"] .marker-label:not(.behind)')) {
        const rect = label.getBoundingClientRect();
        if (label.hidden || rect.width === 0) continue;
        const index = Number(label.dataset.marker);
        const dot = app.markerOnScreen('target', index);
        if (!dot || !app.pickBody('target', { x: dot.x - 30, y: dot.y })) continue;
        const [x, y, z] = job.markers[index].target;
        const near = Math.hypot(x - centre.x, y - centre.y, z - centre.z);
        candidates.push({ index, near, from: { x: rect.x + rect.width / 2, y: rect.y + rect.height / 2 } });
      }
      candidates.sort((a, b) => a.near - b.near);
      return candidates[0] ?? null;
    });
    assert.ok(spot, 'no target marker label to drag');
    const before = await page.evaluate(() => window.garmentApp.jobJson());

    await page.mouse.move(spot.from.x, spot.from.y);
    await page.mouse.down();
    for (let k = 1; k <= 6; k++) {
      await page.mouse.move(spot.from.x - 5 * k, spot.from.y);
      await page.waitForTimeout(50);
    }
    // the pointer is still down: no final transfer can have started, and a preview is drawn
    await page.waitForFunction(() => Number(document.body.dataset.markerPreviews ?? 0) >= 1, null, { timeout: 60_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'done', 'a transfer started during the drag');
    assert.match(await page.locator('#status').innerText(), /Preview of the marker's move/);
    // the last pointer move's preview (one in flight at a time, the latest next)
    await page.evaluate(() => window.garmentApp.app.markerPreviews.settled());
    const previewed = await garmentPositions(page);
    const moved = difference(previewed, transferred);
    assert.ok(moved.most > 0, 'the previewed garment is the transferred one');
    await page.evaluate(() => window.garmentApp.app.parts.viewports.target.nextFrame());
    await page.screenshot({ path: join(SHOTS, 'issue18-marker-drag-preview.png') });

    // released: the whole transfer runs and replaces the preview
    await page.mouse.up();
    await page.waitForFunction(() => document.body.dataset.transfer === 'running', null, { timeout: 60_000 });
    await page.waitForFunction(() => !['running', 'idle'].includes(document.body.dataset.transfer), null, { timeout: 240_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'done');
    const final = await garmentPositions(page);
    const off = difference(previewed, final);
    const unmovedOff = difference(transferred, final);
    const job = JSON.parse(await page.evaluate(() => window.garmentApp.jobJson()));
    const was = JSON.parse(before).markers[spot.index].target;
    const now = job.markers[spot.index].target;
    const markerMove = Math.hypot(now[0] - was[0], now[1] - was[1], now[2] - was[2]);
    assert.ok(markerMove > 0.02, `marker ${spot.index + 1} moved by ${markerMove}`);
    const previews = await page.evaluate(() => Number(document.body.dataset.markerPreviews));
    console.log(
      `# marker ${spot.index + 1} dragged ${markerMove.toFixed(3)} (cow diagonal 2.588), ${previews} previews: ` +
        `the preview moved the shirt by up to ${moved.most.toFixed(4)} (mean ${moved.mean.toFixed(4)}); ` +
        `it is ${off.mean.toFixed(4)} (mean; largest ${off.most.toFixed(4)}) from the final result, the unmoved result ${unmovedOff.mean.toFixed(4)} (largest ${unmovedOff.most.toFixed(4)})`,
    );
    await page.evaluate(() => window.garmentApp.app.parts.viewports.target.nextFrame());
    await page.screenshot({ path: join(SHOTS, 'issue18-marker-drag-final.png') });

    // the drag is one undo step
    await page.click('#undo');
    assert.equal(await page.evaluate(() => window.garmentApp.jobJson()), before);
    assert.deepEqual(problems, []);
  });
});
