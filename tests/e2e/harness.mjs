// Shared pieces of the end-to-end tests: a free port, the Vite dev server, a static server for the
// build, headless Chromium (playwright-core, the system's /usr/bin/chromium), and pixel statistics of
// a screenshot, decoded in the page itself (no PNG decoder needed in Node).
import { spawn } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, statSync } from 'node:fs';
import { createServer } from 'node:http';
import { createServer as createNetServer } from 'node:net';
import { tmpdir } from 'node:os';
import { extname, join, normalize, resolve } from 'node:path';
import { after, before } from 'node:test';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

export const repoDir = fileURLToPath(new URL('../../', import.meta.url));
export const CHROMIUM = process.env.CHROMIUM_PATH ?? '/usr/bin/chromium';

/**
 * Fails early, in words, when the wasm package the app imports has not been built: the shipped
 * solver-wasm/pkg, or `dir` (pkg-test: the test build with the fault hook, see buildSite).
 */
export function assertSolverPackageBuilt(dir = 'pkg') {
  const pkg = join(repoDir, `solver-wasm/${dir}/garment_solver.js`);
  if (!existsSync(pkg)) throw new Error(`${pkg} is missing: run \`node scripts/setup.mjs ${dir === 'pkg' ? '--web' : '--test'}\` first`);
}

export function freePort() {
  return new Promise((resolvePort, reject) => {
    const server = createNetServer();
    server.once('error', reject);
    server.listen(0, '127.0.0.1', () => {
      const { port } = /** @type {import('node:net').AddressInfo} */ (server.address());
      server.close(() => resolvePort(port));
    });
  });
}

/** Starts `vite` (dev server) on a free port; resolves once it answers. */
export async function startVite() {
  const port = await freePort();
  const child = spawn(
    process.execPath,
    ['node_modules/vite/bin/vite.js', '--config', 'web/vite.config.ts', '--port', String(port), '--strictPort', '--host', '127.0.0.1'],
    { cwd: repoDir, stdio: ['ignore', 'pipe', 'pipe'], env: { ...process.env, FORCE_COLOR: '0' } },
  );
  let output = '';
  child.stdout.on('data', (chunk) => (output += chunk));
  child.stderr.on('data', (chunk) => (output += chunk));
  const url = `http://127.0.0.1:${port}/`;
  const stop = () => stopChild(child);
  try {
    await waitForHttp(url, 60_000, () => child.exitCode !== null);
  } catch (error) {
    await stop();
    throw new Error(`vite did not start: ${error.message}\n${output}`);
  }
  return { url, stop, output: () => output };
}

/**
 * Runs `vite build` into `outDir`; `solverPkg` 'pkg-test' builds the app on the solver's test build
 * (the fault hook debug_panic) instead of the shipped solver-wasm/pkg (web/vite.config.ts).
 */
export async function buildSite(outDir, { solverPkg = 'pkg' } = {}) {
  const child = spawn(
    process.execPath,
    ['node_modules/vite/bin/vite.js', 'build', '--config', 'web/vite.config.ts', '--outDir', outDir, '--emptyOutDir'],
    { cwd: repoDir, stdio: ['ignore', 'pipe', 'pipe'], env: { ...process.env, FORCE_COLOR: '0', GARMENT_SOLVER_PKG: solverPkg } },
  );
  let output = '';
  child.stdout.on('data', (chunk) => (output += chunk));
  child.stderr.on('data', (chunk) => (output += chunk));
  const code = await new Promise((done) => child.on('exit', done));
  if (code !== 0) throw new Error(`vite build exited with ${code}:\n${output}`);
  return output;
}

const MIME = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript',
  '.css': 'text/css',
  '.wasm': 'application/wasm',
  '.png': 'image/png',
  '.obj': 'text/plain',
  '.glb': 'model/gltf-binary',
  '.md': 'text/markdown; charset=utf-8',
};

/** Serves `dir` under the URL path `prefix` (e.g. "/some/project/") on a free port: a plain static host. */
export async function serveStatic(dir, prefix) {
  const root = resolve(dir);
  const server = createServer((request, response) => {
    const path = decodeURIComponent(new URL(request.url ?? '/', 'http://x').pathname);
    if (!path.startsWith(prefix)) {
      response.writeHead(404).end('outside the site');
      return;
    }
    let file = normalize(join(root, path.slice(prefix.length)));
    if (!file.startsWith(root)) {
      response.writeHead(403).end();
      return;
    }
    if (existsSync(file) && statSync(file).isDirectory()) file = join(file, 'index.html');
    if (!existsSync(file)) {
      response.writeHead(404).end('not found');
      return;
    }
    response.writeHead(200, { 'content-type': MIME[extname(file)] ?? 'application/octet-stream' });
    response.end(readFileSync(file));
  });
  const port = await freePort();
  await new Promise((done) => server.listen(port, '127.0.0.1', done));
  return { url: `http://127.0.0.1:${port}${prefix}`, stop: () => new Promise((done) => server.close(done)) };
}

/** Headless Chromium in a fresh profile; `close()` also removes the profile. */
export async function launchBrowser() {
  const profile = mkdtempSync(join(tmpdir(), 'garment-e2e-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    viewport: { width: 1280, height: 800 },
    args: [
      '--headless',
      '--no-sandbox',
      '--disable-gpu',
      '--enable-unsafe-swiftshader',
      '--enable-unsafe-webgpu',
      '--disable-quic',
      '--no-first-run',
      '--disable-background-networking',
      '--disable-component-update',
      '--disable-sync',
    ],
  });
  return {
    context,
    close: async () => {
      await context.close().catch(() => {});
      rmSync(profile, { recursive: true, force: true });
    },
  };
}

/**
 * Registers `before` / `after` hooks in the calling `describe`: the solver package checked, a Vite
 * dev server and a browser started before its tests and stopped after. Returns where they are once
 * started (`vite.url`, `browser.context`).
 */
export function withAppServer() {
  const shared = { vite: null, browser: null };
  before(async () => {
    assertSolverPackageBuilt();
    shared.vite = await startVite();
    shared.browser = await launchBrowser();
  });
  after(async () => {
    await shared.browser?.close();
    await shared.vite?.stop();
  });
  return shared;
}

/**
 * Opens `url`, records page errors, and waits until the app says it is ready (or failed).
 * `initScript` (a function) runs in the page before any of its own scripts.
 */
export async function openApp(context, url, timeoutMs = 120_000, initScript = null) {
  const page = await context.newPage();
  if (initScript) await page.addInitScript(initScript);
  const problems = [];
  page.on('pageerror', (error) => problems.push(`pageerror: ${error.message}`));
  page.on('console', (message) => {
    if (message.type() === 'error') problems.push(`console: ${message.text()}`);
  });
  let documentOrigin = null;
  page.on('framenavigated', (frame) => {
    // The dev server reloads a page when it finds new dependencies: that must not happen mid-test.
    // (The app's own history.replaceState is a navigation of the same document: that is fine.)
    if (documentOrigin === null || frame !== page.mainFrame()) return;
    const was = documentOrigin;
    void page
      .evaluate(() => performance.timeOrigin)
      .then((origin) => {
        if (origin !== was && documentOrigin === was) problems.push(`the page navigated by itself to ${frame.url()}`);
      })
      .catch(() => {});
  });
  await page.goto(url);
  documentOrigin = await page.evaluate(() => performance.timeOrigin);
  try {
    await page.waitForFunction(() => document.body.dataset.ready !== 'false', null, { timeout: timeoutMs });
  } catch (error) {
    throw new Error(`${url} did not get ready: ${error.message}\npage problems: ${problems.join('\n') || 'none'}`);
  }
  const ready = await page.evaluate(() => document.body.dataset.ready);
  const errors = await page.locator('#errors').innerText();
  return { page, ready, errors, problems };
}

/**
 * Pixel statistics of each CSS-pixel rectangle in a PNG screenshot: the share of pixels that differ
 * from the rectangle's background (its most common colour on the border) and the number of distinct
 * colours (5 bits a channel). Decoded by the page's own image decoder.
 */
export async function screenshotStats(page, png, rects) {
  return page.evaluate(
    async ({ dataUrl, rects }) => {
      const image = new Image();
      image.src = dataUrl;
      await image.decode();
      const canvas = document.createElement('canvas');
      canvas.width = image.naturalWidth;
      canvas.height = image.naturalHeight;
      const context = canvas.getContext('2d', { willReadFrequently: true });
      context.drawImage(image, 0, 0);
      const scale = image.naturalWidth / window.innerWidth;
      return rects.map((rect) => {
        const x = Math.round(rect.x * scale);
        const y = Math.round(rect.y * scale);
        const width = Math.round(rect.width * scale);
        const height = Math.round(rect.height * scale);
        const { data } = context.getImageData(x, y, width, height);
        const key = (k) => (data[k] << 16) | (data[k + 1] << 8) | data[k + 2];
        const border = new Map();
        for (let column = 0; column < width; column++) {
          for (const row of [0, height - 1]) {
            const colour = key(4 * (row * width + column));
            border.set(colour, (border.get(colour) ?? 0) + 1);
          }
        }
        const background = [...border.entries()].sort((a, b) => b[1] - a[1])[0][0];
        let covered = 0;
        const colours = new Set();
        for (let k = 0; k < data.length; k += 4) {
          const colour = key(k);
          const distance =
            Math.abs(data[k] - ((background >> 16) & 255)) +
            Math.abs(data[k + 1] - ((background >> 8) & 255)) +
            Math.abs(data[k + 2] - (background & 255));
          if (distance > 24) covered++;
          colours.add(((data[k] >> 3) << 10) | ((data[k + 1] >> 3) << 5) | (data[k + 2] >> 3));
        }
        return { coverage: covered / (width * height), distinctColours: colours.size, background };
      });
    },
    { dataUrl: `data:image/png;base64,${png.toString('base64')}`, rects },
  );
}

/** Drops files (name -> bytes) on `selector` through a synthetic DataTransfer. */
export async function dropFiles(page, selector, files) {
  const payload = Object.entries(files).map(([name, bytes]) => ({ name, base64: Buffer.from(bytes).toString('base64') }));
  await page.evaluate(
    ({ selector, payload }) => {
      const transfer = new DataTransfer();
      for (const { name, base64 } of payload) {
        const binary = atob(base64);
        const bytes = new Uint8Array(binary.length);
        for (let k = 0; k < binary.length; k++) bytes[k] = binary.charCodeAt(k);
        transfer.items.add(new File([bytes], name));
      }
      const target = document.querySelector(selector);
      for (const type of ['dragenter', 'dragover', 'drop']) {
        target.dispatchEvent(new DragEvent(type, { bubbles: true, cancelable: true, dataTransfer: transfer }));
      }
    },
    { selector, payload },
  );
}

export async function viewportRects(page) {
  return page.evaluate(() =>
    ['source', 'target'].map((side) => {
      const box = document.querySelector(`[data-testid="viewport-${side}"]`).getBoundingClientRect();
      return { x: box.x, y: box.y, width: box.width, height: box.height };
    }),
  );
}

async function waitForHttp(url, timeoutMs, gaveUp) {
  const deadline = Date.now() + timeoutMs;
  let lastError = 'no answer';
  while (Date.now() < deadline) {
    if (gaveUp()) throw new Error('the server exited');
    try {
      const response = await fetch(url);
      if (response.ok) return;
      lastError = `HTTP ${response.status}`;
    } catch (error) {
      lastError = error.message;
    }
    await new Promise((done) => setTimeout(done, 250));
  }
  throw new Error(`${url}: ${lastError} after ${timeoutMs} ms`);
}

function stopChild(child) {
  if (child.exitCode !== null || child.signalCode !== null) return Promise.resolve();
  return new Promise((done) => {
    const timer = setTimeout(() => child.kill('SIGKILL'), 5000);
    child.once('exit', () => {
      clearTimeout(timer);
      done();
    });
    child.kill('SIGTERM');
  });
}

/** Moves the animation timeline's scrub (the rigged target's clip) to `time` seconds, as a user would. */
export async function seekAnimation(page, time) {
  await page.evaluate((t) => {
    const scrub = document.querySelector('#animation-time');
    scrub.value = String(t);
    scrub.dispatchEvent(new Event('input'));
  }, time);
}
