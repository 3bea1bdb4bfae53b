// End to end, the rest of issue 23 (an artist's smaller needs): the help says the workflow, not only
// the keys; each mesh's figures title shows whole; a wireframe view; a marker dragged by its label
// moves (the camera stays); the brush shows its radius under the pointer; the +body download keeps
// the cow's own texture (spot.png); a rigged target's markers follow its animation. Writes
// docs/screenshots/issue23-6-*.png.
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { describe, test } from 'node:test';
import { openApp, repoDir, seekAnimation, withAppServer } from './harness.mjs';

const SHOTS = join(repoDir, 'docs', 'screenshots');

async function transfer(page) {
  await page.click('#transfer');
  await page.waitForFunction(() => !['running', 'idle'].includes(document.body.dataset.transfer), null, { timeout: 240_000 });
  return page.evaluate(() => document.body.dataset.transfer);
}

function glbJson(buffer) {
  return JSON.parse(buffer.toString('utf8', 20, 20 + buffer.readUInt32LE(12)));
}

/** The image bytes on the base colour of node `name`'s mesh in a .glb, or null. */
function nodeImage(bytes, name) {
  const buffer = Buffer.from(bytes);
  const gltf = glbJson(buffer);
  const node = gltf.nodes.find((n) => n.name === name);
  const material = gltf.materials?.[gltf.meshes[node.mesh].primitives[0].material];
  const texture = material?.pbrMetallicRoughness?.baseColorTexture;
  if (!texture) return null;
  const view = gltf.bufferViews[gltf.images[gltf.textures[texture.index].source].bufferView];
  const start = 20 + buffer.readUInt32LE(12) + 8 + (view.byteOffset ?? 0);
  return buffer.subarray(start, start + view.byteLength);
}

/** Each target marker label's screen place (its CSS translate), by marker index. */
const labelPlaces = (page) =>
  page.evaluate(() =>
    Object.fromEntries(
      [...document.querySelectorAll('[data-testid="labels-target"] .marker-label')].map((label) => {
        const m = /translate\(([-\d.]+)px, ([-\d.]+)px\)/.exec(label.style.transform);
        return [label.dataset.marker, m ? [Number(m[1]), Number(m[2])] : null];
      }),
    ),
  );

describe('the artist\'s smaller needs (issue 23)', { timeout: 900_000 }, () => {
  const server = withAppServer();

  test('the help gives the workflow as well as the keys; every figures title shows whole; W shows the wireframe', async () => {
    const { page, ready, errors, problems } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    await page.click('#help-button');
    const steps = await page.locator('#help-workflow li').allInnerTexts();
    assert.ok(steps.length >= 5, `the help has ${steps.length} workflow steps`);
    for (const word of ['Bodies', 'Markers', 'Loops', 'Transfer', 'Download']) assert.ok(steps.some((s) => s.startsWith(word)), `no "${word}" step in ${JSON.stringify(steps)}`);
    assert.ok((await page.locator('#help-keys dt').count()) >= 10, 'the keys are still listed');
    await page.screenshot({ path: join(SHOTS, 'issue23-6-help-after.png') });
    await page.click('#help-close');

    // each mesh's figures block, with its title whole and inside its side's panel
    const titles = await page.evaluate(() =>
      [...document.querySelectorAll('.figures h3')].map((h) => {
        const panel = h.closest('.figures').getBoundingClientRect();
        const box = h.getBoundingClientRect();
        return { text: h.textContent, whole: h.scrollWidth <= h.clientWidth, inside: box.left >= panel.left - 0.5 && box.right <= panel.right + 0.5 };
      }),
    );
    assert.deepEqual(titles.map((t) => t.text), ['makehuman_base (body)', 'shirt (garment)', 'spot (body)']);
    for (const t of titles) assert.ok(t.whole && t.inside, `the title "${t.text}" is cut off: ${JSON.stringify(t)}`);
    const cut = await page.evaluate(() => [...document.querySelectorAll('.figures dt, .figures dd')].filter((e) => e.scrollWidth > e.clientWidth + 1).map((e) => e.textContent));
    assert.deepEqual(cut, [], 'figures cut short');
    await page.locator('[data-testid="figures-source"]').screenshot({ path: join(SHOTS, 'issue23-6-figures-after.png') });

    // the wireframe: every mesh of both views drawn as its edges, and back
    const wireframes = () => page.evaluate(() => ['source', 'target'].flatMap((side) => window.garmentApp.app.parts.viewports[side].contents.map((v) => v.wireframe)));
    assert.deepEqual(await wireframes(), [false, false, false]);
    await page.keyboard.press('w');
    assert.equal(await page.evaluate(() => document.body.dataset.wireframe), 'true');
    assert.deepEqual(await wireframes(), [true, true, true]);
    assert.equal(await page.isChecked('#show-wireframe'), true);
    await page.evaluate(() => window.garmentApp.app.parts.viewports.target.nextFrame());
    await page.screenshot({ path: join(SHOTS, 'issue23-6-wireframe-after.png') });
    await page.click('#show-wireframe');
    assert.deepEqual(await wireframes(), [false, false, false]);
    assert.deepEqual(problems, []);
  });

  test('dragging a marker\'s label moves the marker, with the camera still; one undo step', async () => {
    const { page, ready, errors, problems } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    assert.equal(await page.evaluate(() => document.body.dataset.tool), 'orbit');
    // a label in front (not dimmed), whose dot has the body 25 px to its left, away from other labels
    const spot = await page.evaluate(() => {
      const app = window.garmentApp.app;
      const box = app.parts.viewports.target.container.getBoundingClientRect();
      for (const label of document.querySelectorAll('[data-testid="labels-target"] .marker-label:not(.behind)')) {
        if (label.hidden) continue;
        const index = Number(label.dataset.marker);
        const dot = app.markerOnScreen('target', index);
        const to = { x: dot.x - 25, y: dot.y };
        const pick = app.pickBody('target', to);
        const rect = label.getBoundingClientRect();
        if (pick && rect.width > 0) return { index, from: { x: rect.x + rect.width / 2, y: rect.y + rect.height / 2 }, expected: pick.position, box: { x: box.x, y: box.y } };
      }
      return null;
    });
    assert.ok(spot, 'no label to drag');
    const before = await page.evaluate(() => ({ camera: window.garmentApp.app.parts.viewports.target.camera.position.toArray(), job: window.garmentApp.jobJson() }));
    await page.mouse.move(spot.from.x, spot.from.y);
    await page.mouse.down();
    for (let k = 1; k <= 5; k++) await page.mouse.move(spot.from.x - 5 * k, spot.from.y);
    await page.mouse.up();
    const after = await page.evaluate(() => ({ camera: window.garmentApp.app.parts.viewports.target.camera.position.toArray(), job: window.garmentApp.jobJson() }));
    assert.deepEqual(after.camera, before.camera, 'the camera orbited');
    const moved = JSON.parse(after.job).markers[spot.index].target;
    const was = JSON.parse(before.job).markers[spot.index].target;
    const distance = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    assert.ok(distance(moved, was) > 0.02, `marker ${spot.index + 1} moved by ${distance(moved, was)}`);
    // the dot went where the pointer took it (25 px left of where it was), not to where the label was held
    assert.ok(distance(moved, spot.expected) < 0.05, `marker ${spot.index + 1} is at ${moved}, the body 25 px left of its dot at ${spot.expected}`);
    console.log(`# label drag: marker ${spot.index + 1} moved by ${distance(moved, was).toFixed(3)} (cow diagonal 2.588), camera still`);
    await page.screenshot({ path: join(SHOTS, 'issue23-6-label-drag-after.png') });
    await page.click('#undo');
    assert.equal(await page.evaluate(() => window.garmentApp.jobJson()), before.job);
    // the wheel over a label still zooms
    const distance0 = await page.evaluate(() => { const v = window.garmentApp.app.parts.viewports.target; return v.camera.position.distanceTo(v.controls.target); });
    const label = await page.locator(`[data-testid="labels-target"] .marker-label[data-marker="${spot.index}"]`).boundingBox();
    await page.mouse.move(label.x + label.width / 2, label.y + label.height / 2);
    await page.mouse.wheel(0, 300);
    await page.waitForFunction((d) => { const v = window.garmentApp.app.parts.viewports.target; return Math.abs(v.camera.position.distanceTo(v.controls.target) - d) > 1e-3; }, distance0, { timeout: 10_000 });
    assert.deepEqual(problems, []);
  });

  test('the brush shows its radius under the pointer; the +body download wears the cow\'s spot.png', async () => {
    const { page, ready, errors, problems } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    assert.equal(await transfer(page), 'done', await page.locator('#errors').innerText());

    // the body shown wears spot.png, and so does the body in the download
    await page.check('#export-with-body');
    const [download] = await Promise.all([page.waitForEvent('download'), page.click('#export-result')]);
    const glb = readFileSync(await download.path());
    const image = nodeImage(glb, 'target_body');
    const spotPng = readFileSync(join(repoDir, 'public/assets/quadrupeds/spot/spot.png'));
    assert.ok(image, 'the downloaded body has no texture');
    assert.ok(image.equals(spotPng), `the downloaded body's image (${image.length} bytes) is not spot.png (${spotPng.length})`);
    console.log(`# +body download: the body's image is spot.png, ${image.length} bytes`);

    // the brush's ring over the garment, scaled from the source dab's radius
    await page.keyboard.press('b');
    const over = await page.evaluate(() => {
      const app = window.garmentApp.app;
      const viewport = app.parts.viewports.target;
      const box = viewport.container.getBoundingClientRect();
      const { width, height } = viewport.size;
      // the shirt on the cow's back, in front of everything (not seen through the head)
      const grid = [];
      for (let y = 0.3; y < 0.8; y += 0.025) for (let x = 0.3; x < 0.8; x += 0.025) grid.push({ x, y });
      grid.sort((a, b) => Math.hypot(a.x - 0.62, a.y - 0.62) - Math.hypot(b.x - 0.62, b.y - 0.62));
      for (const { x, y } of grid) {
        const pointer = { x: x * width, y: y * height };
        if (app.pickGarment(pointer)) return { x: box.x + pointer.x, y: box.y + pointer.y, off: { x: box.x + 4, y: box.y + 4 } };
      }
      return null;
    });
    assert.ok(over, 'no garment under the target view');
    assert.equal(await page.evaluate(() => document.body.dataset.brushCursor ?? ''), '');
    await page.mouse.move(over.x, over.y);
    const radius = Number(await page.evaluate(() => document.body.dataset.brushCursor));
    const dab = await page.evaluate(() => window.garmentApp.app.brushTool.settings.radiusShare * window.garmentApp.app.garmentDiagonal());
    // the cow's shirt is about a fifth the size of the human's: the ring is within a factor 10 of the dab
    assert.ok(radius > dab / 10 && radius < dab * 10, `the ring's radius ${radius} against the source dab's ${dab}`);
    console.log(`# brush ring: radius ${radius.toFixed(4)} on the cow (the source dab ${dab.toFixed(4)})`);
    await page.evaluate(() => window.garmentApp.app.parts.viewports.target.nextFrame());
    await page.screenshot({ path: join(SHOTS, 'issue23-6-brush-cursor-after.png') });
    // off the garment, or another tool: no ring
    await page.mouse.move(over.off.x, over.off.y);
    assert.equal(await page.evaluate(() => document.body.dataset.brushCursor), '');
    await page.mouse.move(over.x, over.y);
    await page.keyboard.press('v');
    assert.equal(await page.evaluate(() => document.body.dataset.brushCursor), '');
    assert.deepEqual(problems, []);
  });

  test('the fox\'s markers follow its animation, on its posed surface, and go back at rest', async () => {
    const { page, ready, errors, problems } = await openApp(server.browser.context, `${server.vite.url}?preset=fox`);
    assert.equal(ready, 'true', errors);
    assert.equal(await transfer(page), 'done', await page.locator('#errors').innerText());
    await page.waitForSelector('#animation-panel:not([hidden])', { timeout: 60_000 });
    const rest = await labelPlaces(page);
    const seek = async (time) => {
      await seekAnimation(page, time);
      await page.evaluate(() => window.garmentApp.app.parts.viewports.target.nextFrame());
    };
    await page.selectOption('#animation-clip', 'Walk');
    await seek(0.4);
    const walking = await labelPlaces(page);
    const moved = Object.keys(rest).filter((k) => rest[k] && walking[k] && Math.hypot(rest[k][0] - walking[k][0], rest[k][1] - walking[k][1]) > 2);
    assert.ok(moved.length >= Object.keys(rest).length / 2, `only ${moved.length} of ${Object.keys(rest).length} target labels moved with the Walk clip`);
    // every marker's dot sits on the posed body: within 0.5% of its diagonal of the posed surface
    const off = await page.evaluate(() => {
      const app = window.garmentApp.app;
      const Vector3 = app.brushCursor.object.position.constructor; // three's, from the page
      let body = null;
      app.parts.viewports.target.scene.traverse((o) => {
        if (!body && o.isSkinnedMesh && (o.name === 'target_body' || o.parent?.name === 'target_body')) body = o;
      });
      const position = body.geometry.getAttribute('position');
      const index = body.geometry.getIndex();
      const posed = [];
      for (let i = 0; i < position.count; i++) posed.push(body.applyBoneTransform(i, new Vector3().fromBufferAttribute(position, i)).applyMatrix4(body.matrixWorld));
      // distance from a point to the posed triangles (three's Triangle is not exported to the page: by hand)
      const toTriangle = (p, a, b, c) => {
        // sample the triangle finely: 0.5% of the diagonal is far coarser than this
        let best = Infinity;
        const n = 24;
        for (let i = 0; i <= n; i++) for (let j = 0; i + j <= n; j++) {
          const u = i / n, v = j / n, w = 1 - u - v;
          best = Math.min(best, Math.hypot(a.x * w + b.x * u + c.x * v - p.x, a.y * w + b.y * u + c.y * v - p.y, a.z * w + b.z * u + c.z * v - p.z));
        }
        return best;
      };
      const diagonal = app.bodyView('target').info.diagonal;
      const dots = app.annotations.target.handles.filter((h) => h.handle.kind === 'marker').map((h) => h.object);
      let worst = 0;
      for (const dot of dots) {
        let best = Infinity;
        for (let t = 0; t < index.count; t += 3) {
          const [a, b, c] = [posed[index.getX(t)], posed[index.getX(t + 1)], posed[index.getX(t + 2)]];
          // skip triangles far away (bounding sphere test by the first corner and the edges)
          if (a.distanceTo(dot.position) - a.distanceTo(b) - a.distanceTo(c) > best) continue;
          best = Math.min(best, toTriangle(dot.position, a, b, c));
        }
        worst = Math.max(worst, best);
      }
      return worst / diagonal;
    });
    assert.ok(off < 0.005, `a marker dot is ${(off * 100).toFixed(2)}% of the diagonal off the posed fox`);
    console.log(`# fox Walk 0.4 s: ${moved.length} of ${Object.keys(rest).length} target labels moved; dots at most ${(off * 100).toFixed(3)}% D off the posed body`);
    await page.screenshot({ path: join(SHOTS, 'issue23-6-markers-follow-animation-after.png') });
    // the wireframe reaches the animated meshes too
    const skinnedWireframes = () =>
      page.evaluate(() => {
        const out = [];
        window.garmentApp.app.parts.viewports.target.scene.traverse((o) => o.isSkinnedMesh && out.push(o.material.wireframe));
        return out;
      });
    assert.ok((await skinnedWireframes()).every((w) => w === false));
    await page.keyboard.press('w');
    const wired = await skinnedWireframes();
    assert.ok(wired.length >= 2 && wired.every((w) => w === true), `the animated meshes' wireframe: ${wired}`);
    await page.keyboard.press('w');
    await page.selectOption('#animation-clip', '');
    await page.evaluate(() => window.garmentApp.app.parts.viewports.target.nextFrame());
    const back = await labelPlaces(page);
    for (const k of Object.keys(rest)) if (rest[k] && back[k]) assert.ok(Math.hypot(rest[k][0] - back[k][0], rest[k][1] - back[k][1]) < 0.5, `label ${k} did not go back at rest`);
    assert.deepEqual(problems, []);
  });
});
