import { describe, expect, it } from 'vitest';
import { emptyJob } from './job/job';
import { decodeJobHash, decodeShareHash, encodeJob, sha256Hex, shareUrl } from './share';

describe('share links', () => {
  it('carry the whole job, compressed, and give it back the same', () => {
    const job = emptyJob({ uri: 'assets/human/makehuman_base.obj' }, [{ uri: 'assets/garments/shirt.obj', texture: 'checker' }], {
      uri: 'assets/quadrupeds/spot/spot.obj',
    });
    for (let k = 0; k < 30; k++) job.markers.push({ source: [k * 0.123, 8.49, 0.69], target: [0, 0.709 * k, -0.479] });
    job.loops.push({ name: 'waist', source: [[1, 2, 3], [4, 5, 6]], target: [[7, 8, 9], [1, 1, 1]], measure: 'tape' });
    const url = shareUrl('http://host/app/?preset=cow#old', job);
    expect(url).toMatch(/^http:\/\/host\/app\/#job=[\w-]+$/);
    expect(decodeJobHash(new URL(url).hash)).toEqual(job);
    expect(encodeJob(job).length).toBeLessThan(JSON.stringify(job).length);
  });

  it('name dropped files by name and SHA-256, names with commas and colons included', async () => {
    const job = emptyJob({ uri: 'my body, v2.obj' }, [{ uri: 'shirt:a.obj' }], { uri: 'cow.obj' });
    const digest = await sha256Hex(new TextEncoder().encode('abc'));
    expect(digest).toBe('ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad'); // FIPS 180-2 example
    const files = { 'my body, v2.obj': digest, 'shirt:a.obj': '0'.repeat(64) };
    const url = shareUrl('http://host/app/', job, files);
    expect(decodeShareHash(new URL(url).hash)).toEqual({ job, files });
    expect(decodeJobHash(new URL(url).hash)).toEqual(job);
    expect(() => decodeShareHash(`${new URL(url).hash.split('&')[0]}&sha256=cow.obj:123`)).toThrow(/file list is damaged at "cow.obj:123"/);
  });

  it('say when there is no job, and when the link was cut short', () => {
    expect(decodeJobHash('')).toBeNull();
    expect(decodeJobHash('#section-2')).toBeNull();
    expect(() => decodeJobHash('#job=AAAA')).toThrow(/damaged/);
  });
});
