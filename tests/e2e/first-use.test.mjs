// End to end, the app as a new user meets it (issue 23): the download is always the result on
// screen, every demo in public/presets/ opens with its markers and loops and transfers, a new
// character's body asks what to do with the old markers, markers keep their names and colours, a
// click beside a marker places a new one, errors and the status line speak the user's words, and
// the progress strip stays in sight during a transfer.
import assert from 'node:assert/strict';
import { readFileSync, readdirSync } from 'node:fs';
import { join } from 'node:path';
import { describe, test } from 'node:test';
import validator from 'gltf-validator';
import { dropFiles, openApp, repoDir, withAppServer } from './harness.mjs';

const jobOf = (page) => page.evaluate(() => JSON.parse(window.garmentApp.jobJson()));
const PRESET_DIR = join(repoDir, 'public/presets');

async function waitReady(page) {
  await page.waitForFunction(() => document.body.dataset.ready !== 'false', null, { timeout: 120_000 });
  assert.equal(await page.evaluate(() => document.body.dataset.ready), 'true', await page.locator('#errors').innerText());
}

async function transfer(page) {
  await page.click('#transfer');
  await page.waitForFunction(() => !['running', 'idle'].includes(document.body.dataset.transfer), null, { timeout: 180_000 });
  return page.evaluate(() => document.body.dataset.transfer);
}

/** The vertex count of every mesh in a .glb (the sum of its primitives' POSITION counts). */
function glbVertexCounts(bytes) {
  const buffer = Buffer.from(bytes);
  assert.equal(buffer.toString('latin1', 0, 4), 'glTF');
  const gltf = glbJson(buffer);
  return gltf.meshes.map((mesh) => mesh.primitives.reduce((sum, primitive) => sum + gltf.accessors[primitive.attributes.POSITION].count, 0));
}

function glbJson(buffer) {
  return JSON.parse(buffer.toString('utf8', 20, 20 + buffer.readUInt32LE(12)));
}

/** The binary chunk's bytes of a .glb. */
function glbBin(buffer) {
  const start = 20 + buffer.readUInt32LE(12);
  return buffer.subarray(start + 8, start + 8 + buffer.readUInt32LE(start));
}

/** Width and height of the .glb's first image (a PNG: its IHDR). */
function glbImageSize(bytes) {
  const buffer = Buffer.from(bytes);
  const gltf = glbJson(buffer);
  const view = gltf.bufferViews[gltf.images[0].bufferView];
  const png = glbBin(buffer).subarray(view.byteOffset ?? 0, (view.byteOffset ?? 0) + view.byteLength);
  assert.equal(png.toString('latin1', 1, 4), 'PNG');
  return [png.readUInt32BE(16), png.readUInt32BE(20)];
}

/** TEXCOORD_0 of the .glb's first primitive (float VEC2, tightly packed). */
function glbFirstUvs(bytes) {
  const buffer = Buffer.from(bytes);
  const gltf = glbJson(buffer);
  const accessor = gltf.accessors[gltf.meshes[0].primitives[0].attributes.TEXCOORD_0];
  const view = gltf.bufferViews[accessor.bufferView];
  const bin = glbBin(buffer);
  const offset = (view.byteOffset ?? 0) + (accessor.byteOffset ?? 0);
  return Array.from(new Float32Array(bin.buffer.slice(bin.byteOffset + offset, bin.byteOffset + offset + accessor.count * 8)));
}

/** What the target view draws: each mesh's render vertex count, body first, then the result's garments. */
const shownVertexCounts = (page) =>
  page.evaluate(() => window.garmentApp.app.parts.viewports.target.contents.map((view) => view.object.geometry.getAttribute('position').count));

async function resultLinkState(page) {
  return page.evaluate(() => {
    const link = document.querySelector('#export-result');
    return { disabled: link.getAttribute('aria-disabled'), href: link.getAttribute('href') };
  });
}

async function downloadResult(page) {
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#export-result')]);
  return readFileSync(await download.path());
}

describe('the app as a new user meets it (issue 23)', { timeout: 900_000 }, () => {
  const server = withAppServer();

  test('Result ↓ is disabled once the result on screen is not the current job\'s, and downloads what is on screen, print included', async () => {
    const { page, ready, errors, problems } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    assert.equal(await transfer(page), 'done', await page.locator('#errors').innerText());
    assert.equal((await resultLinkState(page)).disabled, 'false');

    // Another demo: the cow's result is gone from the view and from the button.
    await page.selectOption('#preset-select', 'fox');
    await waitReady(page);
    assert.deepEqual(await resultLinkState(page), { disabled: 'true', href: null });
    assert.equal(await page.evaluate(() => window.garmentApp.app.hasResult), false);

    // The fox's own result, with its body: the file holds what the target view shows.
    assert.equal(await transfer(page), 'done', await page.locator('#errors').innerText());
    await page.check('#export-with-body');
    const shown = await shownVertexCounts(page);
    const downloaded = await downloadResult(page);
    const file = glbVertexCounts(downloaded);
    assert.equal(shown.length, 2, `the target view shows ${shown.length} meshes`);
    // the file: the garment, then the target body (SPEC 3: its last node)
    assert.deepEqual(file, [shown[1], shown[0]], `the download's meshes have ${file} vertices, the view shows ${shown}`);
    console.log(`# fox demo: download ${file.join(' + ')} vertices (garment + body), as shown`);
    // and the print on screen is the file's: its image, at its density, on its UVs
    const drawn = await page.evaluate(() => {
      const view = window.garmentApp.app.parts.viewports.target.contents.find((v) => v.object.name === 'result');
      const texture = view.currentTexture;
      return { repeat: [texture.repeat.x, texture.repeat.y], size: [texture.image.width, texture.image.height], uvs: window.garmentApp.resultUvs() };
    });
    const image = glbImageSize(downloaded);
    assert.deepEqual(drawn.repeat, [1, 1], `the preview repeats the print ${drawn.repeat} times, the export once`);
    assert.deepEqual(drawn.size, image, `the preview's print is ${drawn.size} pixels, the export's ${image}`);
    const fileUvs = glbFirstUvs(downloaded);
    assert.equal(drawn.uvs.length, fileUvs.length);
    assert.ok(drawn.uvs.every((u, k) => Math.abs(u - fileUvs[k]) < 1e-6), 'the drawn UVs are not the downloaded ones');

    // A new target dropped: the fox's result goes too.
    await dropFiles(page, '#side-target', { 'spot.obj': readFileSync(join(repoDir, 'public/assets/quadrupeds/spot/spot.obj')) });
    await page.waitForFunction(() => JSON.parse(window.garmentApp.jobJson()).target_body.uri === 'spot.obj', null, { timeout: 60_000 });
    await waitReady(page);
    assert.deepEqual(await resultLinkState(page), { disabled: 'true', href: null });

    // Opening a job file: the same.
    assert.equal(await transfer(page), 'failed', 'the fox markers on the cow should not transfer');
    await page.click('#annotations-clear');
    await page.selectOption('#preset-select', 'cow');
    await waitReady(page);
    assert.equal(await transfer(page), 'done');
    await dropFiles(page, 'main', { 'fox.job.json': readFileSync(join(PRESET_DIR, 'shirt-human-to-fox.job.json')) });
    await page.waitForFunction(() => /Fox\.glb$/.test(JSON.parse(window.garmentApp.jobJson()).target_body.uri), null, { timeout: 60_000 });
    await waitReady(page);
    assert.deepEqual(await resultLinkState(page), { disabled: 'true', href: null });
    assert.deepEqual(problems, []);
    await page.close();
  });

  test('every preset in public/presets/ is in the Demo menu, opens with its markers and loops, transfers, and downloads what is on screen, valid', async () => {
    const files = readdirSync(PRESET_DIR).filter((name) => name.endsWith('.job.json'));
    const { page, ready, errors, problems } = await openApp(server.browser.context, server.vite.url);
    assert.equal(ready, 'true', errors);
    const options = await page.locator('#preset-select option:not([disabled])').evaluateAll((list) => list.map((o) => o.value));
    assert.equal(options.length, files.length, `the Demo menu has ${options.length} entries, public/presets/ ${files.length} jobs`);
    const opened = new Set();
    for (const id of options) {
      await page.selectOption('#preset-select', id);
      await waitReady(page);
      const job = await jobOf(page);
      const file = files.find((name) => {
        const preset = JSON.parse(readFileSync(join(PRESET_DIR, name), 'utf8'));
        return preset.target_body.uri.endsWith(job.target_body.uri.replace(/^.*assets\//, 'assets/')) && preset.garments.length === job.garments.length && preset.garments.every((g, k) => g.uri.endsWith(job.garments[k].uri.replace(/^.*assets\//, 'assets/')));
      });
      assert.ok(file, `demo ${id} is none of the preset jobs`);
      opened.add(file);
      const preset = JSON.parse(readFileSync(join(PRESET_DIR, file), 'utf8'));
      assert.equal(job.markers.length, preset.markers.length, `${id}: markers`);
      assert.equal(job.loops.length, preset.loops.length, `${id}: loops`);
      assert.equal(await page.locator('#marker-list li').count(), preset.markers.length);
      assert.equal(await page.locator('#loop-list tbody tr').count(), preset.loops.length);
      assert.equal(await page.locator('[data-testid="labels-target"] .marker-label').count(), preset.markers.length);
      // markers carry the preset's names
      assert.deepEqual(await page.locator('#marker-list input.name').evaluateAll((inputs) => inputs.map((i) => i.value)), preset.markers.map((m) => m.name ?? ''));
      {
        const started = Date.now();
        assert.equal(await transfer(page), 'done', `${id}: ${await page.locator('#errors').innerText()}`);
        console.log(`# ${id}: transferred in ${Date.now() - started} ms (browser, this machine)`);
        assert.equal(await page.evaluate(() => window.garmentApp.app.hasResult), true);
      }
      // the download, with the body: the file the view shows (garments, then the body: SPEC 3),
      // clean by the Khronos validator
      await page.check('#export-with-body');
      const shown = await shownVertexCounts(page);
      const downloaded = await downloadResult(page);
      assert.deepEqual(glbVertexCounts(downloaded), [...shown.slice(1), shown[0]], `${id}: the download's meshes against the view's ${shown}`);
      const report = await validator.validateBytes(new Uint8Array(downloaded), { maxIssues: 50 });
      assert.equal(report.issues.numErrors, 0, `${id}: ${JSON.stringify(report.issues.messages.filter((m) => m.severity === 0))}`);
      console.log(`# ${id}: download ${glbVertexCounts(downloaded).join(' + ')} vertices, as shown, 0 validator errors`);
    }
    assert.equal(opened.size, files.length, `opened ${[...opened]}`);
    assert.deepEqual(problems, []);
    await page.close();
  });

  test('a new target body asks to keep or clear the markers and loops; clear is one undo step', async () => {
    const { page, ready, errors } = await openApp(server.browser.context, `${server.vite.url}?preset=fox`);
    assert.equal(ready, 'true', errors);
    const before = await jobOf(page);
    assert.ok(before.markers.length >= 3 && before.loops.length >= 1);
    assert.equal(await page.locator('#annotations-choice').isVisible(), false);
    await dropFiles(page, '#side-target', { 'spot.obj': readFileSync(join(repoDir, 'public/assets/quadrupeds/spot/spot.obj')) });
    await page.waitForSelector('#annotations-choice:not([hidden])', { timeout: 60_000 });
    const question = await page.locator('#annotations-choice').innerText();
    assert.match(question, new RegExp(`target body is now spot\\.obj \\(was Fox\\)\\. The ${before.markers.length} markers and ${before.loops.length} loops were placed on the old body`));

    // Keep: they stay, and a transfer says in words what is wrong, naming the loop and the new body.
    await page.click('#annotations-keep');
    assert.equal(await page.locator('#annotations-choice').isVisible(), false);
    assert.equal((await jobOf(page)).markers.length, before.markers.length);
    assert.equal(await transfer(page), 'failed');
    const message = await page.locator('#errors').innerText();
    assert.match(message, /^Cannot transfer: loop '[^']+': point \d+ at \([-\d., ]+\) is not on spot: it is [\d.]+ from its surface, farther than [\d.]+ .*Draw it again on this one, or delete it \(the loop's target side\)/m);
    assert.doesNotMatch(message, /DVec3|Cannot load: job\.json|loop 'loop/);

    // Clear (from the question, asked again by another drop): every marker and loop in one step.
    await page.click('.errors .error button');
    await dropFiles(page, '#side-target', { 'Fox.glb': readFileSync(join(repoDir, 'public/assets/quadrupeds/fox/Fox.glb')) });
    await page.waitForSelector('#annotations-choice:not([hidden])', { timeout: 60_000 });
    await page.click('#annotations-clear-new');
    let job = await jobOf(page);
    assert.deepEqual([job.markers.length, job.loops.length], [0, 0]);
    assert.equal(await page.locator('#marker-list li').count(), 0);
    assert.equal(await page.locator('#annotations-clear').isDisabled(), true);
    await page.keyboard.press('Control+z');
    job = await jobOf(page);
    assert.deepEqual([job.markers.length, job.loops.length], [before.markers.length, before.loops.length], 'one undo brings every marker and loop back');
    assert.equal(job.target_body.uri, 'Fox.glb', 'the undo took back the clear only, not the drop');
    // Transfer with fewer than 3 markers is refused before it starts, in the app's words.
    await page.click('#annotations-clear');
    assert.equal(await page.evaluate(() => window.garmentApp.app.transfer()), false);
    assert.match(await page.locator('#errors').innerText(), /Cannot transfer: place at least 3 marker pairs .*the job has 0/);
    await page.close();
  });

  test('markers keep their names and colours when another is deleted; a name is edited in the list; a click beside a marker places a new one', async () => {
    const { page, ready, errors } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    const colourOf = async (name) => {
      const index = (await jobOf(page)).markers.findIndex((marker) => marker.name === name);
      return page.locator(`#marker-list li[data-marker="${index}"] .swatch`).evaluate((swatch) => swatch.style.background);
    };
    const labelColour = (index) => page.locator(`[data-testid="labels-target"] .marker-label[data-marker="${index}"]`).evaluate((label) => label.style.getPropertyValue('--marker-color'));
    const job = await jobOf(page);
    const name5 = job.markers[5].name;
    const colour5 = await colourOf(name5);
    const label5 = await labelColour(5);
    await page.locator('#marker-list li[data-marker="2"] button.remove').click();
    const after = await jobOf(page);
    assert.equal(after.markers[4].name, name5, 'the marker after the deleted one moved up by one');
    assert.equal(await colourOf(name5), colour5, `marker "${name5}" changed colour when marker 3 was deleted`);
    assert.equal(await labelColour(4), label5);

    // Rename marker 1 in the list: one undo step.
    const first = page.locator('#marker-list li[data-marker="0"] input.name');
    await first.fill('my nose');
    await first.press('Enter');
    assert.equal((await jobOf(page)).markers[0].name, 'my nose');
    await first.evaluate((input) => input.blur());
    await page.keyboard.press('Control+z');
    assert.equal((await jobOf(page)).markers[0].name, job.markers[0].name);

    // A click just beside a visible marker's dot (outside it, inside the size hovering gives it)
    // places a new marker; one on the dot selects it.
    await page.keyboard.press('m');
    const spot = await page.evaluate(() => {
      const app = window.garmentApp.app;
      const viewport = app.parts.viewports.source;
      const radius = app.annotations.source.radius;
      const box = viewport.container.getBoundingClientRect();
      const { width, height } = viewport.size;
      const project = (p) => {
        const v = p.clone().project(viewport.camera);
        return { x: ((v.x + 1) / 2) * width, y: ((1 - v.y) / 2) * height };
      };
      for (const [index, marker] of app.job.markers.entries()) {
        const label = document.querySelector(`[data-testid="labels-source"] .marker-label[data-marker="${index}"]`);
        if (!label || label.hidden || label.classList.contains('behind')) continue;
        const centre = app.annotations.source.group.children.find((o) => o.position.x === marker.source[0] && o.position.y === marker.source[1] && o.position.z === marker.source[2]);
        if (!centre) continue;
        const at = project(centre.position);
        const right = centre.position.clone().add(new centre.position.constructor(1, 0, 0).applyQuaternion(viewport.camera.quaternion).multiplyScalar(radius));
        const pixels = Math.hypot(project(right).x - at.x, project(right).y - at.y);
        for (const [dx, dy] of [[1, 0], [-1, 0], [0, 1], [0, -1]]) {
          const beside = { x: at.x + dx * 1.35 * pixels, y: at.y + dy * 1.35 * pixels };
          const others = app.job.markers.every((m, k) => k === index || Math.hypot(...Object.values(project(new centre.position.constructor(...m.source))).map((c, j) => c - [beside.x, beside.y][j])) > 4 * pixels);
          if (others && app.pickBody('source', beside) && app.handleAt('source', at)?.index === index) {
            return { index, pixels, centre: { x: box.x + at.x, y: box.y + at.y }, beside: { x: box.x + beside.x, y: box.y + beside.y } };
          }
        }
      }
      return null;
    });
    assert.ok(spot, 'no visible marker on the source with body beside it');
    const count = (await jobOf(page)).markers.length;
    await page.mouse.move(spot.centre.x, spot.centre.y); // hovering enlarges the dot 1.7 times
    await page.mouse.move(spot.beside.x, spot.beside.y);
    await page.mouse.down();
    await page.mouse.up();
    assert.equal(await page.locator('[data-testid="labels-source"] .marker-label.pending').count(), 1, `a click ${(1.35 * spot.pixels).toFixed(1)} px from marker ${spot.index + 1}'s centre (its dot: ${spot.pixels.toFixed(1)} px) did not place a new marker`);
    await page.keyboard.press('Escape');
    await page.mouse.move(spot.centre.x, spot.centre.y);
    await page.mouse.down();
    await page.mouse.up();
    assert.equal(await page.locator('[data-testid="labels-source"] .marker-label.pending').count(), 0);
    assert.equal(await page.evaluate(() => window.garmentApp.app.markerTool.selected), spot.index);
    assert.equal((await jobOf(page)).markers.length, count);
    await page.close();
  });

  test('your own character: drop it, clear the old markers, place new ones by clicking, transfer, download what is on screen', async () => {
    const { page, ready, errors, problems } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    await dropFiles(page, '#side-target', { 'my-fox.glb': readFileSync(join(repoDir, 'public/assets/quadrupeds/fox/Fox.glb')) });
    await page.waitForSelector('#annotations-choice:not([hidden])', { timeout: 60_000 });
    await waitReady(page);
    await page.click('#annotations-clear-new');
    await page.keyboard.press('m');
    // Offsets from the view's centre in pixels of a view 550 px high; the camera frames each body to
    // the view's height, so they are scaled by it (the figures panels under the views change it).
    // Each point must be on the body (the app's own pick): a miss is named, not a lost marker.
    const at = async (side, dx, dy) => {
      const box = await page.locator(`[data-testid="viewport-${side}"]`).boundingBox();
      const scale = box.height / 550;
      const local = { x: box.width / 2 + dx * scale, y: box.height / 2 + dy * scale };
      const onBody = await page.evaluate(([s, p]) => Boolean(window.garmentApp.app.pickBody(s, p)), [side, local]);
      assert.ok(onBody, `the click at (${dx}, ${dy}) on the ${side} view misses its body`);
      return { x: box.x + local.x, y: box.y + local.y };
    };
    // head, chest, belly, hip on the human; head, chest, belly, rump on the fox (its head to the left in this view)
    const pairs = [
      [[0, -225], [-113, -55]],
      [[0, -70], [-63, 5]],
      [[0, -25], [7, 25]],
      [[-27, 45], [60, -5]],
    ];
    for (const [source, target] of pairs) {
      for (const [side, [dx, dy]] of [['source', source], ['target', target]]) {
        const point = await at(side, dx, dy);
        await page.mouse.move(point.x, point.y);
        await page.mouse.down();
        await page.mouse.up();
      }
    }
    const job = await jobOf(page);
    assert.equal(job.target_body.uri, 'my-fox.glb');
    assert.deepEqual(job.markers.map((m) => m.name), ['marker 1', 'marker 2', 'marker 3', 'marker 4'], 'every click pair placed a named marker');
    assert.equal(await transfer(page), 'done', await page.locator('#errors').innerText());
    await page.check('#export-with-body');
    const shown = await shownVertexCounts(page);
    const file = glbVertexCounts(await downloadResult(page));
    assert.deepEqual(file, [shown[1], shown[0]], `the download's meshes have ${file} vertices, the view shows ${shown}`);
    console.log(`# own character: download ${file.join(' + ')} vertices (garment + body), as shown`);
    assert.deepEqual(problems, []);
    await page.close();
  });

  test('a first visit shows the three first steps; "Got it" hides them for good, the help shows them again', async () => {
    const { page, ready, errors } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    await page.evaluate(() => localStorage.removeItem('garment-transfer:guide'));
    await page.reload();
    await waitReady(page);
    const guide = page.locator('#guide');
    assert.equal(await guide.isVisible(), true);
    const steps = await guide.locator('li').allInnerTexts();
    assert.equal(steps.length, 3);
    assert.match(steps[0], /^Bodies\./);
    assert.match(steps[1], /^Markers and loops\./);
    assert.match(steps[2], /^Transfer \(T\)/);
    await page.click('#guide-close');
    assert.equal(await guide.isVisible(), false);
    await page.reload();
    await waitReady(page);
    assert.equal(await guide.isVisible(), false, 'the guide came back after "Got it" and a reload');
    await page.click('#help-button');
    await page.click('#guide-show');
    assert.equal(await guide.isVisible(), true);
    assert.equal(await page.locator('#help').isVisible(), false);
    await page.close();
  });

  test('status and progress: no stale "Reading …" or "Nothing loaded"; a truncated file named in words; the progress strip in sight during a transfer', async () => {
    const { page, ready, errors } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    const status = () => page.locator('#status').innerText();

    // A job file dropped: the status says it loaded, not "Reading …".
    await dropFiles(page, 'main', { 'fox.job.json': readFileSync(join(PRESET_DIR, 'shirt-human-to-fox.job.json')) });
    await page.waitForFunction(() => /Fox\.glb$/.test(JSON.parse(window.garmentApp.jobJson()).target_body.uri), null, { timeout: 60_000 });
    await waitReady(page);
    assert.match(await status(), /^Loaded in \d+ ms$/);

    // A file the app does not read: named, and the status says what happened.
    await dropFiles(page, 'main', { 'notes.txt': Buffer.from('hello') });
    await page.waitForFunction(() => /notes\.txt/.test(document.querySelector('#errors').textContent));
    assert.match(await status(), /^Not loaded: notes\.txt .*the job is as it was$/);
    // and the line is shown whole, not cut to a few letters by the toolbar
    const fits = await page.locator('#status').evaluate((line) => line.scrollWidth <= line.clientWidth + 1 && line.getBoundingClientRect().bottom <= window.innerHeight);
    assert.ok(fits, `the status line is cut off: ${await status()}`);

    // A truncated .glb: refused in words, both sides still loaded, and no "Nothing loaded".
    const fox = readFileSync(join(repoDir, 'public/assets/quadrupeds/fox/Fox.glb'));
    await dropFiles(page, '#side-target', { 'half.glb': fox.subarray(0, fox.length / 2) });
    await page.waitForFunction(() => /half\.glb/.test(document.querySelector('#errors').textContent), null, { timeout: 60_000 });
    const message = await page.locator('#errors').innerText();
    assert.match(message, /half\.glb: the file is truncated: its \.glb header says \d+ bytes, but it has \d+/);
    assert.doesNotMatch(message, /Length \{|length_read/);
    assert.match(await status(), /^Not loaded: half\.glb/);
    for (const side of ['source', 'target']) assert.equal(await page.locator(`#side-${side}`).getAttribute('data-state'), 'ready');

    // During a transfer the strip over the views shows the stage, whatever the side panel scrolled to.
    await page.locator('#report').evaluate((report) => report.closest('.panel').scrollTo(0, 0));
    await page.click('#transfer');
    await page.waitForSelector('#stages .stage[data-stage="correspondence"][data-state="running"]', { timeout: 60_000 });
    const strip = page.locator('[data-testid="progress-strip"]');
    assert.equal(await strip.isVisible(), true);
    const box = await strip.boundingBox();
    const viewport = page.viewportSize();
    assert.ok(box.y >= 0 && box.y + box.height <= viewport.height, `the strip is at y ${box.y}..${box.y + box.height} of ${viewport.height}`);
    assert.match(await strip.innerText(), /Transferring: correspondence \(3 of \d+\)/);
    await page.waitForFunction(() => document.body.dataset.transfer !== 'running', null, { timeout: 180_000 });
    assert.equal(await strip.isVisible(), false);
    await page.close();
  });
});
