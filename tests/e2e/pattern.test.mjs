// End to end, the Pattern view (issue 22): after a transfer the result on screen is cut into
// sewing-pattern panels by the solver's worker and drawn as its SVG sheet beside the result; the
// units are asked (no preset job says options.units), a bad value is refused in words and loses
// nothing; the SVG and the PDF (A4 and letter) download; a brush stroke's re-solved result is cut
// again; another demo takes the pattern away with
// the result. A layered result's sheet holds every garment's panels; the units are kept for the same
// character and asked again for another. Writes docs/screenshots/pattern-view.png and
// pattern-view-zoom.png.
import assert from 'node:assert/strict';
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { describe, test } from 'node:test';
import { openApp, repoDir, withAppServer } from './harness.mjs';

/** PDF points per metre. */
const POINTS_PER_M = 72 / 0.0254;
const PAPER_M = { a4: [0.21, 0.297], letter: [0.2159, 0.2794] };

async function waitReady(page) {
  await page.waitForFunction(() => document.body.dataset.ready !== 'false', null, { timeout: 120_000 });
  assert.equal(await page.evaluate(() => document.body.dataset.ready), 'true', await page.locator('#errors').innerText());
}

const view = (page) => page.locator('#pattern-view');
const message = (page) => view(page).locator('[data-pattern="message"]');
const sewPaths = (page) => page.locator('[data-testid="pattern-sheet"] svg path.sew').count();

/** Types `value` into the units field and commits it (Enter), then waits for the view to settle. */
async function setUnits(page, value) {
  const field = view(page).locator('[data-pattern="units"]');
  await field.fill(value);
  await field.press('Enter');
}

async function waitSheet(page) {
  await page.waitForFunction(() => ['shown', 'failed'].includes(document.querySelector('#pattern-view').dataset.pattern), null, { timeout: 120_000 });
  assert.equal(await view(page).getAttribute('data-pattern'), 'shown', await message(page).innerText());
}

/** Every page's MediaBox of an uncompressed PDF (pdf-writer writes them as `/MediaBox [x0 y0 x1 y1]`). */
function mediaBoxes(pdf) {
  const text = pdf.toString('latin1');
  return [...text.matchAll(/\/MediaBox\s*\[([^\]]+)\]/g)].map((match) => match[1].trim().split(/\s+/).map(Number));
}

async function download(page, click) {
  const [file] = await Promise.all([page.waitForEvent('download'), click()]);
  return { name: file.suggestedFilename(), bytes: readFileSync(await file.path()) };
}

describe('the Pattern view (issue 22)', { timeout: 600_000 }, () => {
  const server = withAppServer();

  test('the result on screen as pattern panels: units asked, bad input refused, SVG and PDF downloaded, gone with the result', async () => {
    const { page, ready, errors, problems } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    const open = page.locator('#pattern-open');
    assert.equal(await open.isDisabled(), true, 'the Pattern button is enabled before any transfer');

    await page.click('#transfer');
    await page.waitForFunction(() => !['running', 'idle'].includes(document.body.dataset.transfer), null, { timeout: 180_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'done', await page.locator('#errors').innerText());
    assert.equal(await open.isDisabled(), false);

    // Opened: the cow job has no options.units, so the view asks and draws nothing yet.
    await open.click();
    assert.equal(await view(page).isVisible(), true);
    assert.match(await message(page).innerText(), /^How many metres is one model unit\? The job does not say \(options\.units\)/);
    assert.equal(await sewPaths(page), 0);
    assert.equal(await view(page).locator('[data-pattern="svg"]').getAttribute('aria-disabled'), 'true');

    // The "m" preset: the cow is modelled in metres.
    await view(page).locator('[data-pattern="unit-presets"] button', { hasText: /^m$/ }).click();
    await waitSheet(page);
    const title = await page.locator('[data-testid="pattern-sheet"] svg title').textContent();
    const garment = title.match(/^Sewing pattern: (.*) \(\d+ panels\)$/)?.[1];
    assert.equal(garment, 'shirt', `the sheet's title is ${title}`);
    const figures = await page.evaluate(async (garment) => {
      // the figures of the result on screen, asked of the same worker under the same name and settings
      const app = window.garmentApp.app;
      const glb = app.resultOnScreen.glb.slice();
      const solver = app.solver;
      const loaded = await solver.loadMesh(`${garment}.glb`, glb);
      const started = performance.now();
      const pattern = await solver.pattern(loaded.id, { metresPerUnit: 1, seamAllowanceM: 0.01, cutDepth: 0 });
      const ms = performance.now() - started;
      await solver.freeMesh(loaded.id);
      return { ...pattern.figures, ms };
    }, garment);
    const panels = figures.panels.length;
    assert.ok(panels >= 2, `the shirt on the cow cut into ${panels} panels`);
    assert.equal(await sewPaths(page), panels, 'the sheet shown does not draw one sewing line per panel');
    const summary = await page.locator('[data-testid="pattern-summary"]').innerText();
    assert.match(summary, new RegExp(`^${panels} panels, ${figures.seams.length} seams?, sheet ${(100 * figures.sheet_m[0]).toFixed(1)} x ${(100 * figures.sheet_m[1]).toFixed(1)} cm`));
    // the panel names and seam letters are on the sheet
    const texts = await page.locator('[data-testid="pattern-sheet"] svg text').allTextContents();
    for (const panel of figures.panels) assert.ok(texts.includes(panel.name), `the sheet has no label "${panel.name}"`);
    for (const seam of figures.seams) assert.ok(texts.includes(seam.label) && texts.includes(`${seam.label}'`), `the sheet lacks seam ${seam.label} / ${seam.label}'`);
    console.log(`# shirt on the cow at 1 m per unit: ${panels} panels, ${figures.seams.length} seams, sheet ${summary.match(/sheet ([^;]+)/)[1]}; the worker made it in ${Math.round(figures.ms)} ms`);

    // Bad units: refused in words; the typed value, the sheet and the result stay.
    for (const [typed, expected] of [['0', /^Units: 0 metres per model unit is not a size; give a number > 0/], ['abc', /^Units: 'abc' is not a number/]]) {
      await setUnits(page, typed);
      assert.match(await message(page).innerText(), expected);
      assert.match(await message(page).innerText(), /The sheet shown is still at 1 m per unit\./);
      assert.equal(await view(page).locator('[data-pattern="units"]').inputValue(), typed);
      assert.equal(await sewPaths(page), panels);
      assert.equal(await view(page).locator('[data-pattern="svg"]').getAttribute('aria-disabled'), 'false');
      assert.equal(await page.evaluate(() => window.garmentApp.app.hasResult), true);
    }
    await setUnits(page, '1');
    assert.equal(await message(page).isVisible(), false, await message(page).innerText());

    mkdirSync(join(repoDir, 'docs/screenshots'), { recursive: true });
    writeFileSync(join(repoDir, 'docs/screenshots/pattern-view.png'), await page.screenshot());
    // Zoomed in, a panel's name is legible in the view: inside the sheet's box, several pixels high.
    const sheetBox = await page.locator('[data-testid="pattern-sheet"]').boundingBox();
    const label = page.locator('[data-testid="pattern-sheet"] svg text', { hasText: new RegExp(`^${figures.panels[0].name}$`) });
    const fitHeight = (await label.boundingBox()).height;
    await view(page).locator('[data-pattern="zoom"]').selectOption('16');
    await label.evaluate((text) => text.scrollIntoView({ block: 'center', inline: 'center' }));
    const zoomed = await label.boundingBox();
    assert.ok(zoomed.x >= sheetBox.x && zoomed.x + zoomed.width <= sheetBox.x + sheetBox.width && zoomed.y >= sheetBox.y && zoomed.y + zoomed.height <= sheetBox.y + sheetBox.height, 'the panel name is not scrolled into the sheet view');
    assert.ok(zoomed.height >= 8 * fitHeight, `at 16x the name is ${zoomed.height.toFixed(1)} px high, at fit ${fitHeight.toFixed(1)} px`);
    writeFileSync(join(repoDir, 'docs/screenshots/pattern-view-zoom.png'), await page.screenshot());
    await view(page).locator('[data-pattern="zoom"]').selectOption('0');

    // Pattern SVG: the sheet shown.
    const svg = await download(page, () => view(page).locator('[data-pattern="svg"]').click());
    const svgText = svg.bytes.toString('utf8');
    assert.ok(svgText.startsWith('<svg'), `the SVG starts with ${JSON.stringify(svgText.slice(0, 20))}`);
    assert.equal((svgText.match(/class="sew"/g) ?? []).length, panels);
    assert.match(svgText, new RegExp(`<title>Sewing pattern: .* \\(${panels} panels\\)</title>`));

    // Pattern PDF on A4, then on letter: every page that paper's size at true scale.
    for (const paper of ['a4', 'letter']) {
      await view(page).locator('[data-pattern="paper"]').selectOption(paper);
      const clicked = Date.now();
      const pdf = await download(page, () => view(page).locator('[data-pattern="pdf"]').click());
      const pdfMs = Date.now() - clicked;
      assert.equal(pdf.bytes.toString('latin1', 0, 5), '%PDF-', `the ${paper} PDF starts with ${JSON.stringify(pdf.bytes.toString('latin1', 0, 8))}`);
      const boxes = mediaBoxes(pdf.bytes);
      const pages = (pdf.bytes.toString('latin1').match(/\/Type\s*\/Page\b(?!s)/g) ?? []).length;
      assert.ok(boxes.length >= 1 && boxes.length === pages, `${boxes.length} MediaBoxes for ${pages} pages`);
      const [width, height] = PAPER_M[paper].map((m) => m * POINTS_PER_M);
      for (const box of boxes) {
        assert.ok(Math.abs(box[0]) < 1e-3 && Math.abs(box[1]) < 1e-3 && Math.abs(box[2] - width) < 0.5 && Math.abs(box[3] - height) < 0.5, `a ${paper} page's MediaBox is [${box}], not [0 0 ${width.toFixed(2)} ${height.toFixed(2)}]`);
      }
      console.log(`# ${paper}: ${pages} pages of ${boxes[0].slice(2).join(' x ')} pt (${pdf.name}, ${(pdf.bytes.length / 1e6).toFixed(1)} MB, ${pdfMs} ms from the click to the download)`);
    }

    // A brush stroke on the result re-solves its UVs (the panels are cut along them): the view cuts
    // the re-solved result again, and its sheet is the pattern of the download's new glb.
    const svgBefore = await page.locator('[data-testid="pattern-sheet"] svg').evaluate((svg) => svg.outerHTML);
    await page.evaluate(() => {
      window.__patternStates = [];
      new MutationObserver(() => window.__patternStates.push(document.querySelector('#pattern-view').dataset.pattern ?? 'none')).observe(document.querySelector('#pattern-view'), { attributes: true, attributeFilter: ['data-pattern'] });
    });
    await page.keyboard.press('b');
    const target = await page.locator('[data-testid="viewport-target"]').boundingBox();
    await page.mouse.move(target.x + target.width / 2 - 50, target.y + target.height / 2 + 50);
    await page.mouse.down();
    await page.mouse.move(target.x + target.width / 2 + 50, target.y + target.height / 2 + 50, { steps: 12 });
    await page.mouse.up();
    await page.waitForFunction(() => document.body.dataset.texture === 'solved', null, { timeout: 60_000 });
    await page.waitForFunction(() => window.__patternStates.includes('working') && document.querySelector('#pattern-view').dataset.pattern === 'shown', null, { timeout: 60_000 });
    await page.keyboard.press('v');
    const again = await page.evaluate(async (garment) => {
      const app = window.garmentApp.app;
      const loaded = await app.solver.loadMesh(`${garment}.glb`, app.resultOnScreen.glb.slice());
      const pattern = await app.solver.pattern(loaded.id, { metresPerUnit: 1, seamAllowanceM: 0.01, cutDepth: 0 });
      await app.solver.freeMesh(loaded.id);
      const shown = new DOMParser().parseFromString(pattern.svg, 'image/svg+xml').documentElement;
      return { svg: document.importNode(shown, true).outerHTML, dabs: app.job.texture_weights.length };
    }, garment);
    assert.ok(again.dabs >= 1, 'the stroke left no weight dab');
    assert.equal(await page.locator('[data-testid="pattern-sheet"] svg').evaluate((svg) => svg.outerHTML.replace(/ style="[^"]*"/, '')), again.svg, "the sheet shown is not the re-solved result's pattern");
    console.log(`# brush stroke: ${again.dabs} dabs; the sheet ${again.svg === svgBefore.replace(/ style="[^"]*"/, '') ? 'unchanged' : 'changed'} with the re-solved UVs`);

    // Another demo: the result leaves the view, and the pattern with it.
    await page.selectOption('#preset-select', 'fox');
    await waitReady(page);
    assert.equal(await open.isDisabled(), true, 'the Pattern button is enabled with no result on screen');
    assert.equal(await view(page).isVisible(), false);
    assert.equal(await sewPaths(page), 0);
    assert.equal(await view(page).locator('[data-pattern="svg"]').getAttribute('aria-disabled'), 'true');
    assert.equal(await view(page).locator('[data-pattern="pdf"]').isDisabled(), true);
    assert.deepEqual(problems, []);
    await page.close();
  });

  test("a layered result's pattern holds every garment's panels; the units are kept for the same character and asked again for another", async () => {
    const { page, ready, errors, problems } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    const transfer = async () => {
      await page.click('#transfer');
      await page.waitForFunction(() => !['running', 'idle'].includes(document.body.dataset.transfer), null, { timeout: 180_000 });
      assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'done', await page.locator('#errors').innerText());
    };
    await transfer();
    await page.click('#pattern-open');
    await view(page).locator('[data-pattern="unit-presets"] button', { hasText: /^m$/ }).click();
    await waitSheet(page);
    const shirtPanels = await sewPaths(page);

    // Shirt and trousers on the same cow: the units stay, and the sheet holds both garments' panels.
    await page.selectOption('#preset-select', 'layered-cow');
    await waitReady(page);
    await transfer();
    await page.click('#pattern-open');
    assert.equal(await view(page).locator('[data-pattern="units"]').inputValue(), '1');
    await waitSheet(page);
    const layeredPanels = await sewPaths(page);
    assert.ok(layeredPanels > shirtPanels, `the shirt and trousers cut into ${layeredPanels} panels, the shirt alone ${shirtPanels}`);
    const title = await page.locator('[data-testid="pattern-sheet"] svg title').textContent();
    // named after the job's garments, in its order (the inner one first)
    const stems = await page.evaluate(() => JSON.parse(window.garmentApp.jobJson()).garments.map((g) => g.uri.replace(/^.*\//, '').replace(/\.[^.]*$/, '')));
    assert.deepEqual([...stems].sort(), ['pants', 'shirt']);
    assert.equal(title, `Sewing pattern: ${stems.join('-')} (${layeredPanels} panels)`);
    console.log(`# cow: shirt ${shirtPanels} panels, shirt and trousers ${layeredPanels}`);

    // The fox is another character: its size is asked again, nothing drawn until answered.
    await page.selectOption('#preset-select', 'fox');
    await waitReady(page);
    await transfer();
    await page.click('#pattern-open');
    assert.equal(await view(page).locator('[data-pattern="units"]').inputValue(), '');
    assert.match(await message(page).innerText(), /^How many metres is one model unit\?/);
    assert.equal(await sewPaths(page), 0);
    await view(page).locator('[data-pattern="unit-presets"] button', { hasText: /^cm$/ }).click();
    await waitSheet(page);
    const foxPanels = await sewPaths(page);
    assert.ok(foxPanels >= 2);
    // Esc in the view closes it; opened again, the same result's sheet is still there
    await view(page).locator('[data-pattern="units"]').press('Escape');
    assert.equal(await view(page).isVisible(), false);
    await page.click('#pattern-open');
    assert.equal(await sewPaths(page), foxPanels);
    assert.equal(await view(page).locator('[data-pattern="units"]').inputValue(), '0.01');
    assert.deepEqual(problems, []);
    await page.close();
  });
});
