import { existsSync, readFileSync, readdirSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { describe, expect, it } from 'vitest';
import {
  BUILTIN_TEXTURES,
  DEFAULT_PRESET_ID,
  PRESETS,
  presetById,
  resolveUri,
  sameSideContent,
  sideContent,
  textureChoice,
} from './presets';

const publicDir = fileURLToPath(new URL('../../public/', import.meta.url));

describe('presets', () => {
  it('name files that public/ holds, by relative URI', () => {
    const refs = PRESETS.flatMap((preset) => [preset.source.body, ...preset.source.garments, preset.target.body]);
    for (const ref of refs) {
      expect(ref.uri).not.toMatch(/^\//); // relative: the build is served from any path
      expect(existsSync(publicDir + ref.uri), ref.uri).toBe(true);
      if (ref.texture && !(BUILTIN_TEXTURES as readonly string[]).includes(ref.texture)) expect(existsSync(publicDir + ref.texture), ref.texture).toBe(true);
    }
  });

  it('default to the human with the shirt, and the cow with its texture', () => {
    const preset = presetById(undefined);
    expect(preset.id).toBe(DEFAULT_PRESET_ID);
    expect(preset.source.body.uri).toBe('assets/human/makehuman_base.obj');
    expect(preset.source.garments.map((ref) => ref.texture)).toEqual(['checker']);
    expect(preset.target.body).toEqual({
      uri: 'assets/quadrupeds/spot/spot.obj',
      texture: 'assets/quadrupeds/spot/spot.png',
    });
    expect(presetById('no-such-preset').id).toBe(DEFAULT_PRESET_ID);
    expect(presetById('fox').target.body.uri).toMatch(/Fox\.glb$/);
  });

  it('are every job in public/presets/, each with the meshes its job file names', () => {
    const files = readdirSync(`${publicDir}presets`).filter((name) => name.endsWith('.job.json'));
    expect(PRESETS.map((preset) => preset.job?.replace('presets/', '')).sort()).toEqual(files.sort());
    for (const preset of PRESETS) {
      const job = JSON.parse(readFileSync(publicDir + (preset.job as string), 'utf8'));
      const rebased = (uri: string) => uri.replace(/^\.\.\//, '');
      expect(preset.source.body.uri).toBe(rebased(job.source_body.uri));
      expect(preset.target.body.uri).toBe(rebased(job.target_body.uri));
      expect(preset.source.garments.map((g) => [g.uri, g.texture])).toEqual(job.garments.map((g: { uri: string; texture: string }) => [rebased(g.uri), g.texture]));
      expect(job.markers.length, preset.id).toBeGreaterThanOrEqual(3);
      expect(new Set(PRESETS.map((p) => p.id)).size).toBe(PRESETS.length);
    }
  });

  it('resolve against the page, wherever the build is served', () => {
    expect(resolveUri('assets/a.obj', 'https://example.org/project/app/index.html')).toBe(
      'https://example.org/project/app/assets/a.obj',
    );
    expect(resolveUri('assets/a.obj', 'http://localhost:5173/')).toBe('http://localhost:5173/assets/a.obj');
    expect(resolveUri('https://cdn.example.org/b.glb', 'http://localhost/')).toBe('https://cdn.example.org/b.glb');
  });
});

describe('textureChoice', () => {
  const withUvs = { hasEmbeddedTexture: false, hasUvs: true };

  it("prefers the file's own texture", () => {
    expect(textureChoice({ uri: 'a.glb', texture: 'b.png' }, { hasEmbeddedTexture: true, hasUvs: true })).toEqual({
      kind: 'embedded',
    });
  });

  it("falls back to the preset's file or built-in texture", () => {
    expect(textureChoice({ uri: 'spot.obj', texture: 'spot.png' }, withUvs)).toEqual({ kind: 'file', uri: 'spot.png' });
    expect(textureChoice({ uri: 'shirt.obj', texture: 'checker' }, withUvs)).toEqual({ kind: 'builtin', name: 'checker' });
    expect(textureChoice({ uri: 'body.obj' }, withUvs)).toEqual({ kind: 'none' });
  });

  it('shows no texture on a mesh without UVs', () => {
    expect(textureChoice({ uri: 'shirt.obj', texture: 'checker' }, { hasEmbeddedTexture: false, hasUvs: false })).toEqual({
      kind: 'none',
    });
  });
});

describe('sideContent', () => {
  it('lists the body first, then the garments in order', () => {
    const source = sideContent(presetById('cow'), 'source');
    expect(source.assets.map(({ role, ref }) => `${role} ${ref.uri}`)).toEqual([
      'body assets/human/makehuman_base.obj',
      'garment assets/garments/shirt.obj',
    ]);
    expect(sideContent(presetById('cow'), 'target').assets).toHaveLength(1);
  });

  it('tells a side that a preset switch can keep from one it must reload', () => {
    const cow = presetById('cow');
    const fox = presetById('fox');
    expect(sameSideContent(sideContent(cow, 'source'), sideContent(fox, 'source'))).toBe(true);
    expect(sameSideContent(sideContent(cow, 'target'), sideContent(fox, 'target'))).toBe(false);
    const retextured = { ...cow, target: { ...cow.target, body: { ...cow.target.body, texture: 'other.png' } } };
    expect(sameSideContent(sideContent(cow, 'target'), sideContent(retextured, 'target'))).toBe(false);
  });
});
