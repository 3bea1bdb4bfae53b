#!/usr/bin/env node
// Renders the rigging preview (issue 9): the shirt moved onto the skinned Fox by the command line
// (`transfer --with-body`, so the file holds the fox, its skeleton and clips), loaded with three's
// GLTFLoader in headless Chromium and posed at evenly spaced frames of one clip. Writes
// docs/rigging/<clip>-<k>.png and a contact sheet docs/rigging/<clip>-sheet.png.
//
//   node scripts/render-rigging.mjs [--clip Walk] [--frames 6]
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { launchBrowser, repoDir, serveStatic } from '../tests/e2e/harness.mjs';

const args = process.argv.slice(2);
const option = (name, fallback) => (args.includes(name) ? args[args.indexOf(name) + 1] : fallback);
const clip = option('--clip', 'Walk');
const frames = Number(option('--frames', '6'));
const outDir = path.join(repoDir, 'docs', 'rigging');
fs.mkdirSync(outDir, { recursive: true });

const work = fs.mkdtempSync(path.join(os.tmpdir(), 'gt-render-rig-'));
const glbFile = path.join(work, 'fox.glb');
const run = spawnSync(process.execPath, [path.join(repoDir, 'bin', 'garment-transfer.mjs'), 'transfer', path.join(repoDir, 'public', 'presets', 'shirt-human-to-fox.job.json'), '--out', glbFile, '--with-body'], { encoding: 'utf8' });
if (run.status !== 0) throw new Error(`the transfer failed:\n${run.stderr}`);

const PAGE = `<!doctype html><html><body style="margin:0;background:#262a31">
<script type="importmap">{"imports":{"three":"/node_modules/three/build/three.module.js","three/addons/":"/node_modules/three/examples/jsm/"}}</script>
<script type="module">
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
window.render = async (clipName, count) => {
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setSize(480, 360);
  document.body.append(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x262a31);
  scene.add(new THREE.HemisphereLight(0xeef2ff, 0x50463c, 1.6));
  const key = new THREE.DirectionalLight(0xffffff, 2.2);
  key.position.set(-1, 1.5, 1);
  scene.add(key);
  const gltf = await new GLTFLoader().loadAsync('/result.glb');
  gltf.scene.traverse((o) => { if (o.isSkinnedMesh) o.frustumCulled = false; });
  scene.add(gltf.scene);
  const camera = new THREE.PerspectiveCamera(35, 480 / 360, 1, 5000);
  camera.position.set(-190, 95, 85);
  camera.lookAt(0, 38, -8);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const clip = gltf.animations.find((c) => c.name === clipName);
  if (!clip) throw new Error('no clip ' + clipName + ' (has ' + gltf.animations.map((c) => c.name) + ')');
  mixer.clipAction(clip).play();
  const shots = [];
  for (let k = 0; k < count; k++) {
    mixer.setTime((clip.duration * k) / count);
    renderer.render(scene, camera);
    shots.push(renderer.domElement.toDataURL('image/png'));
  }
  // contact sheet, 3 columns
  const columns = 3, rows = Math.ceil(count / columns);
  const sheet = document.createElement('canvas');
  sheet.width = 480 * columns; sheet.height = 360 * rows;
  const g = sheet.getContext('2d');
  for (let k = 0; k < count; k++) {
    const image = new Image();
    image.src = shots[k];
    await image.decode();
    g.drawImage(image, 480 * (k % columns), 360 * Math.floor(k / columns));
    g.fillStyle = '#ddd'; g.font = '14px sans-serif';
    g.fillText(clipName + ' ' + ((clip.duration * k) / count).toFixed(2) + ' s', 480 * (k % columns) + 8, 360 * Math.floor(k / columns) + 20);
  }
  g.fillStyle = '#aaa'; g.font = '12px sans-serif';
  g.fillText('Fox: model (c) 2014 PixelMannen (CC0 1.0); rigging and animation (c) 2014 tomkranis (CC BY 4.0); conversion to glTF (c) 2017 @AsoboStudio and @scurest (CC BY 4.0)', 8, sheet.height - 8);
  return { shots, sheet: sheet.toDataURL('image/png') };
};
window.pageReady = true;
</script></body></html>`;

const server = await serveStatic(repoDir, '/');
const browser = await launchBrowser();
try {
  const page = await browser.context.newPage();
  const problems = [];
  page.on('pageerror', (e) => problems.push(e.message));
  await page.route('**/render.html', (route) => route.fulfill({ contentType: 'text/html', body: PAGE }));
  await page.route('**/result.glb', (route) => route.fulfill({ contentType: 'model/gltf-binary', body: fs.readFileSync(glbFile) }));
  await page.goto(`${server.url}render.html`);
  await page.waitForFunction(() => window.pageReady === true, null, { timeout: 30_000 });
  const { shots, sheet } = await page.evaluate(([c, n]) => window.render(c, n), [clip, frames]);
  if (problems.length) throw new Error(problems.join('\n'));
  const write = (name, url) => fs.writeFileSync(path.join(outDir, name), Buffer.from(url.split(',')[1], 'base64'));
  shots.forEach((url, k) => write(`${clip.toLowerCase()}-${k}.png`, url));
  write(`${clip.toLowerCase()}-sheet.png`, sheet);
  console.log(`wrote ${shots.length} frames and a contact sheet to ${path.relative(repoDir, outDir)}/`);
} finally {
  await browser.close();
  await server.stop();
  fs.rmSync(work, { recursive: true, force: true });
}
