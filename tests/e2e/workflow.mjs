// End to end, the user's workflow: markers, loops, undo/redo, the transfer in its worker (the page
// handling events meanwhile; no wasm on the main thread), drag and drop, share links, export/import,
// autosave and the help overlay. Registered inside app.test.mjs's dev-server suite (one browser, one
// Vite). Writes the screenshots of each step to docs/screenshots/ and the README's picture,
// docs/screenshot.png. No test here bounds a time (scripts/lint-timing.mjs): the main thread's long
// tasks during a transfer are a figure of `npm run bench` (scripts/bench-transfer-browser.mjs).
import assert from 'node:assert/strict';
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { test } from 'node:test';
import { dropFiles, openApp, repoDir, viewportRects } from './harness.mjs';

const SHOTS = join(repoDir, 'docs/screenshots');

async function shoot(page, name) {
  mkdirSync(SHOTS, { recursive: true });
  const png = await page.screenshot();
  writeFileSync(join(SHOTS, name), png);
  return png;
}

const jobOf = (page) => page.evaluate(() => JSON.parse(window.garmentApp.jobJson()));

async function openPreset(env, preset, initScript = null) {
  const opened = await openApp(env.browser.context, `${env.vite.url}?preset=${preset}`, 120_000, initScript);
  assert.equal(opened.ready, 'true', `the ${preset} preset did not load: ${opened.errors}`);
  return opened;
}

const openCow = (env) => openPreset(env, 'cow');
/** The fox preset with its markers and loops cleared (Clear all): clicks land on the bodies, not on handles. */
async function openFox(env) {
  const opened = await openPreset(env, 'fox');
  await opened.page.click('#annotations-clear');
  const job = await jobOf(opened.page);
  assert.deepEqual([job.markers.length, job.loops.length], [0, 0]);
  return opened;
}

/** The centre of a viewport, plus an offset in CSS pixels. */
async function viewportPoint(page, side, dx = 0, dy = 0) {
  const box = await page.locator(`[data-testid="viewport-${side}"]`).boundingBox();
  return { x: box.x + box.width / 2 + dx, y: box.y + box.height / 2 + dy };
}

/**
 * An init script: records every WebAssembly compile or instantiation on the page's main thread in
 * `window.__mainThreadWasm` (the solver's wasm belongs in the workers, which this does not reach).
 */
function watchMainThreadWasm() {
  if (typeof document === 'undefined') return;
  const calls = (window.__mainThreadWasm = []);
  const wasm = WebAssembly;
  for (const name of ['compile', 'compileStreaming', 'instantiate', 'instantiateStreaming']) {
    const original = wasm[name];
    if (typeof original !== 'function') continue;
    wasm[name] = function (...args) {
      calls.push(name);
      return original.apply(this, args);
    };
  }
  for (const name of ['Module', 'Instance']) {
    wasm[name] = new Proxy(wasm[name], {
      construct(target, args, newTarget) {
        calls.push(name);
        return Reflect.construct(target, args, newTarget);
      },
    });
  }
}

async function click(page, point) {
  await page.mouse.move(point.x, point.y);
  await page.mouse.down();
  await page.mouse.up();
}

/** Share of a viewport's pixels in a print's colour (the checker's blue by default), from a screenshot. */
async function checkerShare(page, png, side, print = 'checker') {
  const rect = (await viewportRects(page))[side === 'source' ? 0 : 1];
  return page.evaluate(
    async ({ dataUrl, rect, print }) => {
      const image = new Image();
      image.src = dataUrl;
      await image.decode();
      const canvas = document.createElement('canvas');
      canvas.width = image.naturalWidth;
      canvas.height = image.naturalHeight;
      const context = canvas.getContext('2d', { willReadFrequently: true });
      context.drawImage(image, 0, 0);
      const scale = image.naturalWidth / window.innerWidth;
      const { data } = context.getImageData(rect.x * scale, rect.y * scale, rect.width * scale, rect.height * scale);
      // the checker's blue, the stripes' teal (green and blue alike, both well above red), the logo's red
      const inPrint = {
        checker: (r, g, b) => b > r + 50 && b > g + 25,
        stripes: (r, g, b) => g > r + 40 && b > r + 40 && Math.abs(g - b) < 40,
        logo: (r, g, b) => r > 120 && r > 2.2 * g && r > 2.2 * b,
      }[print];
      let count = 0;
      for (let k = 0; k < data.length; k += 4) if (inPrint(data[k], data[k + 1], data[k + 2])) count++;
      return count / (data.length / 4);
    },
    { dataUrl: `data:image/png;base64,${png.toString('base64')}`, rect, print },
  );
}

/** Share of a viewport's pixels that differ (by more than 40 in a channel) between two screenshots. */
async function changedShare(page, pngA, pngB, side) {
  const rect = (await viewportRects(page))[side === 'source' ? 0 : 1];
  return page.evaluate(
    async ({ a, b, rect }) => {
      const pixels = async (dataUrl) => {
        const image = new Image();
        image.src = dataUrl;
        await image.decode();
        const canvas = document.createElement('canvas');
        canvas.width = image.naturalWidth;
        canvas.height = image.naturalHeight;
        const context = canvas.getContext('2d', { willReadFrequently: true });
        context.drawImage(image, 0, 0);
        const scale = image.naturalWidth / window.innerWidth;
        return context.getImageData(rect.x * scale, rect.y * scale, rect.width * scale, rect.height * scale).data;
      };
      const [first, second] = [await pixels(a), await pixels(b)];
      let changed = 0;
      for (let k = 0; k < first.length; k += 4) {
        if (Math.abs(first[k] - second[k]) > 40 || Math.abs(first[k + 1] - second[k + 1]) > 40 || Math.abs(first[k + 2] - second[k + 2]) > 40) changed++;
      }
      return changed / (first.length / 4);
    },
    { a: `data:image/png;base64,${pngA.toString('base64')}`, b: `data:image/png;base64,${pngB.toString('base64')}`, rect },
  );
}

/** Runs the transfer from the toolbar and waits for it to finish (done, or the error shown). */
async function transferFromToolbar(page) {
  await page.click('#transfer');
  await page.waitForFunction(() => document.body.dataset.transfer !== 'running', null, { timeout: 120_000 });
  assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'done', await page.locator('#errors').innerText());
}

/** Waits until the result has been made again: a re-solve in the editor or a whole transfer. */
async function resultRefreshed(page, since) {
  await page.waitForFunction(
    (since) => document.body.dataset.transfer !== 'running' && (window.garmentApp.resultUvs()?.join(',') ?? '') !== since,
    since,
    { timeout: 120_000 },
  );
}

/** Drags on a viewport from (dx0, dy0) to (dx1, dy1) off its centre, in `steps` moves. */
async function drag(page, side, [dx0, dy0], [dx1, dy1], steps = 10) {
  const start = await viewportPoint(page, side, dx0, dy0);
  const end = await viewportPoint(page, side, dx1, dy1);
  await page.mouse.move(start.x, start.y);
  await page.mouse.down();
  await page.mouse.move(end.x, end.y, { steps });
  await page.mouse.up();
}

async function clearSession(page) {
  await page.evaluate(async () => {
    localStorage.clear();
    await new Promise((done) => {
      const request = indexedDB.deleteDatabase('garment-transfer');
      request.onsuccess = request.onerror = request.onblocked = () => done();
    });
  });
}

const asset = (path) => readFileSync(join(repoDir, 'public', path));

/** A closed tetrahedron as `NAME.gltf` with its buffer in `NAME.bin`. */
function tetrahedronGltf(name) {
  const positions = new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]);
  const indices = new Uint16Array([0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3]);
  const bin = Buffer.concat([Buffer.from(positions.buffer), Buffer.from(indices.buffer)]);
  const gltf = {
    asset: { version: '2.0' },
    buffers: [{ uri: `${name}.bin`, byteLength: bin.length }],
    bufferViews: [
      { buffer: 0, byteOffset: 0, byteLength: 48, target: 34962 },
      { buffer: 0, byteOffset: 48, byteLength: 24, target: 34963 },
    ],
    accessors: [
      { bufferView: 0, componentType: 5126, count: 4, type: 'VEC3', min: [0, 0, 0], max: [1, 1, 1] },
      { bufferView: 1, componentType: 5123, count: 12, type: 'SCALAR' },
    ],
    meshes: [{ primitives: [{ attributes: { POSITION: 0 }, indices: 1 }] }],
    nodes: [{ mesh: 0 }],
    scenes: [{ nodes: [0] }],
    scene: 0,
  };
  return { [`${name}.gltf`]: Buffer.from(JSON.stringify(gltf)), [`${name}.bin`]: bin };
}

/** Registers the workflow tests; `env` holds `vite` and `browser` once the suite's `before` ran. */
export function workflowTests(env) {
  test("shows the preset's markers and loops on both sides on load", async () => {
    const { page, problems } = await openCow(env);
    const job = await jobOf(page);
    const count = job.markers.length;
    assert.ok(count >= 20, `the preset has only ${count} markers`);
    assert.equal(await page.locator('[data-testid="labels-source"] .marker-label').count(), count);
    assert.equal(await page.locator('[data-testid="labels-target"] .marker-label').count(), count);
    assert.equal(await page.locator('#marker-list li').count(), count);
    // The loops are measured by the solver: every length is a number, every ratio below 1 (a cow is smaller).
    await page.waitForFunction(() => [...document.querySelectorAll('#loop-list td[data-ratio]')].every((cell) => /\d/.test(cell.textContent)));
    const ratios = await page.locator('#loop-list td[data-ratio]').allInnerTexts();
    assert.equal(ratios.length, job.loops.length);
    for (const ratio of ratios) assert.ok(Number(ratio) > 0.1 && Number(ratio) < 1, `loop ratio ${ratio}`);
    // Hovering a marker's row lights it on both sides.
    await page.locator('#marker-list li[data-marker="0"]').hover();
    assert.equal(await page.locator('.marker-label.hot[data-marker="0"]').count(), 2);
    await shoot(page, '01-preset.png');
    assert.deepEqual(problems, []);
    await page.close();
  });

  test('clicks place a marker pair; a drag moves it; undo and redo step one click or drag at a time', async () => {
    const { page, problems } = await openFox(env);
    const before = (await jobOf(page)).markers.length;
    await page.keyboard.press('m');
    assert.equal(await page.evaluate(() => document.body.dataset.tool), 'marker');
    const onSource = await viewportPoint(page, 'source', 0, -20);
    const onTarget = await viewportPoint(page, 'target', 0, 0);
    await click(page, onSource);
    assert.equal(await page.locator('[data-testid="labels-source"] .marker-label.pending').count(), 1);
    await click(page, onTarget);
    let job = await jobOf(page);
    assert.equal(job.markers.length, before + 1);
    const added = job.markers[before];
    for (const value of [...added.source, ...added.target]) assert.ok(Number.isFinite(value));
    assert.equal(await page.locator(`[data-testid="labels-target"] .marker-label[data-marker="${before}"]`).count(), 1);
    const colours = await page
      .locator(`.marker-label[data-marker="${before}"]`)
      .evaluateAll((labels) => labels.map((label) => label.style.getPropertyValue('--marker-color')));
    assert.equal(colours.length, 2);
    assert.equal(colours[0], colours[1], 'a pair has one colour on both sides');

    // Drag the new target marker: one move, from where it was to where the pointer let go.
    await page.mouse.move(onTarget.x, onTarget.y);
    await page.mouse.down();
    await page.mouse.move(onTarget.x + 15, onTarget.y + 25, { steps: 6 });
    await page.mouse.up();
    job = await jobOf(page);
    const moved = job.markers[before].target;
    assert.notDeepEqual(moved, added.target, 'the drag did not move the marker');
    assert.deepEqual(job.markers[before].source, added.source);
    await shoot(page, '02-markers.png');

    await page.keyboard.press('Control+z');
    assert.deepEqual((await jobOf(page)).markers[before].target, added.target, 'undo did not put the marker back');
    await page.keyboard.press('Control+z');
    assert.equal((await jobOf(page)).markers.length, before, 'undo did not remove the pair');
    await page.keyboard.press('Control+Shift+z');
    await page.keyboard.press('Control+Shift+z');
    assert.deepEqual((await jobOf(page)).markers[before].target, moved);

    // Select it with a click and delete it; the list follows.
    await click(page, { x: onTarget.x + 15, y: onTarget.y + 25 });
    await page.keyboard.press('Delete');
    assert.equal((await jobOf(page)).markers.length, before);
    assert.equal(await page.locator('#marker-list li').count(), before);
    assert.deepEqual(problems, []);
    await clearSession(page);
    await page.close();
  });

  test("clicks draw a loop whose length is shown, and it follows a dragged point live", async () => {
    const { page, problems } = await openFox(env);
    const loopsBefore = (await jobOf(page)).loops.length;
    await page.keyboard.press('l');
    await page.fill('#loop-name', 'belly');
    const points = [-30, 0, 30].map((dx) => ({ dx, dy: 10 }));
    for (const { dx, dy } of points) await click(page, await viewportPoint(page, 'source', dx, dy));
    const job = await jobOf(page);
    assert.equal(job.loops.length, loopsBefore + 1);
    const loop = job.loops[loopsBefore];
    assert.equal(loop.name, 'belly');
    assert.equal(loop.source.length, 3);
    // The table is rebuilt on each change: wait on selectors, not on element handles.
    const rowSelector = `#loop-list tr[data-loop="${loopsBefore}"]`;
    const row = page.locator(rowSelector);
    const lengthCell = row.locator('td[data-length="source"]');
    const sourceSelector = `${rowSelector} td[data-length="source"]`;
    await page.waitForFunction(({ selector }) => /^\d/.test(document.querySelector(selector)?.textContent ?? ''), { selector: sourceSelector });
    const length = Number(await lengthCell.innerText());
    assert.ok(length > 0.5, `the loop's length is ${length}`);

    // Drag the middle point down: the length changes while the button is still held.
    const middle = await viewportPoint(page, 'source', 0, 10);
    const was = await lengthCell.innerText();
    await page.mouse.move(middle.x, middle.y);
    await page.mouse.down();
    await page.mouse.move(middle.x, middle.y + 40, { steps: 8 });
    await page.waitForFunction(
      ({ selector, was }) => {
        const text = document.querySelector(selector)?.textContent ?? '';
        return /^\d/.test(text) && text !== was;
      },
      { selector: sourceSelector, was },
      { timeout: 5000 },
    );
    const liveLength = Number(await lengthCell.innerText());
    await page.mouse.up();
    assert.notEqual(liveLength, length, 'the length did not change during the drag');
    const dragged = (await jobOf(page)).loops[loopsBefore].source[1];
    assert.notDeepEqual(dragged, loop.source[1]);

    // Its partner on the target: then the ratio shows.
    for (const dx of [-30, 0, 30]) await click(page, await viewportPoint(page, 'target', dx, -30));
    assert.equal((await jobOf(page)).loops[loopsBefore].target.length, 3);
    const targetCell = row.locator('td[data-length="target"]');
    await page.waitForFunction(
      ({ selector }) => !['…', '–', ''].includes(document.querySelector(selector)?.textContent ?? ''),
      { selector: `${rowSelector} td[data-length="target"]` },
    );
    assert.match(await targetCell.innerText(), /^\d/, `the target loop was not measured: ${await targetCell.getAttribute('title')}`);
    assert.match(await row.locator('td[data-ratio]').innerText(), /^\d/);
    await shoot(page, '03-loops.png');
    await page.keyboard.press('Control+z');
    assert.equal((await jobOf(page)).loops[loopsBefore].target.length, 2, 'one undo removes one click');
    assert.deepEqual(problems, []);
    await clearSession(page);
    await page.close();
  });

  test('transfer runs in the worker with a bar per stage, can be cancelled, and never blocks the page', async () => {
    const { page, problems } = await openPreset(env, 'cow', watchMainThreadWasm);
    // Cancel a first run mid-way: the session (meshes, markers) stays.
    await page.click('#transfer');
    await page.waitForSelector('#stages .stage[data-stage="correspondence"][data-state="running"]', { timeout: 30_000 });
    await page.click('#cancel');
    await page.waitForFunction(() => document.body.dataset.transfer === 'cancelled');
    assert.equal(await page.locator('#side-source').getAttribute('data-state'), 'ready');

    await page.evaluate(() => {
      // every stage whose bar showed as running (the progress lines arrive one message each)
      window.__stagesSeen = new Set();
      new MutationObserver(() => {
        for (const row of document.querySelectorAll('#stages .stage[data-state="running"]')) window.__stagesSeen.add(row.dataset.stage);
      }).observe(document.querySelector('#stages'), { childList: true, subtree: true });
      // scripted events handled while the transfer runs, and the stages running when they were
      window.__pings = { handled: 0, stages: new Set() };
      document.body.addEventListener('garment-ping', () => {
        if (document.body.dataset.transfer !== 'running') return;
        window.__pings.handled++;
        for (const row of document.querySelectorAll('#stages .stage[data-state="running"]')) window.__pings.stages.add(row.dataset.stage);
      });
    });
    await page.click('#transfer');
    // While the solver works, the page keeps handling events: one scripted event after another until
    // the run ends. A solver on the main thread would hold every one until it had finished, and then
    // none would count as handled during the transfer. (The pause only spares the machine.)
    let sent = 0;
    const workers = new Set();
    while ((await page.evaluate(() => document.body.dataset.transfer)) === 'running' && sent < 5000) {
      for (const worker of page.workers()) workers.add(worker.url());
      await page.dispatchEvent('body', 'garment-ping');
      sent++;
      await page.waitForTimeout(20);
    }
    await page.waitForFunction(() => document.body.dataset.transfer !== 'running', null, { timeout: 120_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'done', await page.locator('#errors').innerText());
    const pings = await page.evaluate(() => ({ handled: window.__pings.handled, stages: [...window.__pings.stages] }));
    assert.ok(pings.handled >= 3, `the page handled ${pings.handled} of ${sent} scripted events while the transfer ran`);
    assert.ok(pings.stages.includes('correspondence'), `no scripted event was handled during the correspondence: only during ${pings.stages.join(', ') || 'none'}`);
    // The solver's wasm lives in the workers: none on the main thread, and the transfer had its worker.
    assert.deepEqual(await page.evaluate(() => window.__mainThreadWasm), [], 'WebAssembly compiled or instantiated on the main thread');
    assert.ok([...workers].some((url) => /transfer-worker/.test(url)), `no transfer worker during the run: ${[...workers].join(', ')}`);
    // A bar per stage, each seen running in turn, all done at the end.
    const seen = await page.evaluate(() => [...window.__stagesSeen]);
    const stages = await page.locator('#stages .stage').evaluateAll((rows) => rows.map((row) => row.dataset.stage));
    for (const stage of ['scale', 'correspondence', ...stages]) assert.ok(seen.includes(stage), `stage ${stage} never showed as running: ${seen}`);
    assert.equal(await page.locator('#stages .stage[data-state="done"]').count(), stages.length);

    // The result on the target, checkered; the report's figures beside it.
    const png = await shoot(page, '04-transfer.png');
    writeFileSync(join(repoDir, 'docs/screenshot.png'), png);
    const share = await checkerShare(page, png, 'target');
    assert.ok(share > 0.01, `only ${(share * 100).toFixed(2)}% of the target view shows the checker`);
    const report = await page.locator('[data-testid="report"]').innerText();
    assert.match(report, /Correspondence/);
    assert.match(report, /penetration rate/);
    const glbMagic = await page.evaluate(async () => {
      const link = document.querySelector('#export-result');
      const bytes = new Uint8Array(await (await fetch(link.href)).arrayBuffer());
      return String.fromCharCode(...bytes.subarray(0, 4));
    });
    assert.equal(glbMagic, 'glTF');
    assert.deepEqual(problems, []);
    await page.close();
  });

  test('a brush stroke on the result adds weight dabs (one undo step) and re-solves the UVs: the texture visibly changes', async () => {
    const { page, problems } = await openCow(env);
    await transferFromToolbar(page);
    const before = await page.screenshot();
    const uvsBefore = (await page.evaluate(() => window.garmentApp.resultUvs())).join(',');
    const glbBefore = await page.evaluate(async () => [...new Uint8Array(await (await fetch(document.querySelector('#export-result').href)).arrayBuffer())].join(','));

    // Paint across the shirt's back (the middle of the target view): strength 30, a big radius.
    await page.keyboard.press('b');
    assert.equal(await page.evaluate(() => document.body.dataset.tool), 'brush');
    await page.evaluate(() => {
      for (const [selector, value] of [['#brush-strength', '30'], ['#brush-radius', '0.12']]) {
        const slider = document.querySelector(selector);
        slider.value = value;
        slider.dispatchEvent(new Event('input', { bubbles: true }));
      }
    });
    assert.match(await page.locator('#brush-radius-value').innerText(), /12\.0% of the garment/);
    const cameraAt = () => page.evaluate(() => window.garmentApp.app.parts.viewports.target.camera.position.toArray());
    const camera = await cameraAt();
    await drag(page, 'target', [-50, 50], [50, 50], 12);
    // The stroke held the camera still: the pixels compared below differ by the texture alone.
    assert.deepEqual(await cameraAt(), camera, 'the camera moved during the stroke');
    const job = await jobOf(page);
    assert.ok(job.texture_weights.length >= 3, `${job.texture_weights.length} dabs from a stroke`);
    for (const dab of job.texture_weights) {
      assert.equal(dab.garment, 0);
      assert.equal(dab.weight, 30);
      assert.ok(dab.radius > 0 && dab.center.every(Number.isFinite));
    }
    // The dabs are in the source garment's coordinates: on the human's shirt, not on the cow.
    const shirt = await page.evaluate(() => window.garmentApp.app.state.sides.source.assets.find((asset) => asset.role === 'garment').info);
    for (const dab of job.texture_weights) {
      for (let axis = 0; axis < 3; axis++) {
        assert.ok(dab.center[axis] >= shirt.bbox_min[axis] - 1e-3 && dab.center[axis] <= shirt.bbox_max[axis] + 1e-3, `dab ${dab.center} is outside the shirt`);
      }
    }
    await page.waitForFunction(() => document.body.dataset.texture === 'solved', null, { timeout: 60_000 });
    await shoot(page, '08-brush.png');
    assert.match(await page.locator('#dab-count').innerText(), new RegExp(`${job.texture_weights.length} weight dabs`));

    // The UVs and the download changed; without the brush's tint the texture on screen differs.
    const uvsAfter = await page.evaluate(() => window.garmentApp.resultUvs());
    const moved = uvsAfter.filter((u, k) => Math.abs(u - Number(uvsBefore.split(',')[k])) > 1e-3).length;
    assert.ok(moved > 20, `only ${moved} UV coordinates moved`);
    const glbAfter = await page.evaluate(async () => [...new Uint8Array(await (await fetch(document.querySelector('#export-result').href)).arrayBuffer())].join(','));
    assert.notEqual(glbAfter, glbBefore, 'the downloaded glb kept the old UVs');
    await page.keyboard.press('v');
    await page.waitForTimeout(200);
    const changed = await changedShare(page, before, await page.screenshot(), 'target');
    assert.ok(changed > 0.005, `the brush changed only ${(changed * 100).toFixed(2)}% of the target view`);

    // One undo removes the whole stroke.
    await page.keyboard.press('Control+z');
    assert.deepEqual((await jobOf(page)).texture_weights, []);
    assert.deepEqual(problems, []);
    await clearSession(page);
    await page.close();
  });

  test('after a transfer: the texture before the texture stage, the distortion and penetration heat maps, the scale field on the source', async () => {
    const { page, problems } = await openCow(env);
    await transferFromToolbar(page);
    const plain = await page.screenshot();
    await page.check('#show-before');
    await page.waitForTimeout(200);
    assert.ok((await changedShare(page, plain, await page.screenshot(), 'target')) > 0.005, 'the before/after toggle changed nothing');
    await page.uncheck('#show-before');

    await page.check('input[name="heat"][value="distortion"]');
    await page.waitForFunction(() => /area-weighted mean/.test(document.querySelector('#legend').textContent));
    const legend = await page.locator('#legend').innerText();
    const mean = Number(/anisotropy ([\d.]+) \(area-weighted mean\)/.exec(legend)[1]);
    // computed in the page from the drawn buffers, by SPEC 5's definition: the report's figure
    const reportedAnisotropy = await page.evaluate(() => window.garmentApp.app.lastResult.report.metrics[0].texture_anisotropy);
    assert.ok(Math.abs(mean - reportedAnisotropy) < 0.01 * reportedAnisotropy, `anisotropy ${mean} here, ${reportedAnisotropy} in the report`);
    await page.locator('#view-panel').scrollIntoViewIfNeeded();
    const distortion = await shoot(page, '09-distortion.png');
    assert.ok((await changedShare(page, plain, distortion, 'target')) > 0.01, 'the distortion map is not drawn');

    await page.check('input[name="heat"][value="penetration"]');
    await page.waitForFunction(() => /garment render vertices inside/.test(document.querySelector('#legend').textContent));
    const [inside, total] = /(\d+) of (\d+) garment render vertices/.exec(await page.locator('#legend').innerText()).slice(1).map(Number);
    const reported = await page.evaluate(() => window.garmentApp.app.lastResult.report.metrics[0].penetration_rate);
    // same test (signed distance below -0.001 D), counted per render vertex: within a few percent
    assert.ok(Math.abs(inside / total - reported) < 0.05, `${inside} of ${total} inside here, the report's rate ${reported}`);

    await page.check('input[name="heat"][value="none"]');
    await page.check('#show-scale');
    await page.waitForFunction(() => /scale field on the source body: [\d.]+/.test(document.querySelector('#legend').textContent));
    const scale = await shoot(page, '10-scale-field.png');
    assert.ok((await changedShare(page, plain, scale, 'source')) > 0.05, 'the scale field is not drawn on the source body');
    const [low, high] = /([\d.]+) \(blue\) … ([\d.]+) \(red\)/.exec(await page.locator('#legend').innerText()).slice(1).map(Number);
    const field = await page.evaluate(() => window.garmentApp.app.lastResult.report.scale);
    assert.ok(Math.abs(low - field.min) < 0.01 * field.min && Math.abs(high - field.max) < 0.01 * field.max, `legend ${low}…${high}, report ${field.min}…${field.max}`);
    assert.deepEqual(problems, []);
    await clearSession(page);
    await page.close();
  });

  test('the logo print: shown on the source, and dragged with the brush the first dab moves and the logo follows on the result', async () => {
    const { page, problems } = await openCow(env);
    const checkered = await page.screenshot();
    await page.selectOption('#texture-select', 'logo');
    await page.waitForFunction(() => document.querySelector('#side-source').dataset.state === 'ready');
    assert.equal((await jobOf(page)).garments[0].texture, 'logo');
    await page.waitForTimeout(200);
    // The shirt's checker gave way to the light fabric with the logo.
    assert.ok((await changedShare(page, checkered, await page.screenshot(), 'source')) > 0.01, 'the source shirt still looks as it did');
    await transferFromToolbar(page);
    await page.keyboard.press('b');
    await page.check('input[name="brush-mode"][value="logo"]');
    const uvs = (await page.evaluate(() => window.garmentApp.resultUvs())).join(',');
    await drag(page, 'target', [-30, 40], [10, 60], 6);
    const dabs = (await jobOf(page)).texture_weights;
    assert.equal(dabs.length, 1, 'moving the logo places one dab');
    await resultRefreshed(page, uvs);
    await page.keyboard.press('v');
    await page.waitForTimeout(200);
    const png = await shoot(page, '11-logo.png');
    // The logo's red ink on the result, beyond the red the markers' labels had on the checker view.
    const [before, after] = [await checkerShare(page, checkered, 'target', 'logo'), await checkerShare(page, png, 'target', 'logo')];
    assert.ok(after - before > 0.003, `the logo's red ink covers ${((after - before) * 100).toFixed(3)}% of the target view`);
    assert.deepEqual(problems, []);
    await clearSession(page);
    await page.close();
  });

  test("the user's own image as the print: shown on the shirt, kept as a dropped file, a file that is no image refused by name", async () => {
    const { page, problems } = await openCow(env);
    const checkered = await page.screenshot();
    await page.setInputFiles('#texture-file', { name: 'notes.png', mimeType: 'image/png', buffer: Buffer.from('not an image at all') });
    await page.waitForFunction(() => /Cannot use notes\.png as the garment's texture: it is not a PNG or JPEG image/.test(document.querySelector('#errors').textContent));
    assert.equal((await jobOf(page)).garments[0].texture, 'checker');
    await page.setInputFiles('#texture-file', { name: 'my-print.png', mimeType: 'image/png', buffer: asset('assets/quadrupeds/spot/spot.png') });
    await page.waitForFunction(() => JSON.parse(window.garmentApp.jobJson()).garments[0].texture === 'my-print.png');
    await page.waitForFunction(() => document.querySelector('#side-source').dataset.state === 'ready');
    await page.waitForTimeout(200);
    assert.match(await page.locator('#texture-select option:checked').innerText(), /image: my-print\.png/);
    assert.ok((await changedShare(page, checkered, await page.screenshot(), 'source')) > 0.01, 'the shirt does not show the image');
    // The image is one of the job's dropped files: a link names it, with its hash.
    await page.click('#share');
    await page.waitForFunction(() => /sha256=my-print\.png:[0-9a-f]{64}$/.test(document.querySelector('#share-link').value));
    assert.deepEqual(problems, []);
    await clearSession(page);
    await page.close();
  });

  test('dropping the shirt, the body and the cow fills the three slots; a broken file is named and the app carries on', async () => {
    const { page } = await openCow(env);
    await dropFiles(page, '[data-testid="viewport-source"]', {
      'my_body.obj': asset('assets/human/makehuman_base.obj'),
      'shirt.obj': asset('assets/garments/shirt.obj'),
      'my_cow.obj': asset('assets/quadrupeds/spot/spot.obj'),
    });
    await page.waitForFunction(() => document.querySelector('[data-slot="target_body"]')?.textContent.includes('my_cow'));
    await page.waitForFunction(() => document.body.dataset.ready !== 'false', null, { timeout: 60_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.ready), 'true', await page.locator('#errors').innerText());
    assert.match(await page.locator('[data-slot="source_body"]').innerText(), /my_body \(dropped\)/);
    assert.match(await page.locator('[data-slot="garments"]').innerText(), /shirt \(dropped\)/);
    assert.match(await page.locator('[data-slot="target_body"]').innerText(), /my_cow \(dropped\)/);
    const job = await jobOf(page);
    assert.deepEqual([job.source_body.uri, job.garments[0].uri, job.target_body.uri], ['my_body.obj', 'shirt.obj', 'my_cow.obj']);
    assert.equal(await page.locator('[data-testid="figures-target"] [data-mesh="my_cow"] dd[data-figure="vertices"]').innerText(), '2,930');

    await dropFiles(page, 'main', { 'broken.obj': Buffer.from('v 0 0 0\nf 1 2 3\n') });
    await page.waitForFunction(() => /broken\.obj/.test(document.querySelector('#errors').textContent));
    assert.match(await page.locator('#errors').innerText(), /Cannot load: broken\.obj/);
    assert.equal((await jobOf(page)).target_body.uri, 'my_cow.obj', 'a broken drop changed the job');
    await shoot(page, '05-drop.png');

    // Still usable: the dropped files transfer (the transfer worker gets them from the page).
    await page.click('#transfer');
    await page.waitForFunction(() => document.body.dataset.transfer !== 'running', null, { timeout: 120_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'done', await page.locator('#errors').innerText());

    // A reload restores the dropped files too (kept in IndexedDB, never uploaded).
    await page.waitForTimeout(400);
    await page.reload();
    await page.waitForFunction(() => document.body.dataset.ready !== 'false', null, { timeout: 120_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.ready), 'true', await page.locator('#errors').innerText());
    assert.match(await page.locator('[data-slot="target_body"]').innerText(), /my_cow \(dropped\)/);
    assert.deepEqual((await jobOf(page)).target_body, { uri: 'my_cow.obj' });

    // A .gltf finds its .bin among the files dropped with it; dropped on the target, it goes there.
    await dropFiles(page, '[data-testid="viewport-target"]', tetrahedronGltf('tetra'));
    await page.waitForFunction(() => document.querySelector('[data-slot="target_body"]')?.textContent.includes('tetra'));
    await page.waitForFunction(() => document.body.dataset.ready !== 'false', null, { timeout: 60_000 });
    assert.equal(await page.locator('[data-testid="figures-target"] dd[data-figure="vertices"]').innerText(), '4');
    assert.equal(await page.locator('[data-testid="figures-target"] dd[data-figure="closed"]').innerText(), 'yes');

    // A link to a job with dropped files, opened elsewhere, asks for exactly those files; dropped, they load.
    await page.click('#share');
    await page.waitForFunction(() => /sha256=/.test(document.querySelector('#share-link').value));
    const link = await page.locator('#share-link').inputValue();
    assert.match(link, /&sha256=my_body\.obj:[0-9a-f]{64},shirt\.obj:[0-9a-f]{64},tetra\.gltf:[0-9a-f]{64}$/);
    const linkedJob = await jobOf(page);
    await clearSession(page);
    await page.close();
    const elsewhere = await env.browser.context.newPage();
    await elsewhere.goto(link);
    await elsewhere.waitForFunction(() => document.body.dataset.ready !== 'false', null, { timeout: 60_000 });
    assert.equal(await elsewhere.evaluate(() => document.body.dataset.ready), 'error');
    assert.match(await elsewhere.locator('#errors').innerText(), /names files from the computer it was made on: my_body\.obj, shirt\.obj, tetra\.gltf\./);
    assert.match(await elsewhere.locator('#errors').innerText(), /checks their content \(SHA-256\): my_body\.obj [0-9a-f]{12}…/);
    // Another file of the same name is refused, named, and the job is untouched.
    await dropFiles(elsewhere, 'main', { 'shirt.obj': asset('assets/human/makehuman_base.obj') });
    await elsewhere.waitForFunction(() => /Cannot use shirt\.obj: it is not the file the link names/.test(document.querySelector('#errors').textContent));
    assert.deepEqual(await jobOf(elsewhere), linkedJob);
    await dropFiles(elsewhere, 'main', {
      ...tetrahedronGltf('tetra'),
      'my_body.obj': asset('assets/human/makehuman_base.obj'),
      'shirt.obj': asset('assets/garments/shirt.obj'),
    });
    await elsewhere.waitForFunction(() => document.body.dataset.ready === 'true', null, { timeout: 60_000 });
    assert.deepEqual(await jobOf(elsewhere), linkedJob, 'dropping the asked-for files changed the job');
    await clearSession(elsewhere);
    await elsewhere.close();
  });

  test('a share link made from an edited state opens the same job in a fresh page, and recomputes the result', async () => {
    const { page } = await openCow(env);
    await page.locator('#marker-list li[data-marker="2"] button.remove').click();
    await page.locator('#loop-list tr[data-loop="0"] input').fill('bust');
    await page.locator('#loop-list tr[data-loop="0"] input').press('Enter');
    await page.locator('#loop-list tr[data-loop="1"] select').selectOption('tape');
    await page.selectOption('#texture-select', 'stripes');
    const edited = await jobOf(page);
    assert.equal(edited.garments[0].texture, 'stripes');
    assert.equal(edited.loops[0].name, 'bust');
    assert.equal(edited.loops[1].measure, 'tape');
    await page.click('#share');
    const link = await page.locator('#share-link').inputValue();
    assert.match(link, /#job=[\w-]+$/);
    await clearSession(page);
    await page.close();

    const fresh = await env.browser.context.newPage();
    await fresh.goto(link);
    await fresh.waitForFunction(() => document.body.dataset.ready !== 'false', null, { timeout: 120_000 });
    assert.deepEqual(await jobOf(fresh), edited);
    await fresh.waitForFunction(() => ['done', 'failed'].includes(document.body.dataset.transfer), null, { timeout: 120_000 });
    assert.equal(await fresh.evaluate(() => document.body.dataset.transfer), 'done', await fresh.locator('#errors').innerText());
    const png = await shoot(fresh, '06-share-link.png');
    assert.ok((await checkerShare(fresh, png, 'target', 'stripes')) > 0.01, 'the linked job shows no transferred garment in stripes');
    assert.match(await fresh.locator('[data-testid="report"]').innerText(), /bust/);
    await clearSession(fresh);
    await fresh.close();
  });

  test('exports and imports the job; a reload restores the session; errors stay in the page; ? shows the keys', async () => {
    const { page } = await openCow(env);
    page.on('dialog', (dialog) => assert.fail(`a dialog opened: ${dialog.message()}`));
    await page.locator('#marker-list li[data-marker="0"] button.remove').click();
    const edited = await jobOf(page);
    const exported = await page.evaluate(async () => (await fetch(document.querySelector('#export-job').href)).text());
    assert.deepEqual(JSON.parse(exported), edited);

    // Import a job with no markers: one undo step back to the edited one.
    const imported = { ...edited, markers: [] };
    await page.setInputFiles('#open-files', { name: 'mine.job.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify(imported)) });
    await page.waitForFunction(() => document.querySelectorAll('#marker-list li').length === 0);
    await page.keyboard.press('Control+z');
    assert.deepEqual(await jobOf(page), edited);
    await page.setInputFiles('#open-files', { name: 'bad.job.json', mimeType: 'application/json', buffer: Buffer.from('{"version": 1, "colour": 3}') });
    await page.waitForFunction(() => /bad\.job\.json: unknown key "colour"/.test(document.querySelector('#errors').textContent));

    // Autosave: a reload (the URL no longer names the preset) comes back to the same job.
    await page.waitForTimeout(400);
    assert.doesNotMatch(page.url(), /preset=/);
    await page.reload();
    await page.waitForFunction(() => document.body.dataset.ready !== 'false', null, { timeout: 120_000 });
    assert.deepEqual(await jobOf(page), edited);

    await page.keyboard.press('?');
    assert.equal(await page.locator('#help').isVisible(), true);
    assert.match(await page.locator('#help').innerText(), /Ctrl\+Z/);
    await shoot(page, '07-help.png');
    await page.keyboard.press('Escape');
    assert.equal(await page.locator('#help').isVisible(), false);
    await clearSession(page);
    await page.close();
  });
}
