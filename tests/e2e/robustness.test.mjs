// Robustness in the browser (issue 8): a panic inside the wasm module (session worker or transfer
// worker) is reported and survived with the user's job and files kept; the watchdogs stop a hung
// worker after their (shortened) timeout; Cancel at each stage leaves the session as before Transfer;
// autosave restores the job after the tab crashes; a file over the size limit is refused before it is
// read. Faults are injected through the test-only hook of worker-common.ts, which the page enables
// only when opened with `?debug-faults`; the panic needs the solver's fault hook `debug_panic`, which
// only the test build has (solver-wasm/pkg-test, `setup.mjs --test`), so the site is built on it.
// Runs on the production build on a static server (no dev server, so it can run beside app.test.mjs,
// whose Vite holds the project's dev-server lock).
import assert from 'node:assert/strict';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { after, before, describe, test } from 'node:test';
import { assertSolverPackageBuilt, buildSite, launchBrowser, openApp, repoDir, serveStatic } from './harness.mjs';

const jobOf = (page) => page.evaluate(() => JSON.parse(window.garmentApp.jobJson()));

async function openCow(env, extra = '') {
  const opened = await openApp(env.browser.context, `${env.site.url}?preset=cow${extra}`);
  assert.equal(opened.ready, 'true', `the cow preset did not load: ${opened.errors}`);
  return opened;
}

async function bothSidesReady(page) {
  await page.waitForFunction(
    () => ['source', 'target'].every((side) => document.querySelector(`#side-${side}`)?.getAttribute('data-state') === 'ready'),
    null,
    { timeout: 120_000 },
  );
}

const errorsText = (page) => page.locator('#errors').innerText();

async function transferDone(page) {
  await page.click('#transfer');
  await page.waitForFunction(() => document.body.dataset.transfer !== 'running', null, { timeout: 180_000 });
  assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'done', await errorsText(page));
}

/** Page problems other than the panic the test asked for (the wasm panic hook logs it). */
const unexpected = (problems) => problems.filter((p) => !/debug panic|unreachable|RuntimeError|the solver crashed|did not answer/.test(p));

describe('robustness in the browser', { timeout: 900_000 }, () => {
  const env = {};

  before(async () => {
    assertSolverPackageBuilt('pkg-test');
    env.outDir = mkdtempSync(join(tmpdir(), 'garment-robustness-'));
    await buildSite(env.outDir, { solverPkg: 'pkg-test' });
    env.site = await serveStatic(env.outDir, '/robustness/');
    env.browser = await launchBrowser();
  });

  after(async () => {
    await env.browser?.close();
    await env.site?.stop();
    if (env.outDir) rmSync(env.outDir, { recursive: true, force: true });
  });

  test('a panic in the session worker is reported, the worker restarts and the meshes load again; the job is kept', async () => {
    const { page, problems } = await openCow(env, '&debug-faults');
    const job = await jobOf(page);
    const outcome = await page.evaluate(() => window.garmentApp.app.solver.debugFault('panic').then(() => 'no error', (error) => error.message));
    assert.match(outcome, /the solver crashed/);
    await page.waitForFunction(() => document.querySelector('#errors').innerText.includes('restarted after a crash'), null, { timeout: 30_000 });
    await bothSidesReady(page);
    assert.match(await errorsText(page), /your markers, loops, weights and files are kept/);
    assert.deepEqual(await jobOf(page), job, 'markers, loops and weights survive');
    writeFileSync(join(repoDir, 'docs/robustness-restart.png'), await page.screenshot());
    // The restarted solver works: a whole transfer, whose result the session worker loads.
    await transferDone(page);
    assert.deepEqual(unexpected(problems), []);
    await page.close();
  });

  test('a panic in the transfer worker fails that run with the message; the session is as before and the next run works', async () => {
    const { page, problems } = await openCow(env, '&debug-faults');
    const job = await jobOf(page);
    await page.evaluate(() => {
      window.garmentApp.app.transferClient.debugFaultNextRun = 'panic';
    });
    await page.click('#transfer');
    await page.waitForFunction(() => document.body.dataset.transfer !== 'running', null, { timeout: 60_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'failed');
    assert.match(await errorsText(page), /Internal error \(please report\): the solver crashed/);
    assert.deepEqual(await jobOf(page), job);
    await bothSidesReady(page);
    await transferDone(page);
    assert.deepEqual(unexpected(problems), []);
    await page.close();
  });

  test('the transfer watchdog stops a hung worker after its timeout; the session is as before and the next run works', async () => {
    const { page, problems } = await openCow(env, '&debug-faults');
    const job = await jobOf(page);
    await page.evaluate(() => {
      const client = window.garmentApp.app.transferClient;
      client.watchdogMs = 3000; // the default is TRANSFER_WATCHDOG_MS (5 minutes)
      client.debugFaultNextRun = 'hang';
    });
    await page.click('#transfer');
    await page.waitForFunction(() => document.body.dataset.transfer !== 'running', null, { timeout: 60_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.transfer), 'failed');
    assert.match(await errorsText(page), /the transfer stopped answering: nothing for 3 s after 'starting'; it was stopped and your job is as before/);
    assert.deepEqual(await jobOf(page), job);
    await bothSidesReady(page);
    await page.evaluate(() => {
      window.garmentApp.app.transferClient.watchdogMs = 300_000;
    });
    await transferDone(page);
    assert.deepEqual(unexpected(problems), []);
    await page.close();
  });

  test('the session watchdog replaces a hung solver worker and the meshes load again', async () => {
    const { page, problems } = await openCow(env, '&debug-faults');
    const job = await jobOf(page);
    const outcome = await page.evaluate(() => {
      const solver = window.garmentApp.app.solver;
      solver.watchdogMs = 3000; // the default is SESSION_WATCHDOG_MS (3 minutes)
      return solver.debugFault('hang').then(() => 'no error', (error) => error.message);
    });
    assert.match(outcome, /the solver did not answer \(debug hang\) within 3 s and was restarted; your job and files are kept/);
    await page.evaluate(() => {
      window.garmentApp.app.solver.watchdogMs = 180_000;
    });
    await bothSidesReady(page);
    assert.deepEqual(await jobOf(page), job);
    assert.deepEqual(unexpected(problems), []);
    await page.close();
  });

  test('Cancel at each stage leaves the session as it was before Transfer', async () => {
    const { page, problems } = await openCow(env);
    const job = await jobOf(page);
    const cancelledIn = [];
    for (const stage of ['load', 'scale', 'correspondence', 'garment 1 shape transfer', 'garment 1 fitting', 'garment 1 texture']) {
      // Clicked in the page, in the same task that sees the stage start: the stage is surely running.
      const outcome = await page.evaluate(
        (stage) =>
          new Promise((done) => {
            let started = false;
            const check = () => {
              const state = document.body.dataset.transfer;
              if (state === 'running') started = true;
              const row = document.querySelector(`#stages .stage[data-stage="${stage}"][data-state="running"]`);
              if (started && state === 'running' && row) {
                observer.disconnect();
                document.querySelector('#cancel').click();
                done('cancel clicked');
              } else if (started && state !== 'running') {
                observer.disconnect();
                done(`ended ${state}`);
              }
            };
            const observer = new MutationObserver(check);
            observer.observe(document.body, { subtree: true, attributes: true, childList: true });
            document.querySelector('#transfer').click();
            check();
          }),
        stage,
      );
      assert.equal(outcome, 'cancel clicked', `the transfer ended before stage ${stage} showed as running`);
      await page.waitForFunction(() => document.body.dataset.transfer === 'cancelled', null, { timeout: 30_000 });
      cancelledIn.push(stage);
      assert.deepEqual(await jobOf(page), job, `cancelled in ${stage}: the job is unchanged`);
      for (const side of ['source', 'target']) assert.equal(await page.locator(`#side-${side}`).getAttribute('data-state'), 'ready', `${side} after cancel in ${stage}`);
      assert.equal(await page.evaluate(() => window.garmentApp.resultUvs()), null, `cancelled in ${stage}: no result`);
      assert.equal(await errorsText(page), '', `cancelled in ${stage}: no error`);
    }
    assert.equal(cancelledIn.length, 6);
    await transferDone(page);
    assert.deepEqual(unexpected(problems), []);
    await page.close();
  });

  test('autosave restores the job after the tab crashes', async () => {
    const { page } = await openCow(env);
    const job = await jobOf(page);
    const removed = job.markers[0];
    await page.evaluate((marker) => window.garmentApp.app.execute({ type: 'marker.delete', index: 0, marker }), removed);
    const edited = await jobOf(page);
    assert.equal(edited.markers.length, job.markers.length - 1);
    await page.waitForFunction((count) => JSON.parse(localStorage.getItem('garment-transfer:job') ?? '{"markers":[]}').markers.length === count, edited.markers.length, { timeout: 10_000 });
    // Crash the renderer: nothing runs at unload.
    await page.goto('chrome://crash').catch(() => {});
    await page.close().catch(() => {});
    const reopened = await openApp(env.browser.context, env.site.url);
    assert.equal(reopened.ready, 'true', reopened.errors);
    assert.deepEqual(await jobOf(reopened.page), edited, 'the last edit is restored');
    await reopened.page.evaluate(() => localStorage.clear());
    await reopened.page.close();
  });

  test('a file over the size limit is refused on its size, before it is read', async () => {
    const { page } = await openCow(env);
    const job = await jobOf(page);
    await page.evaluate(() => {
      // A File whose size is over the limit without holding the bytes: only `size` is looked at.
      const huge = new File([new Uint8Array(8)], 'huge.obj');
      Object.defineProperty(huge, 'size', { value: 600 * 1024 * 1024 });
      Object.defineProperty(huge, 'arrayBuffer', { value: () => Promise.reject(new Error('the file was read')) });
      const transfer = new DataTransfer();
      transfer.items.add(huge);
      const files = [huge];
      Object.defineProperty(transfer, 'files', { value: Object.assign(files, { item: (k) => files[k] }) });
      for (const type of ['dragenter', 'dragover', 'drop']) {
        document.querySelector('#side-target').dispatchEvent(new DragEvent(type, { bubbles: true, cancelable: true, dataTransfer: transfer }));
      }
    });
    await page.waitForFunction(() => document.querySelector('#errors').innerText.includes('huge.obj'), null, { timeout: 10_000 });
    assert.match(await errorsText(page), /Cannot load huge\.obj: the file is 600 MB; the limit is 512 MB/);
    assert.doesNotMatch(await errorsText(page), /the file was read/);
    assert.deepEqual(await jobOf(page), job);
    assert.match(await page.locator('#mesh-limits').innerText(), /Meshes up to 512 MB and 2,000,000 triangles/);
    writeFileSync(join(repoDir, 'docs/robustness-oversize.png'), await page.screenshot());
    await page.close();
  });
});
