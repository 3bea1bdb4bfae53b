// The solver's structure as the README's architecture section draws it (issue 19): its modules
// depend on each other bottom-up, with no import cycle, and no solver state lives in a thread-local
// (the solve context and the correspondence cache are passed and owned, see solve_context.rs).
//
// A module's dependencies are the top-level modules its code names as `crate::name` (in a path or a
// `use crate::{a, b::c}` group); comments and `#[cfg(test)]` modules are left out.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { ROOT } from './helpers.mjs';

const SRC = path.join(ROOT, 'solver-wasm', 'src');

/** Every .rs file under dir. */
function rustFiles(dir) {
  return fs.readdirSync(dir, { withFileTypes: true }).flatMap((e) => {
    const full = path.join(dir, e.name);
    if (e.isDirectory()) return rustFiles(full);
    return e.name.endsWith('.rs') ? [full] : [];
  });
}

/** The top-level module a file belongs to (`src/gpu/pcg.rs` -> `gpu`, `src/lib.rs` -> `lib`). */
function moduleOf(file) {
  return path.relative(SRC, file).split(path.sep)[0].replace(/\.rs$/, '');
}

/** The file's code without comments, string literals and its `#[cfg(test)] mod` blocks. */
function codeOf(text) {
  const cut = text.search(/#\[cfg\(test\)\]\s*mod\s+\w+\s*\{/);
  const code = cut >= 0 ? text.slice(0, cut) : text;
  return code.replace(/\/\/.*$/gm, '').replace(/"(?:[^"\\]|\\.)*"/g, '""');
}

/** The top-level modules `code` names through `crate::`. */
export function dependencies(code) {
  const found = new Set();
  for (const m of code.matchAll(/crate::(\w+)/g)) found.add(m[1]);
  for (const group of code.matchAll(/crate::\{([^}]*)\}/g)) {
    for (const m of group[1].matchAll(/(?:^|,)\s*(\w+)/g)) found.add(m[1]);
  }
  return found;
}

/** The module graph of the crate: module -> the modules it names. */
function moduleGraph() {
  const graph = new Map();
  for (const file of rustFiles(SRC)) {
    const name = moduleOf(file);
    if (!graph.has(name)) graph.set(name, new Set());
    for (const dep of dependencies(codeOf(fs.readFileSync(file, 'utf8')))) if (dep !== name) graph.get(name).add(dep);
  }
  for (const [name, deps] of graph) graph.set(name, new Set([...deps].filter((d) => graph.has(d))));
  return graph;
}

/** The strongly connected components with more than one module (Tarjan). */
export function cycles(graph) {
  let counter = 0;
  const index = new Map();
  const low = new Map();
  const stack = [];
  const onStack = new Set();
  const out = [];
  const visit = (v) => {
    index.set(v, counter);
    low.set(v, counter++);
    stack.push(v);
    onStack.add(v);
    for (const w of graph.get(v) ?? []) {
      if (!index.has(w)) {
        visit(w);
        low.set(v, Math.min(low.get(v), low.get(w)));
      } else if (onStack.has(w)) low.set(v, Math.min(low.get(v), index.get(w)));
    }
    if (low.get(v) === index.get(v)) {
      const component = [];
      let w;
      do {
        w = stack.pop();
        onStack.delete(w);
        component.push(w);
      } while (w !== v);
      if (component.length > 1) out.push(component.sort());
    }
  };
  for (const v of graph.keys()) if (!index.has(v)) visit(v);
  return out;
}

test('the cycle finder finds a cycle and passes a chain (so the next test can fail)', () => {
  const chain = new Map([['a', new Set(['b'])], ['b', new Set(['c'])], ['c', new Set()]]);
  assert.deepEqual(cycles(chain), []);
  const loop = new Map([['a', new Set(['b'])], ['b', new Set(['c'])], ['c', new Set(['a'])], ['d', new Set(['a'])]]);
  assert.deepEqual(cycles(loop), [['a', 'b', 'c']]);
  assert.deepEqual([...dependencies('use crate::{error::Error, mesh::Mesh};\nlet x = crate::pcg::pcg();')].sort(), ['error', 'mesh', 'pcg']);
});

test('the solver has no import cycle between its modules', () => {
  const graph = moduleGraph();
  assert.ok(graph.size > 30, `only ${graph.size} modules found under ${SRC}`);
  const found = cycles(graph);
  const described = found.map((c) => c.map((m) => `${m} -> {${[...graph.get(m)].filter((d) => c.includes(d)).join(', ')}}`).join('; '));
  assert.deepEqual(described, [], 'import cycles');
});

test('the layers read bottom-up: pcg knows nothing of the GPU or the context, the stages nothing of the boundary', () => {
  const graph = moduleGraph();
  const below = (module, forbidden) => {
    const reached = new Set();
    const walk = (m) => {
      for (const d of graph.get(m) ?? []) if (!reached.has(d)) reached.add(d), walk(d);
    };
    walk(module);
    return forbidden.filter((f) => reached.has(f));
  };
  assert.deepEqual(below('pcg', ['gpu', 'solve_context', 'job', 'transfer']), []);
  assert.deepEqual(below('solve_context', ['job', 'transfer', 'pipeline', 'api']), []);
  for (const stage of ['scale_field', 'correspondence', 'shape_transfer', 'fitting', 'texture']) {
    assert.deepEqual(below(stage, ['transfer', 'pipeline', 'api', 'job']), [], stage);
  }
  assert.deepEqual(below('transfer', ['pipeline', 'api']), []);
});

test('no solver state lives in a thread-local', () => {
  const offenders = rustFiles(SRC).filter((file) => /thread_local!\s*\{/.test(codeOf(fs.readFileSync(file, 'utf8'))));
  assert.deepEqual(offenders.map((f) => path.relative(ROOT, f)), []);
});
