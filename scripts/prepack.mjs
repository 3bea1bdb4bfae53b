// `npm pack` / `npm publish` run this first (package.json "prepack"): the package carries the built
// wasm (solver-wasm/pkg-node for the command line, solver-wasm/pkg for the web), so it refuses to
// pack without them, and lets npm see them. wasm-pack writes a `.gitignore` of `*` into each build
// folder, which npm obeys even for a folder that "files" names; an `.npmignore` beside it takes its
// place (the builds are git-ignored, so this touches nothing in the repository).
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const builds = ['pkg-node', 'pkg'];
const missing = builds.filter((b) => !fs.existsSync(path.join(root, 'solver-wasm', b, 'garment_solver_bg.wasm')));
if (missing.length) {
  console.error(`prepack: solver-wasm/${missing.join(' and solver-wasm/')} not built: run \`node scripts/setup.mjs --all\` first`);
  process.exit(1);
}
for (const build of builds) {
  fs.writeFileSync(path.join(root, 'solver-wasm', build, '.npmignore'), '# written by scripts/prepack.mjs: pack the build, not its stamp\n.setup-stamp\n.gitignore\n');
}
