import { deflateRawSync } from 'node:zlib';
import { describe, expect, it } from 'vitest';
import { ZipError, readZip, relativeNames } from './zip';

/** A zip of `files` (stored or deflated), written the way zip tools lay it out (CRCs left 0: not read). */
function zipOf(files: { path: string; text: string; deflate?: boolean }[]): Uint8Array {
  const encoder = new TextEncoder();
  const locals: Uint8Array[] = [];
  const directory: Uint8Array[] = [];
  let offset = 0;
  for (const file of files) {
    const name = encoder.encode(file.path);
    const raw = encoder.encode(file.text);
    const data = file.deflate ? new Uint8Array(deflateRawSync(raw)) : raw;
    const local = new Uint8Array(30 + name.length + data.length);
    const lv = new DataView(local.buffer);
    lv.setUint32(0, 0x04034b50, true);
    lv.setUint16(8, file.deflate ? 8 : 0, true);
    lv.setUint32(18, data.length, true);
    lv.setUint32(22, raw.length, true);
    lv.setUint16(26, name.length, true);
    local.set(name, 30);
    local.set(data, 30 + name.length);
    const entry = new Uint8Array(46 + name.length);
    const ev = new DataView(entry.buffer);
    ev.setUint32(0, 0x02014b50, true);
    ev.setUint16(10, file.deflate ? 8 : 0, true);
    ev.setUint32(20, data.length, true);
    ev.setUint32(24, raw.length, true);
    ev.setUint16(28, name.length, true);
    ev.setUint32(42, offset, true);
    entry.set(name, 46);
    locals.push(local);
    directory.push(entry);
    offset += local.length;
  }
  const size = directory.reduce((n, d) => n + d.length, 0);
  const end = new Uint8Array(22);
  const dv = new DataView(end.buffer);
  dv.setUint32(0, 0x06054b50, true);
  dv.setUint16(8, files.length, true);
  dv.setUint16(10, files.length, true);
  dv.setUint32(12, size, true);
  dv.setUint32(16, offset, true);
  const out = new Uint8Array(offset + size + 22);
  let at = 0;
  for (const part of [...locals, ...directory, end]) {
    out.set(part, at);
    at += part.length;
  }
  return out;
}

describe('readZip', () => {
  it('reads stored and deflated entries and leaves folders out', async () => {
    const bytes = zipOf([
      { path: 'model/', text: '' },
      { path: 'model/scene.gltf', text: '{"asset":{"version":"2.0"}}' },
      { path: 'model/textures/a.png', text: 'x'.repeat(5000), deflate: true },
    ]);
    const entries = await readZip(bytes, 'drop.zip');
    expect(entries.map((e) => e.path)).toEqual(['model/scene.gltf', 'model/textures/a.png']);
    expect(new TextDecoder().decode(entries[0]?.bytes)).toBe('{"asset":{"version":"2.0"}}');
    expect(entries[1]?.bytes.length).toBe(5000);
  });

  it('says what is wrong with a file that is not a zip, or a damaged one', async () => {
    await expect(readZip(new TextEncoder().encode('not a zip at all, just text'), 'notes.zip')).rejects.toThrow(/notes\.zip: not a zip archive/);
    const damaged = zipOf([{ path: 'a.obj', text: 'v 0 0 0', deflate: true }]);
    for (const at of [30 + 'a.obj'.length, 31 + 'a.obj'.length]) damaged[at] = (damaged[at] as number) ^ 0xff; // the deflate stream's first bytes
    await expect(readZip(damaged, 'bad.zip')).rejects.toThrow(ZipError);
  });
});

describe('relativeNames', () => {
  it("names files relative to the shallowest mesh's folder, so the mesh is bare and its side files keep their paths", () => {
    expect(relativeNames(['pack/model/scene.gltf', 'pack/model/scene.bin', 'pack/model/textures/a.png', 'pack/readme.txt'])).toEqual([
      'scene.gltf',
      'scene.bin',
      'textures/a.png',
      'readme.txt',
    ]);
    expect(relativeNames(['a/shirt.obj', 'a/b/other.obj', 'a/b/tex.png'])).toEqual(['shirt.obj', 'b/other.obj', 'b/tex.png']);
    expect(relativeNames(['x/tex.png'])).toEqual(['tex.png']);
  });
});
