import { describe, expect, it } from 'vitest';
import { emptyJob } from './job/job';
import { decodeJobHash, encodeJob, shareUrl } from './share';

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

  it('say when there is no job, and when the link was cut short', () => {
    expect(decodeJobHash('')).toBeNull();
    expect(decodeJobHash('#section-2')).toBeNull();
    expect(() => decodeJobHash('#job=AAAA')).toThrow(/damaged/);
  });
});
