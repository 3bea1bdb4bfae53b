#!/usr/bin/env node
// scripts/blender-addon.mjs: the Blender add-on (blender/garment_transfer/) as a zip that Blender
// installs (Edit > Preferences > Add-ons > Install...): the package folder at the zip's root.
//
//   node scripts/blender-addon.mjs [--out dist/garment_transfer_blender.zip]   (npm run blender-addon)
//
// fflate (a devDependency) writes the zip; the file times are fixed so that the same sources give
// the same bytes.

import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { zipSync } from 'fflate';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const PACKAGE = 'garment_transfer';
const SOURCE = path.join(ROOT, 'blender', PACKAGE);

const args = process.argv.slice(2);
let out = path.join(ROOT, 'dist', 'garment_transfer_blender.zip');
for (let i = 0; i < args.length; i++) {
  if (args[i] === '--out' && args[i + 1]) out = path.resolve(args[++i]);
  else {
    console.error('usage: node scripts/blender-addon.mjs [--out FILE.zip]');
    process.exit(2);
  }
}

if (!fs.existsSync(path.join(SOURCE, '__init__.py'))) {
  console.error(`blender-addon: ${path.relative(ROOT, SOURCE)}/__init__.py not found`);
  process.exit(1);
}
const mtime = new Date('2026-01-01T00:00:00Z');
const files = {};
for (const name of fs.readdirSync(SOURCE).sort()) {
  if (!name.endsWith('.py')) continue;
  files[`${PACKAGE}/${name}`] = [new Uint8Array(fs.readFileSync(path.join(SOURCE, name))), { mtime }];
}
files[`${PACKAGE}/README.md`] = [new Uint8Array(fs.readFileSync(path.join(ROOT, 'blender', 'README.md'))), { mtime }];
fs.mkdirSync(path.dirname(out), { recursive: true });
const tmp = `${out}.tmp-${process.pid}`;
fs.writeFileSync(tmp, zipSync(files, { level: 9 }));
fs.renameSync(tmp, out);
console.log(`blender-addon: wrote ${path.relative(process.cwd(), out) || out} (${Object.keys(files).length} files)`);
