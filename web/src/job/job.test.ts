import { describe, expect, it } from 'vitest';
import { JobFormatError, emptyJob, jobProblem, parseJob, rebaseJob, serialiseJob } from './job';

const minimal = {
  version: 1,
  source_body: { uri: 'assets/human/makehuman_base.obj' },
  garments: [{ uri: 'assets/garments/shirt.obj', texture: 'checker' }],
  target_body: { uri: 'assets/quadrupeds/spot/spot.obj' },
};

describe('parseJob', () => {
  it("reads a garment's seams and refuses a seam of fewer than 2 points or a bad point", () => {
    const withSeams = (seams: unknown) => JSON.stringify({ ...minimal, garments: [{ uri: 'shirt.obj', seams }] });
    expect(parseJob(withSeams([[[0, 0, 0], [1, 2, 3]]]), 'a.job.json').garments[0]?.seams).toEqual([[[0, 0, 0], [1, 2, 3]]]);
    expect(() => parseJob(withSeams([[[0, 0, 0]]]), 'a.job.json')).toThrow(/garments\[0\]\.seams\[0\] needs at least 2 points/);
    expect(() => parseJob(withSeams([[[0, 0, 0], [1, 'x', 3]]]), 'a.job.json')).toThrow(/garments\[0\]\.seams\[0\]\[1\] is not a point/);
    expect(() => parseJob(withSeams({}), 'a.job.json')).toThrow(/garments\[0\]\.seams is not a list/);
    const job = parseJob(withSeams([[[0, 0, 0], [1, 2, 3]]]), 'a.job.json');
    expect(JSON.parse(serialiseJob(job)).garments[0].seams).toEqual([[[0, 0, 0], [1, 2, 3]]]);
  });

  it('reads a job and fills the optional keys', () => {
    const job = parseJob(JSON.stringify(minimal), 'a.job.json');
    expect(job.markers).toEqual([]);
    expect(job.loops).toEqual([]);
    expect(job.options).toEqual({});
    expect(job.garments[0]).toEqual({ uri: 'assets/garments/shirt.obj', texture: 'checker' });
  });

  it('refuses unknown keys, naming them and the file', () => {
    expect(() => parseJob(JSON.stringify({ ...minimal, colour: 1 }), 'a.job.json')).toThrow(/a\.job\.json: unknown key "colour"/);
    expect(() => parseJob('{ nope', 'b.job.json')).toThrow(JobFormatError);
    expect(() => parseJob(JSON.stringify({ ...minimal, version: 2 }), 'c.json')).toThrow(/version 2/);
    const badPoint = { ...minimal, markers: [{ source: [0, 0], target: [0, 0, 0] }] };
    expect(() => parseJob(JSON.stringify(badPoint), 'd.json')).toThrow(/markers\[0\]\.source/);
  });

  it('round-trips through the file text, keys in SPEC order', () => {
    const text = JSON.stringify({
      ...minimal,
      markers: [{ source: [1, 2, 3], target: [4, 5, 6], name: 'nose' }],
      loops: [{ name: 'waist', source: [[0, 0, 0]], target: [[1, 1, 1]], measure: 'tape' }],
    });
    const job = parseJob(text, 'x');
    const again = parseJob(serialiseJob(job), 'x');
    expect(again).toEqual(job);
    expect(Object.keys(JSON.parse(serialiseJob(job)))).toEqual([
      'version', 'source_body', 'garments', 'target_body', 'markers', 'loops', 'texture_weights', 'options',
    ]);
  });
});

describe("a body's texture (issue 23)", () => {
  it('reads target_body.texture, rebases it with the job, and names a bad key of a body', () => {
    const job = parseJob(JSON.stringify({ ...minimal, target_body: { uri: '../assets/quadrupeds/spot/spot.obj', texture: '../assets/quadrupeds/spot/spot.png' } }), 'p');
    expect(job.target_body).toEqual({ uri: '../assets/quadrupeds/spot/spot.obj', texture: '../assets/quadrupeds/spot/spot.png' });
    expect(job.source_body).toEqual({ uri: 'assets/human/makehuman_base.obj' });
    expect(parseJob(serialiseJob(job), 'p')).toEqual(job);
    const rebased = rebaseJob(job, 'http://host/app/presets/p.job.json', 'http://host/app/', ['checker']);
    expect(rebased.target_body).toEqual({ uri: 'assets/quadrupeds/spot/spot.obj', texture: 'assets/quadrupeds/spot/spot.png' });
    expect(() => parseJob(JSON.stringify({ ...minimal, target_body: { uri: 'a.obj', textur: 'a.png' } }), 'q.job.json')).toThrow(/q\.job\.json: unknown key "target_body\.textur"/);
    expect(() => parseJob(JSON.stringify({ ...minimal, source_body: { uri: 'a.obj', texture: 3 } }), 'r')).toThrow(/source_body\.texture/);
  });
});

describe('rebaseJob', () => {
  it("makes a preset job's URIs relative to the app, leaving URLs and built-in textures", () => {
    const job = parseJob(
      JSON.stringify({
        ...minimal,
        source_body: { uri: '../assets/human/makehuman_base.obj' },
        garments: [{ uri: '../assets/garments/shirt.obj', texture: 'checker' }],
        target_body: { uri: 'https://example.org/cow.glb' },
      }),
      'p',
    );
    const rebased = rebaseJob(job, 'http://host/app/presets/p.job.json', 'http://host/app/', ['checker']);
    expect(rebased.source_body.uri).toBe('assets/human/makehuman_base.obj');
    expect(rebased.garments[0]).toEqual({ uri: 'assets/garments/shirt.obj', texture: 'checker' });
    expect(rebased.target_body.uri).toBe('https://example.org/cow.glb');
  });
});

describe('jobProblem', () => {
  it('names a loop that is not drawn on both sides', () => {
    const job = emptyJob({ uri: 'a.obj' }, [{ uri: 'b.obj' }], { uri: 'c.obj' });
    for (let k = 0; k < 3; k++) job.markers.push({ source: [k, 0, 0], target: [0, k, 0] });
    expect(jobProblem(job)).toBeNull();
    job.loops.push({ name: 'waist', source: [[0, 0, 0], [1, 0, 0], [0, 1, 0]], target: [] });
    expect(jobProblem(job)).toMatch(/loop "waist" has 0 point\(s\) on the target/);
  });

  it('asks for 3 marker pairs before a transfer, in the words of the app', () => {
    const job = emptyJob({ uri: 'a.obj' }, [{ uri: 'b.obj' }], { uri: 'c.obj' });
    expect(jobProblem(job)).toMatch(/^place at least 3 marker pairs .*; the job has 0$/);
    job.markers.push({ source: [0, 0, 0], target: [0, 0, 0] }, { source: [1, 0, 0], target: [1, 0, 0] });
    expect(jobProblem(job)).toMatch(/the job has 2$/);
  });
});
