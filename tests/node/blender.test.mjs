// The Blender add-on (issue 20), headless: the zip that `npm run blender-addon` writes is installed
// into a fresh Blender (`blender -b --factory-startup`), which loads a human-to-human preset's meshes,
// makes the marker empties, checks the panel's errors on bad input, runs Transfer through the command
// line and checks the result (tests/blender/addon_test.py says what); it renders
// docs/screenshots/blender-addon.png. A second run dresses the skinned fox. Blender comes from the
// distribution (`node scripts/setup.mjs --test` installs it and python3-numpy, for its glTF add-on,
// with apt when root); BLENDER names another binary.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { ROOT } from './helpers.mjs';

const BLENDER = process.env.BLENDER || 'blender';
const PRESETS = path.join(ROOT, 'public', 'presets');
const SCREENSHOT = path.join(ROOT, 'docs', 'screenshots', 'blender-addon.png');
/** A run that takes longer than this is a hang. */
const BLENDER_TIMEOUT_MS = 10 * 60 * 1000;

/** Runs tests/blender/addon_test.py on a preset in headless Blender; returns its check lines. */
function addonTest(preset, extraArgs) {
  const version = spawnSync(BLENDER, ['--version'], { encoding: 'utf8' });
  assert.ok(!version.error && version.status === 0,
    `Blender not found (${BLENDER}: ${version.error?.code ?? `exit ${version.status}`}): install it with \`apt-get install -y blender python3-numpy\` (node scripts/setup.mjs --test does, as root) or set BLENDER to its path`);

  const work = fs.mkdtempSync(path.join(os.tmpdir(), 'gt-blender-'));
  const zip = path.join(work, 'garment_transfer_blender.zip');
  const pack = spawnSync(process.execPath, [path.join(ROOT, 'scripts', 'blender-addon.mjs'), '--out', zip], { encoding: 'utf8' });
  assert.equal(pack.status, 0, `scripts/blender-addon.mjs failed: ${pack.stderr}`);

  const run = spawnSync(BLENDER, ['-b', '--factory-startup', '--python-exit-code', '1', '--python', path.join(ROOT, 'tests', 'blender', 'addon_test.py'), '--',
    '--zip', zip, '--node', process.execPath, '--cli', path.join(ROOT, 'bin', 'garment-transfer.mjs'), '--preset', path.join(PRESETS, preset),
    '--work', work, ...extraArgs], { encoding: 'utf8', timeout: BLENDER_TIMEOUT_MS, maxBuffer: 64 * 1024 * 1024 });
  const output = `${run.stdout}${run.stderr}`;
  const checks = output.split('\n').filter((l) => /^(ok|FAIL|status:|summary:) /.test(l) || /^blender add-on test:/.test(l));
  assert.ok(!run.error, `blender did not finish: ${run.error?.message}\n${output.slice(-4000)}`);
  assert.equal(run.status, 0, `the add-on test failed:\n${checks.join('\n') || output.slice(-4000)}`);
  assert.ok(checks.some((l) => l.startsWith('ok   Transfer finished')), `no transfer ran:\n${output.slice(-4000)}`);
  fs.rmSync(work, { recursive: true, force: true });
  return checks;
}

// The shirt of a human-to-human preset: the quickest transfer that still runs every stage.
test('the Blender add-on moves a preset\'s shirt onto the target in headless Blender', (t) => {
  fs.mkdirSync(path.dirname(SCREENSHOT), { recursive: true });
  const checks = addonTest('shirt-and-pants-human-to-female.job.json', ['--garments', '1', '--png', SCREENSHOT]);
  assert.ok(fs.statSync(SCREENSHOT).size > 0, `${SCREENSHOT} is empty`);
  for (const line of checks) t.diagnostic(line);
});

// A skinned target (the fox .glb under its armature): the result is bound to the fox's own armature.
test('the Blender add-on binds the shirt to a skinned target\'s armature', (t) => {
  const checks = addonTest('shirt-human-to-fox.job.json', []);
  assert.ok(checks.some((l) => l.startsWith('ok   ') && l.includes("bound to the target's armature")), checks.join('\n'));
  for (const line of checks) t.diagnostic(line);
});
