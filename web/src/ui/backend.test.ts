import { describe, expect, it } from 'vitest';
import { emptyJob } from '../job/job';
import { backendNote, backendOf, probeWebGpu, solverSection, withBackend } from './backend';
import { reportSections } from './report';

describe('the solver backend setting', () => {
  it("reads and writes the job's options.backend, auto being the default left out of the file", () => {
    const job = { ...emptyJob({ uri: 'body.obj' }, [], { uri: 'cow.obj' }), options: { texture: { mode: 'fixed' } } };
    expect(backendOf(job)).toBe('auto');
    const gpu = withBackend(job, 'gpu');
    expect(gpu.options).toEqual({ texture: { mode: 'fixed' }, backend: 'gpu' });
    expect(backendOf(gpu)).toBe('gpu');
    expect(job.options).toEqual({ texture: { mode: 'fixed' } }); // the job itself is not changed
    expect(withBackend(gpu, 'auto').options).toEqual({ texture: { mode: 'fixed' } });
    expect(backendOf({ ...job, options: { backend: 'tpu' } })).toBe('auto');
  });

  it('says the browser runs the CPU, naming the WebGPU adapter or why there is none', () => {
    expect(backendNote('cpu', null)).toBe('The CPU runs every solve.');
    const gpu = backendNote('gpu', { adapter: 'SwiftShader Device (Subzero) Google' });
    expect(gpu).toMatch(/^GPU unavailable in the browser: .*synchronously in wasm/);
    expect(gpu).toMatch(/WebGPU adapter here: SwiftShader Device \(Subzero\) Google/);
    expect(gpu).toMatch(/The CPU runs instead/);
    expect(backendNote('auto', { adapter: null, reason: 'this browser has no WebGPU' })).toMatch(/^The CPU runs here: .*\(this browser has no WebGPU\)/);
  });

  it('probes WebGPU without ever throwing', async () => {
    expect(await probeWebGpu(undefined)).toEqual({ adapter: null, reason: 'this browser has no WebGPU' });
    expect(await probeWebGpu({ requestAdapter: async () => null })).toEqual({ adapter: null, reason: 'WebGPU found no adapter' });
    expect(await probeWebGpu({ requestAdapter: async () => ({ info: { vendor: 'google', architecture: 'swiftshader', description: '' } }) })).toEqual({ adapter: 'google swiftshader' });
    expect(await probeWebGpu({ requestAdapter: async () => { throw new Error('device lost'); } })).toEqual({ adapter: null, reason: 'WebGPU failed: device lost' });
  });

  it("puts the report's solver fields in a section of their own", () => {
    const report = {
      solver: {
        backend: 'cpu-pcg',
        requested: 'gpu',
        why: 'the job asks for the GPU, but this build has no GPU path (...); the CPU ran',
        adapter: null,
        solves: [],
      },
    };
    expect(solverSection(report)).toEqual({
      title: 'Solver',
      rows: [
        ['backend', 'cpu-pcg'],
        ['asked for', 'gpu'],
        ['why', 'the job asks for the GPU, but this build has no GPU path (...); the CPU ran'],
      ],
    });
    expect(reportSections(report).map((s) => s.title)).toEqual(['Solver']);
    expect(solverSection({})).toBeNull();
    expect(solverSection({ solver: { backend: 'gpu-pcg', solves: [{}, {}] } })?.rows).toEqual([['backend', 'gpu-pcg'], ['routed solves', '2']]);
  });
});
