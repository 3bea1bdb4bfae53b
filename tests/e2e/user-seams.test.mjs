// End to end, seams the user marks (issue 22): after a transfer of the cow demo, the Seams tool
// (X) clicks a closed seam on the front of the source shirt (four points and the first again, Enter
// ends it: one undo step); the Pattern view cuts along it, so the sheet holds more panels; undo takes
// the seam away and the sheet goes back to its panel count; redone, the Seams list's ✕ deletes it.
// Writes docs/pattern/user-seam.png (the seam on the shirt) and user-seam-pattern.png (the sheet cut
// along it).
import assert from 'node:assert/strict';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { describe, test } from 'node:test';
import { openApp, repoDir, withAppServer } from './harness.mjs';

const view = (page) => page.locator('#pattern-view');
const message = (page) => view(page).locator('[data-pattern="message"]');
const panels = async (page) => {
  const title = await page.locator('[data-testid="pattern-sheet"] svg title').textContent();
  return Number(title.match(/\((\d+) panels\)$/)?.[1]);
};

async function waitSheet(page) {
  await page.waitForFunction(() => ['shown', 'failed'].includes(document.querySelector('#pattern-view').dataset.pattern), null, { timeout: 180_000 });
  assert.equal(await view(page).getAttribute('data-pattern'), 'shown', await message(page).innerText());
}

/** Opens the Pattern view and waits for its sheet (cut again where the seams changed). */
async function openSheet(page) {
  await page.click('#pattern-open');
  await page.waitForFunction(() => document.querySelector('#pattern-view').dataset.pattern !== 'working', null, { timeout: 180_000 });
  await waitSheet(page);
}

describe('seams the user marks (issue 22)', { timeout: 600_000 }, () => {
  const server = withAppServer();

  test('a closed seam on the shirt cuts the pattern into more panels; undo takes it away', async () => {
    const { page, ready, errors, problems } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    await page.click('#transfer');
    await page.waitForFunction(() => !['running', 'idle'].includes(document.body.dataset.transfer), null, { timeout: 180_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'done', await page.locator('#errors').innerText());

    await page.click('#pattern-open');
    await view(page).locator('[data-pattern="unit-presets"] button', { hasText: /^m$/ }).click();
    await waitSheet(page);
    const before = await panels(page);
    await view(page).locator('[data-pattern="close"]').click();

    // Four points of a square on the shirt's front, around its middle as drawn, each on the garment
    await page.keyboard.press('x');
    const corners = await page.evaluate(() => {
      const app = window.garmentApp.app;
      const viewport = app.parts.viewports.source;
      const garment = viewport.contents.find((v) => v.role === 'garment');
      garment.object.geometry.computeBoundingBox();
      const box = garment.object.geometry.boundingBox;
      const { width, height } = viewport.size;
      const project = (p) => {
        const v = p.clone().project(viewport.camera);
        return { x: ((v.x + 1) / 2) * width, y: ((1 - v.y) / 2) * height };
      };
      const centre = project(box.getCenter(box.min.clone()));
      const top = project(box.max.clone().setX((box.min.x + box.max.x) / 2));
      const bottom = project(box.min.clone().setX((box.min.x + box.max.x) / 2));
      const half = 0.18 * Math.abs(bottom.y - top.y);
      const square = [[-1, -1], [1, -1], [1, 1], [-1, 1]].map(([dx, dy]) => ({ x: centre.x + dx * half, y: centre.y + dy * half }));
      const picks = square.map((p) => app.pickGarmentVertex(p));
      const frame = viewport.container.getBoundingClientRect();
      return { screen: square.map((p) => ({ x: frame.x + p.x, y: frame.y + p.y })), picks };
    });
    assert.ok(
      corners.picks.every((p) => p !== null && p.garment === 0),
      `a corner of the square is off the shirt: ${JSON.stringify(corners.picks)}`,
    );
    for (const p of [...corners.screen, corners.screen[0]]) await page.mouse.click(p.x, p.y);
    await page.keyboard.press('Enter');
    const job = JSON.parse(await page.evaluate(() => window.garmentApp.jobJson()));
    assert.equal(job.garments[0].seams?.length, 1, 'one seam in the job');
    assert.equal(job.garments[0].seams[0].length, 5, 'four corners and the first again');
    assert.deepEqual(job.garments[0].seams[0][0], job.garments[0].seams[0][4]);
    assert.equal(await page.evaluate(() => window.garmentApp.app.history.undoLabel), 'add seam 1');
    assert.equal(await page.locator('#seam-list li').count(), 1);
    assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'done', 'the seam kept the result on the view');

    await openSheet(page);
    const cut = await panels(page);
    console.log(`# shirt on the cow: ${before} panels, ${cut} with a closed seam of 4 points on its front`);
    assert.ok(cut > before, `the seam did not add a panel: ${before} -> ${cut}`);
    // the view beside the source with its seam, for docs/pattern/
    const dir = join(repoDir, 'docs', 'pattern');
    mkdirSync(dir, { recursive: true });
    await page.screenshot({ path: join(dir, 'user-seam-pattern.png') });
    await view(page).locator('[data-pattern="close"]').click();
    await page.screenshot({ path: join(dir, 'user-seam.png') });

    // Undo: one step removes the seam, and the sheet is cut as before
    await page.keyboard.press('Control+z');
    assert.equal(JSON.parse(await page.evaluate(() => window.garmentApp.jobJson())).garments[0].seams, undefined);
    assert.equal(await page.locator('#seam-list li').count(), 0);
    await openSheet(page);
    assert.equal(await panels(page), before, 'undo brought the panel count back');
    // Redo brings it back; its ✕ in the Seams list deletes it, one undo step again
    await page.keyboard.press('Control+Shift+z');
    assert.equal(await page.locator('#seam-list li').count(), 1);
    await page.locator('#seam-list li button').click();
    assert.equal(JSON.parse(await page.evaluate(() => window.garmentApp.jobJson())).garments[0].seams, undefined);
    assert.equal(await page.evaluate(() => window.garmentApp.app.history.undoLabel), 'delete seam 1');

    // A marker's label over the shirt does not swallow a seam point: under the seam tool a press on
    // it is the tool's (CI once lost a corner of the square above under label 8), and the marker stays
    await view(page).locator('[data-pattern="close"]').click();
    const onLabel = await page.evaluate(() => {
      const app = window.garmentApp.app;
      for (const label of document.querySelectorAll('.marker-label[data-side="source"]')) {
        const r = label.getBoundingClientRect();
        const frame = app.parts.viewports.source.container.getBoundingClientRect();
        const at = { x: (r.left + r.right) / 2, y: (r.top + r.bottom) / 2 };
        if (app.pickGarmentVertex({ x: at.x - frame.x, y: at.y - frame.y })) return { ...at, marker: Number(label.dataset.marker) };
      }
      return null;
    });
    assert.ok(onLabel, 'no marker label lies over the shirt in the source view');
    const markersBefore = JSON.parse(await page.evaluate(() => window.garmentApp.jobJson())).markers;
    await page.mouse.click(onLabel.x, onLabel.y);
    assert.equal(await page.evaluate(() => window.garmentApp.app.seamTool.drawing?.points.length ?? 0), 1, `the press on label ${onLabel.marker + 1} was not a seam point`);
    assert.deepEqual(JSON.parse(await page.evaluate(() => window.garmentApp.jobJson())).markers, markersBefore, 'the press moved a marker');
    await page.keyboard.press('Escape');
    assert.deepEqual(problems, []);
    await page.close();
  });
});
