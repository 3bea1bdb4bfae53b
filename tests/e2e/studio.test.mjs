// End to end, what a studio artist expects of the app (issue 20): the report and the deformed body
// download beside the result, a zipped .gltf with its buffer in a sub-folder opens as one drop, and
// the undo history survives a reload with the autosave, and stored files no job names are pruned.
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { describe, test } from 'node:test';
import { dropFiles, openApp, repoDir, withAppServer } from './harness.mjs';

const jobOf = (page) => page.evaluate(() => JSON.parse(window.garmentApp.jobJson()));

async function waitReady(page) {
  await page.waitForFunction(() => document.body.dataset.ready !== 'false', null, { timeout: 120_000 });
  assert.equal(await page.evaluate(() => document.body.dataset.ready), 'true', await page.locator('#errors').innerText());
}

async function download(page, selector) {
  const [file] = await Promise.all([page.waitForEvent('download'), page.click(selector)]);
  return { name: file.suggestedFilename(), bytes: readFileSync(await file.path()) };
}

const linkDisabled = (page, selector) => page.evaluate((s) => document.querySelector(s).getAttribute('aria-disabled'), selector);

/** CRC-32 (the zip format's, polynomial 0xEDB88320) of `bytes`. */
function crc32(bytes) {
  let crc = ~0;
  for (const byte of bytes) {
    crc ^= byte;
    for (let bit = 0; bit < 8; bit++) crc = (crc >>> 1) ^ (0xedb88320 & -(crc & 1));
  }
  return ~crc >>> 0;
}

/** A zip archive (entries stored, as `zip -0` writes them) of `files`: path -> bytes. */
function storedZip(files) {
  const parts = [];
  const directory = [];
  let offset = 0;
  for (const [path, data] of Object.entries(files)) {
    const name = Buffer.from(path, 'utf8');
    const crc = crc32(data);
    const local = Buffer.alloc(30);
    local.writeUInt32LE(0x04034b50, 0);
    local.writeUInt16LE(20, 4);
    local.writeUInt32LE(crc, 14);
    local.writeUInt32LE(data.length, 18);
    local.writeUInt32LE(data.length, 22);
    local.writeUInt16LE(name.length, 26);
    const central = Buffer.alloc(46);
    central.writeUInt32LE(0x02014b50, 0);
    central.writeUInt16LE(20, 4);
    central.writeUInt16LE(20, 6);
    central.writeUInt32LE(crc, 16);
    central.writeUInt32LE(data.length, 20);
    central.writeUInt32LE(data.length, 24);
    central.writeUInt16LE(name.length, 28);
    central.writeUInt32LE(offset, 42);
    parts.push(local, name, Buffer.from(data));
    directory.push(central, name);
    offset += 30 + name.length + data.length;
  }
  const size = directory.reduce((n, b) => n + b.length, 0);
  const end = Buffer.alloc(22);
  end.writeUInt32LE(0x06054b50, 0);
  end.writeUInt16LE(directory.length / 2, 8);
  end.writeUInt16LE(directory.length / 2, 10);
  end.writeUInt32LE(size, 12);
  end.writeUInt32LE(offset, 16);
  return Buffer.concat([...parts, ...directory, end]);
}

describe('the app in a studio (issue 20)', { timeout: 900_000 }, () => {
  const server = withAppServer();

  test('Report ↓ and Body ↓ give the result on screen\'s report and deformed body; disabled without a result', async () => {
    const { page, ready, errors, problems } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    assert.equal(await linkDisabled(page, '#export-report'), 'true');
    assert.equal(await linkDisabled(page, '#export-body'), 'true');
    await page.click('#transfer');
    await page.waitForFunction(() => document.body.dataset.transfer === 'done', null, { timeout: 180_000 });
    await page.locator('.result-downloads').scrollIntoViewIfNeeded();
    await page.screenshot({ path: join(repoDir, 'docs/screenshots/issue20-downloads.png') });
    const report = await download(page, '#export-report');
    const shown = await page.evaluate(() => window.garmentApp.app.lastResult.report);
    assert.equal(report.name, 'transferred.report.json');
    assert.deepEqual(JSON.parse(report.bytes.toString('utf8')), shown, 'the downloaded report is the one on screen');
    const body = await download(page, '#export-body');
    assert.equal(body.bytes.toString('latin1', 0, 4), 'glTF');
    const gltf = JSON.parse(body.bytes.toString('utf8', 20, 20 + body.bytes.readUInt32LE(12)));
    const triangles = gltf.meshes[0].primitives.reduce((n, p) => n + gltf.accessors[p.indices].count / 3, 0);
    const sourceTriangles = await page.evaluate(() => window.garmentApp.app.parts.viewports.source.contents.find((v) => v.role === 'body').info.triangles);
    assert.equal(triangles, sourceTriangles, 'the deformed body has the source body\'s triangles');
    console.log(`# Report ↓ ${report.bytes.length} bytes, Body ↓ ${body.bytes.length} bytes (${triangles} triangles)`);

    // another demo: both go with the result
    await page.selectOption('#preset-select', 'fox');
    await waitReady(page);
    assert.equal(await linkDisabled(page, '#export-report'), 'true');
    assert.equal(await linkDisabled(page, '#export-body'), 'true');
    assert.deepEqual(problems, []);
    await page.close();
  });

  test('a .zip of a .gltf whose buffer is in a sub-folder opens as one drop; a broken zip is named; stored files no job names are pruned', async () => {
    const { page, ready, errors } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    const gltf = JSON.parse(readFileSync(join(repoDir, 'solver-wasm/fuzz/seeds/gltf/tetra-data-uri.gltf'), 'utf8'));
    const bin = Buffer.from(gltf.buffers[0].uri.split(',')[1], 'base64');
    gltf.buffers[0].uri = 'buffers/tetra.bin';
    const zip = storedZip({ 'pack/tetra/model.gltf': Buffer.from(JSON.stringify(gltf)), 'pack/tetra/buffers/tetra.bin': bin });
    await dropFiles(page, '#side-target', { 'tetra.zip': zip });
    await page.waitForFunction(() => JSON.parse(window.garmentApp.jobJson()).target_body.uri === 'model.gltf', null, { timeout: 60_000 });
    await waitReady(page);
    assert.equal(await page.evaluate(() => document.querySelector('#side-target').dataset.state), 'ready', await page.locator('#errors').innerText());

    await dropFiles(page, '#side-target', { 'broken.zip': Buffer.from('PK not really a zip') });
    await page.waitForFunction(() => document.querySelector('#errors').innerText.includes('broken.zip'), null, { timeout: 10_000 });
    assert.match(await page.locator('#errors').innerText(), /broken\.zip: not a zip archive/);
    assert.equal((await jobOf(page)).target_body.uri, 'model.gltf', 'a broken zip changes nothing');

    // the autosave stored the gltf and its buffer; once the job no longer names them, they are pruned
    const stored = () =>
      page.evaluate(
        () =>
          new Promise((resolve, reject) => {
            const open = indexedDB.open('garment-transfer', 1);
            open.onerror = () => reject(open.error);
            open.onsuccess = () => {
              const keys = open.result.transaction('files').objectStore('files').getAllKeys();
              keys.onsuccess = () => resolve(keys.result.map(String).sort());
              keys.onerror = () => reject(keys.error);
            };
          }),
      );
    for (let k = 0; k < 50 && !(await stored()).includes('buffers/tetra.bin'); k++) await page.waitForTimeout(100);
    assert.deepEqual(await stored(), ['buffers/tetra.bin', 'model.gltf']);
    await page.selectOption('#preset-select', 'cow');
    await waitReady(page);
    for (let k = 0; k < 50 && (await stored()).length > 0; k++) await page.waitForTimeout(100);
    assert.deepEqual(await stored(), [], 'the files no job names are pruned');
    await page.evaluate(() => localStorage.clear());
    await page.close();
  });

  test('the undo history survives a reload with the autosave', async () => {
    const { page, ready, errors } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    const before = await jobOf(page);
    const removed = before.markers[0];
    await page.evaluate((marker) => window.garmentApp.app.execute({ type: 'marker.delete', index: 0, marker }), removed);
    await page.waitForFunction(() => JSON.parse(localStorage.getItem('garment-transfer:history') ?? '{"done":[]}').done.length === 1, null, { timeout: 10_000 });
    // the session as saved: no preset in the URL
    await page.goto(server.vite.url);
    await waitReady(page);
    assert.equal((await jobOf(page)).markers.length, before.markers.length - 1, 'the edit is restored');
    assert.equal(await page.evaluate(() => window.garmentApp.app.history.canUndo), true, 'undo is there after the reload');
    await page.click('#undo');
    assert.deepEqual((await jobOf(page)).markers, before.markers, 'undo after the reload gives the marker back');
    await page.evaluate(() => localStorage.clear());
    await page.close();
  });
});
