// What is not product code stays out of the shipped packages (issue 19): neither the web package the
// app bundles (solver-wasm/pkg, `npm start` / `npm run build`) nor the command line's
// (solver-wasm/pkg-node) offers the test-only fault hook `debug_panic` or a benchmark, in the JS glue
// (loaded), its .d.ts or the wasm module's own exports. The test builds (`setup.mjs --test`, features
// bench + debug-faults) do offer them, so the names looked for are the real ones.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';
import { pathToFileURL } from 'node:url';
import { ROOT } from './helpers.mjs';

/** The exports of the features `debug-faults` (the hook) and `bench` (api.rs). */
const NOT_SHIPPED = ['debug_panic', 'run_solver_benchmark', 'run_scale_benchmark', 'run_texture_benchmark'];
/** Product exports every surface of every package has: a list that lost them would prove nothing. */
const PRODUCT = ['mesh_limits', 'memory_stats'];

/** The names the package `dir` (under solver-wasm/, wasm-pack target `target`) offers, per surface. */
async function exportedNames(dir, target) {
  const file = (name) => path.join(ROOT, 'solver-wasm', dir, name);
  const glue = file('garment_solver.js');
  const js = target === 'web' ? await import(pathToFileURL(glue).href) : createRequire(import.meta.url)(glue);
  const dts = fs.readFileSync(file('garment_solver.d.ts'), 'utf8');
  const wasm = new WebAssembly.Module(fs.readFileSync(file('garment_solver_bg.wasm')));
  return {
    js: Object.keys(js),
    dts: [...dts.matchAll(/^export (?:declare )?(?:function|class|const) (\w+)/gm)].map((m) => m[1]),
    wasm: WebAssembly.Module.exports(wasm).map((e) => e.name),
  };
}

for (const [dir, target] of [['pkg', 'web'], ['pkg-node', 'nodejs']]) {
  test(`the shipped package solver-wasm/${dir} has no fault hook and no benchmark`, async () => {
    for (const [surface, names] of Object.entries(await exportedNames(dir, target))) {
      for (const name of PRODUCT) assert.ok(names.includes(name), `${dir} ${surface}: ${name} missing`);
      const found = names.filter((name) => NOT_SHIPPED.includes(name) || /bench|debug_/i.test(name));
      assert.deepEqual(found, [], `${dir} ${surface} exports what is not shipped`);
    }
  });
}

for (const [dir, target] of [['pkg-test', 'web'], ['pkg-node-test', 'nodejs']]) {
  test(`the test build solver-wasm/${dir} has the fault hook and the benchmarks`, async () => {
    for (const [surface, names] of Object.entries(await exportedNames(dir, target))) {
      for (const name of NOT_SHIPPED) assert.ok(names.includes(name), `${dir} ${surface}: ${name} missing`);
    }
  });
}
