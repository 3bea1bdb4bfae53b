// The Blender add-on (issue 20), headless: the zip that `npm run blender-addon` writes is installed
// into a fresh Blender (`blender -b --factory-startup`), which loads a human-to-human preset's meshes,
// makes the marker empties, checks the panel's errors on bad input, runs Transfer through the command
// line and checks the result (tests/blender/addon_test.py says what); it renders
// docs/screenshots/blender-addon.png. Blender comes from the distribution (`node scripts/setup.mjs
// --test` installs it with apt when root); BLENDER names another binary.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { ROOT } from './helpers.mjs';

const BLENDER = process.env.BLENDER || 'blender';
// One garment of the preset (the shirt): the quickest transfer that still runs every stage.
const PRESET = path.join(ROOT, 'public', 'presets', 'shirt-and-pants-human-to-female.job.json');
const SCREENSHOT = path.join(ROOT, 'docs', 'screenshots', 'blender-addon.png');
/** A run that takes longer than this is a hang. */
const BLENDER_TIMEOUT_MS = 10 * 60 * 1000;

test('the Blender add-on moves a preset\'s shirt onto the target in headless Blender', (t) => {
  const version = spawnSync(BLENDER, ['--version'], { encoding: 'utf8' });
  assert.ok(!version.error && version.status === 0,
    `Blender not found (${BLENDER}: ${version.error?.code ?? `exit ${version.status}`}): install it with \`apt-get install -y blender\` (node scripts/setup.mjs --test does, as root) or set BLENDER to its path`);

  const work = fs.mkdtempSync(path.join(os.tmpdir(), 'gt-blender-'));
  const zip = path.join(work, 'garment_transfer_blender.zip');
  const pack = spawnSync(process.execPath, [path.join(ROOT, 'scripts', 'blender-addon.mjs'), '--out', zip], { encoding: 'utf8' });
  assert.equal(pack.status, 0, `scripts/blender-addon.mjs failed: ${pack.stderr}`);

  fs.mkdirSync(path.dirname(SCREENSHOT), { recursive: true });
  const run = spawnSync(BLENDER, ['-b', '--factory-startup', '--python-exit-code', '1', '--python', path.join(ROOT, 'tests', 'blender', 'addon_test.py'), '--',
    '--zip', zip, '--node', process.execPath, '--cli', path.join(ROOT, 'bin', 'garment-transfer.mjs'), '--preset', PRESET, '--garments', '1',
    '--work', work, '--png', SCREENSHOT], { encoding: 'utf8', timeout: BLENDER_TIMEOUT_MS, maxBuffer: 64 * 1024 * 1024 });
  const output = `${run.stdout}${run.stderr}`;
  const checks = output.split('\n').filter((l) => /^(ok|FAIL|status:|summary:) /.test(l) || /^blender add-on test:/.test(l));
  assert.ok(!run.error, `blender did not finish: ${run.error?.message}\n${output.slice(-4000)}`);
  assert.equal(run.status, 0, `the add-on test failed:\n${checks.join('\n') || output.slice(-4000)}`);
  assert.ok(checks.some((l) => l.startsWith('ok   Transfer finished')), `no transfer ran:\n${output.slice(-4000)}`);
  assert.ok(fs.statSync(SCREENSHOT).size > 0, `${SCREENSHOT} is empty`);
  for (const line of checks) t.diagnostic(line);
  fs.rmSync(work, { recursive: true, force: true });
});
