// End to end, issue 17: a character the presets do not use, ready to transfer in one click. A zoo lion
// (tests/e2e/fixtures/lion_rest.obj.gz: `cargo run --release --example zoo -- DIR` writes it, 7,000
// triangles, gzipped here) is dropped as the target; Suggest fills every marker and loop the job
// lacks in one undo step, keeping the marker placed by hand; the confidences show, the low ones are
// listed to check; a flagged knee moved by hand and mirrored onto its partner lands on the lion's
// other knee (each one undo step); a flagged marker dragged with the marker tool is one undo step and
// loses its flag; a loop mirrored comes out symmetric (one undo step); the
// transfer then completes with finite figures. A target in two pieces is refused with a message
// that names the pieces, and nothing of the job is lost. A job on another human source (the shipped
// female) gets the demo human's set moved onto it first. "Suggest new ones", on the bar after a new
// body, replaces the old body's markers and loops in one undo step. Screenshots: docs/screenshots/12-suggest.png
// (after Suggest) and 13-suggest-transfer.png (after the transfer).
import assert from 'node:assert/strict';
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { describe, test } from 'node:test';
import { gunzipSync } from 'node:zlib';
import { dropFiles, openApp, repoDir, withAppServer } from './harness.mjs';

const SHOTS = join(repoDir, 'docs/screenshots');
const LION = gunzipSync(readFileSync(join(repoDir, 'tests/e2e/fixtures/lion_rest.obj.gz')));

/** The lion's nose tip as the zoo places it (its landmark, by construction). */
const LION_NOSE = [0.00012189571829303856, 0.8640204265579093, -1.0792488396882807];

/** Its knees (the template's "knee l" / "knee r" landmarks of the zoo): mirror images of each other. */
const LION_KNEES = { l: [-0.10962044680318758, 0.3339979630094178, 0.37493651475320156], r: [0.10962044680318758, 0.3339979630094178, 0.3749365147532016] };

const jobOf = (page) => page.evaluate(() => JSON.parse(window.garmentApp.jobJson()));
const waitReady = (page) => page.waitForFunction(() => document.body.dataset.ready !== 'false', null, { timeout: 120_000 });

/** Two separate tetrahedra side by side, as OBJ text: a body in two pieces of equal area. */
function twoPieces() {
  const lines = [];
  for (const dx of [0, 3]) {
    for (const [x, y, z] of [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]) lines.push(`v ${x + dx} ${y} ${z}`);
  }
  for (const base of [0, 4]) {
    for (const [a, b, c] of [[1, 3, 2], [1, 2, 4], [1, 4, 3], [2, 3, 4]]) lines.push(`f ${a + base} ${b + base} ${c + base}`);
  }
  return Buffer.from(`${lines.join('\n')}\n`);
}

/** Drops `files` on the target, clears the old body's markers and loops, waits until both sides are drawn. */
async function newTarget(page, name, bytes) {
  await dropFiles(page, '#side-target', { [name]: bytes });
  await page.waitForFunction((uri) => JSON.parse(window.garmentApp.jobJson()).target_body.uri === uri, name, { timeout: 60_000 });
  await page.waitForSelector('#annotations-choice:not([hidden])', { timeout: 60_000 });
  await page.click('#annotations-clear-new');
  await waitReady(page);
  assert.equal(await page.evaluate(() => document.body.dataset.ready), 'true', await page.locator('#errors').innerText());
  const job = await jobOf(page);
  assert.deepEqual([job.markers.length, job.loops.length], [0, 0]);
}

/** The cow demo with `name` dropped as its target and the cow's markers and loops cleared. */
async function openCowWith(server, name, bytes) {
  const opened = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
  assert.equal(opened.ready, 'true', opened.errors);
  await newTarget(opened.page, name, bytes);
  return opened;
}

async function pressSuggest(page) {
  await page.click('#suggest');
  await page.waitForFunction(() => document.body.dataset.suggest !== 'running', null, { timeout: 180_000 });
  return page.evaluate(() => document.body.dataset.suggest);
}

function allFinite(value, where, out) {
  if (typeof value === 'number') {
    if (!Number.isFinite(value)) out.push(where);
  } else if (Array.isArray(value)) value.forEach((v, k) => allFinite(v, `${where}[${k}]`, out));
  else if (value && typeof value === 'object') for (const [key, v] of Object.entries(value)) allFinite(v, `${where}.${key}`, out);
  return out;
}

describe('suggested markers and loops', { timeout: 600_000 }, () => {
  const server = withAppServer();

  test('a target in two pieces is refused by name, and nothing is lost', async () => {
    const { page, problems } = await openCowWith(server, 'two-pieces.obj', twoPieces());
    const hand = { type: 'marker.add', index: 0, marker: { name: 'marker 1', source: [0, 1, 0], target: [0.2, 0.2, 0.2] } };
    await page.evaluate((command) => window.garmentApp.app.execute(command), hand);
    const before = await jobOf(page);
    assert.equal(await pressSuggest(page), 'failed');
    const shown = await page.locator('#errors').innerText();
    assert.match(shown, /Cannot suggest: .*target body is in 2 pieces/, shown);
    assert.deepEqual(await jobOf(page), before, 'a failed suggestion changed the job');
    assert.match(await page.locator('#suggest-note').innerText(), /Nothing changed/);
    assert.equal(await page.locator('#suggest').isDisabled(), false, 'Suggest stays usable after a failure');
    assert.deepEqual(problems, []);
    await page.close();
  });

  test('"Suggest new ones" after a new body replaces the old markers and loops in one undo step', async () => {
    const { page, ready, errors, problems } = await openApp(server.browser.context, `${server.vite.url}?preset=cow`);
    assert.equal(ready, 'true', errors);
    const cow = await jobOf(page);
    await dropFiles(page, '#side-target', { 'lion_rest.obj': LION });
    await page.waitForSelector('#annotations-choice:not([hidden])', { timeout: 60_000 });
    await waitReady(page);
    await page.click('#annotations-suggest');
    await page.waitForFunction(() => document.body.dataset.suggest === 'done' || document.body.dataset.suggest === 'failed', null, { timeout: 180_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.suggest), 'done', await page.locator('#errors').innerText());
    const job = await jobOf(page);
    assert.equal(job.markers.length, 30);
    assert.equal(job.loops.length, 4);
    const old = new Set(cow.markers.map((m) => JSON.stringify(m.target)));
    assert.ok(job.markers.every((m) => !old.has(JSON.stringify(m.target))), "a cow marker's target is left on the lion");
    assert.match(await page.evaluate(() => window.garmentApp.app.history.undoLabel), /^replace the markers and loops: suggest 30 markers and 4 loops$/);
    assert.match(await page.locator('#suggest-note').innerText(), /The old markers and loops were cleared/);
    await page.click('#undo');
    const back = await jobOf(page);
    assert.deepEqual([back.markers, back.loops], [cow.markers, cow.loops], 'one undo does not bring the old markers and loops back');
    assert.equal(back.target_body.uri, 'lion_rest.obj');
    assert.deepEqual(problems, []);
    await page.close();
  });

  test("a user's own human source gets the demo human's set first, then the target its suggestions", async () => {
    const { page, problems } = await openCowWith(server, 'lion_rest.obj', LION);
    const female = 'assets/human/makehuman_female.obj';
    await page.evaluate((uri) => {
      const app = window.garmentApp.app;
      app.execute({ type: 'mesh.set', slot: 'source_body', from: app.job.source_body, to: { uri } });
    }, female);
    await waitReady(page);
    assert.equal(await pressSuggest(page), 'done', await page.locator('#errors').innerText());
    const job = await jobOf(page);
    assert.equal(job.source_body.uri, female);
    assert.equal(job.markers.length, 30);
    const source = await page.evaluate(() => window.garmentApp.app.state.sides.source.assets.find((a) => a.role === 'body').info);
    const human = JSON.parse(readFileSync(join(repoDir, 'public/presets/shirt-human-to-fox.job.json'), 'utf8'));
    let moved = 0;
    for (const [k, marker] of job.markers.entries()) {
      const inside = marker.source.every((x, axis) => x >= source.bbox_min[axis] - 1e-6 && x <= source.bbox_max[axis] + 1e-6);
      assert.ok(inside, `${marker.name}'s source ${marker.source} is off the female body's box`);
      if (marker.source.some((x, axis) => x !== human.markers[k].source[axis])) moved++;
    }
    assert.equal(moved, job.markers.length, "the demo human's points were used on another body as they are");
    assert.deepEqual(problems, []);
    await page.close();
  });

  test('drop a zoo lion, Suggest, check, mirror, Transfer', async () => {
    const { page, problems } = await openCowWith(server, 'lion_rest.obj', LION);
    // One marker placed by hand, under a template name: Suggest must keep it where it is.
    const template = JSON.parse(readFileSync(join(repoDir, 'public/presets/shirt-human-to-fox.job.json'), 'utf8'));
    const nose = template.markers.find((m) => m.name === 'nose');
    // (where the zoo builds the lion's nose, from its landmarks: the fixture's job file)
    const byHand = { source: nose.source, target: LION_NOSE, name: 'nose' };
    await page.evaluate((marker) => window.garmentApp.app.execute({ type: 'marker.add', index: 0, marker }), byHand);

    assert.equal(await pressSuggest(page), 'done', await page.locator('#errors').innerText());
    const job = await jobOf(page);
    assert.equal(job.markers.length, template.markers.length, 'every template marker is in the job');
    assert.deepEqual(job.markers[0], byHand, 'the marker placed by hand was changed');
    assert.deepEqual(new Set(job.markers.map((m) => m.name)), new Set(template.markers.map((m) => m.name)));
    assert.deepEqual(job.loops.map((l) => l.name), template.loops.map((l) => l.name));
    for (const loop of job.loops) assert.ok(loop.target.length >= 2, `loop ${loop.name} has ${loop.target.length} target points`);
    const info = await page.evaluate(() => window.garmentApp.app.state.sides.target.assets[0].info);
    for (const marker of job.markers.slice(1)) {
      const inside = marker.target.every((x, k) => x >= info.bbox_min[k] - 1e-6 && x <= info.bbox_max[k] + 1e-6);
      assert.ok(inside, `${marker.name}'s suggested target ${marker.target} is off the lion's box`);
    }
    // Confidences: one per suggested marker (not on the hand-placed one) and per loop; the low ones ringed and listed.
    assert.equal(await page.locator('#marker-list .confidence').count(), job.markers.length - 1);
    assert.equal(await page.locator('#marker-list li[data-marker="0"] .confidence').count(), 0);
    assert.equal(await page.locator('#loop-list .confidence').count(), job.loops.length);
    const toCheck = await page.evaluate(() => window.garmentApp.app.suggestions.marks.toCheck(window.garmentApp.app.job));
    const lowMarkers = toCheck.filter((e) => e.kind === 'marker');
    assert.equal(await page.locator('#suggest-check li').count(), toCheck.length);
    assert.equal(await page.locator('#marker-list .confidence.low').count(), lowMarkers.length);
    assert.equal(await page.locator('[data-testid="labels-target"] .marker-label.check').count(), lowMarkers.length);
    for (const [k, entry] of toCheck.entries()) {
      assert.match(await page.locator('#suggest-check li').nth(k).innerText(), new RegExp(`^check: (loop )?${entry.name} \\(confidence ${entry.confidence.toFixed(2)}\\)$`));
    }
    // the badges fit: neither the marker list nor the loop table runs wider than the panel
    const overflow = await page.evaluate(() => {
      const list = document.querySelector('#marker-list');
      const table = document.querySelector('#loop-list');
      return { list: list.scrollWidth - list.clientWidth, table: table.getBoundingClientRect().right - table.parentElement.getBoundingClientRect().right };
    });
    assert.ok(overflow.list <= 0 && overflow.table <= 1, `the suggestions' badges overflow the panel: ${JSON.stringify(overflow)}`);
    const note = await page.locator('#suggest-note').innerText();
    assert.match(note, /^Suggested 29 markers and 4 loops on the target \(quadruped rule\) in [\d.]+ s; .*Your own markers and loops were kept\./);
    const times = await page.evaluate(() => window.garmentApp.app.suggestions.lastTimes);
    const confidences = await page.locator('#marker-list .confidence').allInnerTexts();
    console.log(`# suggest on the lion (${info.triangles} triangles): ${Math.round(times.ms)} ms in the worker, ${Math.round(times.coreMs)} ms of it suggest_job (reading the human, the shirt and the lion, analysing both bodies, placing); ${job.markers.length - 1} markers, ${job.loops.length} loops suggested; confidences ${confidences.join(' ')}; to check: ${toCheck.map((e) => `${e.name} ${e.confidence.toFixed(2)}`).join(', ') || 'none'}`);
    mkdirSync(SHOTS, { recursive: true });
    writeFileSync(join(SHOTS, '12-suggest.png'), await page.screenshot());

    // The whole suggestion is one undo step.
    assert.equal(await page.evaluate(() => window.garmentApp.app.history.undoLabel), 'suggest 29 markers and 4 loops');
    await page.click('#undo');
    assert.deepEqual((await jobOf(page)).markers, [byHand]);
    assert.deepEqual((await jobOf(page)).loops, []);
    await page.click('#redo');
    assert.deepEqual(await jobOf(page), job);

    // The user checks a flagged knee: moves "knee l" to where it belongs (one undo step, and its flag
    // goes), then mirrors it onto "knee r" across the lion's symmetry plane (one undo step).
    const left = job.markers.findIndex((m) => m.name === 'knee l');
    const right = job.markers.findIndex((m) => m.name === 'knee r');
    await page.evaluate(
      ({ index, from, to }) => window.garmentApp.app.execute({ type: 'marker.move', index, side: 'target', from, to }),
      { index: left, from: job.markers[left].target, to: LION_KNEES.l },
    );
    const names = async () => (await page.evaluate(() => window.garmentApp.app.suggestions.marks.toCheck(window.garmentApp.app.job))).map((e) => e.name);
    assert.ok(!(await names()).includes('knee l'), 'the moved knee is still listed to check');
    assert.equal(await page.locator(`#marker-list li[data-marker="${left}"] .confidence`).count(), 0);
    await page.locator(`#marker-list li[data-marker="${left}"] button.mirror`).click();
    await page.waitForFunction(() => document.body.dataset.suggest !== 'running', null, { timeout: 120_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.suggest), 'done', await page.locator('#errors').innerText());
    assert.match(await page.locator('#suggest-note').innerText(), /^Mirrored knee l onto knee r$/);
    assert.equal(await page.evaluate(() => window.garmentApp.app.history.undoLabel), `move marker ${right + 1}`);
    const mirrored = (await jobOf(page)).markers[right].target;
    const off = Math.hypot(...mirrored.map((x, k) => x - LION_KNEES.r[k])) / info.diagonal;
    const suggestedOff = Math.hypot(...job.markers[right].target.map((x, k) => x - LION_KNEES.r[k])) / info.diagonal;
    assert.ok(off < 0.01, `the mirrored knee r is ${(100 * off).toFixed(2)}% D from the lion's right knee`);
    console.log(`# mirror: knee l (moved to the lion's knee) onto knee r: ${(100 * off).toFixed(2)}% D from the lion's right knee (the suggestion's was ${(100 * suggestedOff).toFixed(2)}% D)`);
    assert.ok(!(await names()).includes('knee r'), 'the mirrored knee is still listed to check');
    await page.click('#undo');
    await page.click('#undo');
    assert.deepEqual(await jobOf(page), job);

    // A loop mirrored: the waist's point on the lion's right dragged off (its left is -x: see its
    // knees), then the loop mirrored from the left: the point is back on the left one's mirror image
    // (the lion is built symmetric about x = 0), one undo step.
    const waist = job.loops.findIndex((l) => l.name === 'waist');
    const suggested = job.loops[waist].target;
    const at = suggested.findIndex((p) => p[0] > 0.02 * info.diagonal);
    assert.ok(at >= 0, `the waist has no point on the lion's right: ${JSON.stringify(suggested)}`);
    const offPoint = [suggested[at][0] * 1.4, suggested[at][1] + 0.05, suggested[at][2]];
    await page.evaluate(({ index, at, from, to }) => window.garmentApp.app.execute({ type: 'loop.point.move', index, side: 'target', at, from, to }), { index: waist, at, from: suggested[at], to: offPoint });
    await page.locator(`#loop-list tr[data-loop="${waist}"] button.mirror`).click();
    await page.waitForFunction(() => document.body.dataset.suggest !== 'running', null, { timeout: 120_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.suggest), 'done', await page.locator('#errors').innerText());
    assert.equal(await page.evaluate(() => window.garmentApp.app.history.undoLabel), 'mirror loop "waist"');
    const mirroredPoint = (await jobOf(page)).loops[waist].target[at];
    const partner = suggested.reduce((best, p) => (Math.hypot(-p[0] - mirroredPoint[0], p[1] - mirroredPoint[1], p[2] - mirroredPoint[2]) < Math.hypot(-best[0] - mirroredPoint[0], best[1] - mirroredPoint[1], best[2] - mirroredPoint[2]) ? p : best));
    const fromImage = Math.hypot(-partner[0] - mirroredPoint[0], partner[1] - mirroredPoint[1], partner[2] - mirroredPoint[2]) / info.diagonal;
    assert.ok(partner[0] < 0 && fromImage < 0.01, `the mirrored waist point ${mirroredPoint} is ${(100 * fromImage).toFixed(2)}% D from its partner's mirror image`);
    console.log(`# loop mirror: the waist's right point dragged ${(100 * Math.hypot(...offPoint.map((x, k) => x - suggested[at][k])) / info.diagonal).toFixed(1)}% D off, mirrored back to ${(100 * fromImage).toFixed(2)}% D of its partner's mirror image`);
    await page.click('#undo');
    await page.click('#undo');
    assert.deepEqual(await jobOf(page), job);

    // A flagged marker dragged on the target with the marker tool: one undo step, and it is checked.
    const heel = job.markers.findIndex((m) => m.name === 'heel r');
    assert.ok(toCheck.some((e) => e.name === 'heel r'), 'the test drags a flagged marker');
    await page.click('button[data-tool="marker"]');
    const dot = await page.evaluate((p) => {
      const viewport = window.garmentApp.app.parts.viewports.target;
      const v = viewport.camera.position.clone().set(...p).project(viewport.camera);
      const box = viewport.container.getBoundingClientRect();
      return { x: box.left + ((v.x + 1) / 2) * box.width, y: box.top + ((1 - v.y) / 2) * box.height };
    }, job.markers[heel].target);
    await page.mouse.move(dot.x, dot.y);
    await page.mouse.down();
    await page.mouse.move(dot.x + 6, dot.y - 10, { steps: 6 });
    await page.mouse.up();
    const dragged = (await jobOf(page)).markers[heel];
    assert.notDeepEqual(dragged.target, job.markers[heel].target, 'the drag did not move heel r');
    assert.equal(await page.evaluate(() => window.garmentApp.app.history.undoLabel), `move marker ${heel + 1}`);
    assert.ok(!(await names()).includes('heel r'), 'the dragged heel is still listed to check');
    assert.equal(await page.locator(`[data-testid="labels-target"] .marker-label.check[data-marker="${heel}"]`).count(), 0);
    await page.click('#undo');
    assert.deepEqual(await jobOf(page), job);
    assert.ok((await names()).includes('heel r'), 'undo of the drag did not flag heel r again');
    await page.click('button[data-tool="orbit"]');

    // Transfer with the suggested markers and loops.
    await page.click('#transfer');
    await page.waitForFunction(() => document.body.dataset.transfer !== 'running', null, { timeout: 300_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'done', await page.locator('#errors').innerText());
    const report = await page.evaluate(() => window.garmentApp.app.lastResult.report);
    assert.ok(report.correspondence && report.metrics?.length === 1, 'the report has its sections');
    assert.deepEqual(allFinite(report, 'report', []), [], 'a figure of the report is not finite');
    const c = report.correspondence;
    console.log(`# transfer onto the lion with suggested markers: flipped ${(100 * c.flipped_triangles).toFixed(1)}%, under the garment ${(100 * c.flipped_under_garments).toFixed(2)}%, distance p95 ${c.distance_p95.toFixed(4)} D, penetration ${JSON.stringify(report.metrics[0].penetration_rate)}, edge stretch p95 ${JSON.stringify(report.metrics[0].edge_stretch)}`);
    await page.locator('#loop-list').scrollIntoViewIfNeeded(); // the loops' confidences and mirror buttons in the picture
    writeFileSync(join(SHOTS, '13-suggest-transfer.png'), await page.screenshot());
    assert.deepEqual(problems, []);
    await page.close();
  });
});
