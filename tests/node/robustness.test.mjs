// Robustness of the command line and the Node package (issue 8): every bad file or job gets one line
// naming it on standard error and exit status 1, nothing is left at --out, the size limits are stated
// by --help and checked before a file is read, and a panic inside the wasm module is an exception
// the host can catch. The messages are the ones docs/robustness.md quotes.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { ROOT, asset, cli, solver, testSolver } from './helpers.mjs';

const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'gt-robust-'));
const write = (name, content) => {
  const file = path.join(dir, name);
  fs.writeFileSync(file, content);
  return file;
};
const TETRA = fs.readFileSync(path.join(ROOT, 'solver-wasm/fuzz/seeds/gltf/tetra-data-uri.gltf'), 'utf8');
const PRESET = JSON.parse(fs.readFileSync(path.join(ROOT, 'public/presets/shirt-human-to-cow.job.json'), 'utf8'));

/** Runs the command line, which must fail with one line that matches `pattern`; returns the line. */
function refusedByCli(args, pattern) {
  const { status, stdout, stderr } = cli(...args);
  const lines = stderr.trim().split('\n').filter((line) => !/^\[\d+\.\d s\]/.test(line)); // progress lines
  assert.equal(status, 1, `${args.join(' ')}: exit ${status}\n${stdout}${stderr}`);
  assert.equal(lines.length, 1, `one line:\n${stderr}`);
  assert.match(lines[0], pattern);
  return lines[0];
}

test('bad mesh files: one line naming the file, exit 1', () => {
  const cases = [
    ['empty.obj', '', /empty\.obj: the file is empty/],
    ['empty.glb', '', /empty\.glb: the file is empty/],
    ['notes.obj', 'Dear diary, today I modelled nothing.\n', /notes\.obj: no faces found/],
    ['broken.obj', 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n', /broken\.obj, line 4: .*vertex 9/],
    ['nan.obj', 'v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n', /nan\.obj, line 2: coordinate 'nan' is not finite/],
    ['bad.gltf', '{ "asset": { "version": "2.0" }, "meshes": [ }', /bad\.gltf: the glTF JSON is invalid/],
    ['lines.gltf', TETRA.replace('"mode":4', '"mode":1'), /lines\.gltf: .*only primitives of mode Lines: export the mesh as triangles/],
    [
      'draco.gltf',
      TETRA.replace('"asset"', '"extensionsUsed":["KHR_draco_mesh_compression"],"extensionsRequired":["KHR_draco_mesh_compression"],"asset"'),
      /draco\.gltf: .*KHR_draco_mesh_compression.*export it again without Draco compression/,
    ],
    ['dangling.gltf', TETRA.replace('"accessors":[', '"accessors":[],"unused":['), /dangling\.gltf: .*refers to accessor 0, but the file has 0 accessors/],
  ];
  const fox = fs.readFileSync(asset('quadrupeds/fox/Fox.glb'));
  cases.push(['truncated.glb', fox.subarray(0, fox.length / 2), /truncated\.glb: the file is truncated: its \.glb header says \d+ bytes, but it has \d+ \(download or copy it again\)$/m]);
  for (const [name, content, pattern] of cases) refusedByCli(['inspect', write(name, content)], pattern);
  refusedByCli(['inspect', path.join(dir, 'nowhere.obj')], /nowhere\.obj: cannot read the file \(no such file\)/);
});

test('odd geometry loads with warnings that say what is odd', () => {
  const file = write('fin.obj', 'v 0 0 0\nv 1 0 0\nv 0.5 1 0\nv 0.5 -1 0\nv 0.5 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\nf 1 2 3\n');
  const { status, stdout, stderr } = cli('inspect', file);
  assert.equal(status, 0, stderr);
  assert.match(stdout, /warning: fin\.obj: 1 triangles repeat the corners of another triangle/);
  assert.match(stdout, /warning: fin\.obj: 1 edges are shared by more than two triangles/);
});

test('--help states the size limits, from the solver itself', () => {
  const { status, stdout } = cli('--help');
  assert.equal(status, 0);
  const limits = JSON.parse(solver().mesh_limits());
  assert.equal(limits.max_file_bytes, 512 * 1024 * 1024);
  assert.equal(limits.max_triangles, 2_000_000);
  assert.match(stdout, /limits: mesh files up to 512 MB and 2,000,000 triangles \(checked before a file is read\)/);
  // The page states the same limits before anything is dropped, and the web client checks the same.
  const html = fs.readFileSync(path.join(ROOT, 'web/index.html'), 'utf8');
  assert.ok(html.includes('Meshes up to 512 MB and 2,000,000 triangles'), 'web/index.html states the limits');
  const client = fs.readFileSync(path.join(ROOT, 'web/src/solver/client.ts'), 'utf8');
  assert.match(client, /maxFileBytes: 512 \* 1024 \* 1024, maxTriangles: 2_000_000/);
});

test('a file over the size limit is refused on its size, before it is read', () => {
  const file = path.join(dir, 'huge.obj');
  fs.closeSync(fs.openSync(file, 'w'));
  fs.truncateSync(file, 512 * 1024 * 1024 + 1); // sparse: no disk used, and never read
  refusedByCli(['inspect', file], /huge\.obj: the file is 512 MB; the limit is 512 MB: decimate the mesh or split it/);
  const job = write('huge.job.json', JSON.stringify({ ...PRESET, source_body: { uri: 'huge.obj' } }));
  refusedByCli(['transfer', job, '--out', path.join(dir, 'huge.glb')], /huge\.obj: the file is 512 MB/);
  assert.ok(!fs.existsSync(path.join(dir, 'huge.glb')));
  fs.rmSync(file);
});

test('bad jobs: one line naming the job and the key or element, nothing written', () => {
  const rebased = (job) => ({
    ...job,
    source_body: { uri: asset('human/makehuman_base.obj') },
    garments: [{ uri: asset('garments/shirt.obj') }],
    target_body: { uri: asset('quadrupeds/spot/spot.obj') },
  });
  const cases = [
    ['unknown key', { ...PRESET, colour: 'red' }, /job\.json: unknown field `colour`/],
    ['wrong type', { ...PRESET, version: 'one' }, /job\.json: "version": invalid type: string "one", expected u32/],
    ['loop source side missing', { ...PRESET, loops: [{ ...PRESET.loops[0], source: [] }] }, /loop 0 \('chest'\) has no source points/],
    ['loop with one point', { ...PRESET, loops: [{ ...PRESET.loops[0], source: [PRESET.loops[0].source[0]] }] }, /loop 0 \('chest'\) has 1 source point\(s\); a loop needs at least 2/],
    ['weight below 0', { ...PRESET, texture_weights: [{ garment: 0, center: [0, 0, 0], radius: 1, weight: -1 }] }, /texture weight 0 needs .* weight >= 0 \(got radius 1, weight -1\)/],
  ];
  for (const [name, job, pattern] of cases) {
    const file = write(`${name.replace(/ /g, '-')}.job.json`, JSON.stringify(rebased(job)));
    const out = path.join(dir, `${name.replace(/ /g, '-')}.glb`);
    refusedByCli(['transfer', file, '--out', out], pattern);
    assert.ok(!fs.existsSync(out), `${name}: nothing at --out`);
    assert.deepEqual(fs.readdirSync(dir).filter((f) => f.includes('.partial-')), [], 'no temporary files left');
  }
  refusedByCli(['transfer', write('not-json.job.json', '{ version: 1'), '--out', path.join(dir, 'x.glb')], /not-json\.job\.json: not valid JSON/);
  refusedByCli(['transfer', write('missing.job.json', JSON.stringify({ ...PRESET, source_body: { uri: 'gone.obj' } })), '--out', path.join(dir, 'x.glb')], /the source body file 'gone\.obj' is missing/);
});

test('a panic inside the wasm module is an exception the host catches, and the next instance works', () => {
  const core = testSolver(); // the fault hook is only in the test build
  assert.throws(() => core.debug_panic('node test'), (error) => error instanceof WebAssembly.RuntimeError);
  // The command line starts a fresh instance per run: a crash in one run does not outlive it.
  const { status, stderr } = cli('inspect', asset('garments/shirt.obj'));
  assert.equal(status, 0, stderr);
});

test("the core's errors carry their kind: bad input is 'input' (the app and the CLI tell it from a solver failure)", () => {
  const { Session } = solver();
  const session = new Session();
  let thrown;
  try {
    session.load_mesh('notes.obj', new TextEncoder().encode('Dear diary, today I modelled nothing.\n'));
  } catch (error) {
    thrown = error;
  }
  assert.ok(thrown instanceof Error, 'a JS Error');
  assert.match(thrown.message, /notes\.obj: no faces found/);
  assert.equal(thrown.kind, 'input');
});

test('a resolver that throws is reported as what it threw, not as a missing file', () => {
  const job = { ...PRESET, source_body: { uri: 'body.obj' } };
  let thrown;
  try {
    new (solver().Transferer)().transfer(JSON.stringify(job), 'thrower.job.json', (uri) => {
      throw new Error(`no access to ${uri}`);
    }, undefined, false);
  } catch (error) {
    thrown = error;
  }
  assert.ok(thrown instanceof Error);
  assert.match(thrown.message, /thrower\.job\.json: the source body file 'body\.obj' could not be read \(no access to body\.obj\)/);
  assert.equal(thrown.kind, 'input');
});
