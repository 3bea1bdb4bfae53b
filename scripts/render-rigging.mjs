#!/usr/bin/env node
// Renders the rigging preview (issue 9): the shirt moved onto the skinned Fox by the command line
// (`transfer --with-body`, so the file holds the fox, its skeleton and clips), loaded with three's
// GLTFLoader in headless Chromium and posed at evenly spaced frames of each clip asked for. Writes,
// per clip, docs/rigging/<clip>-<k>.png (k < --frames), a contact sheet docs/rigging/<clip>-sheet.png
// and an animated docs/rigging/<clip>.gif of --gif-frames frames over one cycle (Python Pillow).
//
//   node scripts/render-rigging.mjs [--clip Walk,Run] [--frames 6] [--gif-frames 24]
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { launchBrowser, repoDir, serveStatic } from '../tests/e2e/harness.mjs';

const args = process.argv.slice(2);
const option = (name, fallback) => (args.includes(name) ? args[args.indexOf(name) + 1] : fallback);
const clips = option('--clip', 'Walk,Run').split(',');
const frames = Number(option('--frames', '6'));
const gifFrames = Number(option('--gif-frames', '24'));
if (!(frames >= 1 && gifFrames >= frames && gifFrames % frames === 0)) throw new Error(`--gif-frames (${gifFrames}) must be a multiple of --frames (${frames})`);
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
window.render = async (clipName, count, sheetCount) => {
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
  // contact sheet of every (count / sheetCount)-th frame, 3 columns
  const every = count / sheetCount;
  const columns = 3, rows = Math.ceil(sheetCount / columns);
  const sheet = document.createElement('canvas');
  sheet.width = 480 * columns; sheet.height = 360 * rows;
  const g = sheet.getContext('2d');
  for (let k = 0; k < sheetCount; k++) {
    const image = new Image();
    image.src = shots[k * every];
    await image.decode();
    g.drawImage(image, 480 * (k % columns), 360 * Math.floor(k / columns));
    g.fillStyle = '#ddd'; g.font = '14px sans-serif';
    g.fillText(clipName + ' ' + ((clip.duration * k) / sheetCount).toFixed(2) + ' s', 480 * (k % columns) + 8, 360 * Math.floor(k / columns) + 20);
  }
  g.fillStyle = '#aaa'; g.font = '12px sans-serif';
  g.fillText('Fox: model (c) 2014 PixelMannen (CC0 1.0); rigging and animation (c) 2014 tomkranis (CC BY 4.0); conversion to glTF (c) 2017 @AsoboStudio and @scurest (CC BY 4.0)', 8, sheet.height - 8);
  return { shots, sheet: sheet.toDataURL('image/png'), duration: clip.duration };
};
window.pageReady = true;
</script></body></html>`;

const GIF_SCRIPT = `
import sys, os
from PIL import Image
folder, out, ms = sys.argv[1], sys.argv[2], int(sys.argv[3])
frames = [Image.open(os.path.join(folder, f)).convert('RGB').resize((360, 270), Image.LANCZOS) for f in sorted(os.listdir(folder))]
frames[0].save(out, save_all=True, append_images=frames[1:], duration=ms, loop=0, optimize=True)
`;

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
  const write = (name, url) => fs.writeFileSync(path.join(outDir, name), Buffer.from(url.split(',')[1], 'base64'));
  for (const clip of clips) {
    const { shots, sheet, duration } = await page.evaluate(([c, n, m]) => window.render(c, n, m), [clip, gifFrames, frames]);
    if (problems.length) throw new Error(problems.join('\n'));
    const name = clip.toLowerCase();
    const every = gifFrames / frames;
    for (let k = 0; k < frames; k++) write(`${name}-${k}.png`, shots[k * every]);
    write(`${name}-sheet.png`, sheet);
    // The GIF: every frame, at the clip's own speed, looping (Pillow: palette per frame, 360 x 270).
    const frameDir = fs.mkdtempSync(path.join(work, `${name}-`));
    shots.forEach((url, k) => fs.writeFileSync(path.join(frameDir, `${String(k).padStart(3, '0')}.png`), Buffer.from(url.split(',')[1], 'base64')));
    const gif = spawnSync('python3', ['-c', GIF_SCRIPT, frameDir, path.join(outDir, `${name}.gif`), String(Math.round((1000 * duration) / gifFrames))], { encoding: 'utf8' });
    if (gif.status !== 0) throw new Error(`the GIF of ${clip} failed (needs Python 3 with Pillow):\n${gif.stderr}`);
    console.log(`${clip}: wrote ${frames} frames, a contact sheet and a ${gifFrames}-frame GIF to ${path.relative(repoDir, outDir)}/`);
  }
} finally {
  await browser.close();
  await server.stop();
  fs.rmSync(work, { recursive: true, force: true });
}
