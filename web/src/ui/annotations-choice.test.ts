import { describe, expect, it } from 'vitest';
import type { Command } from '../job/commands';
import { emptyJob } from '../job/job';
import { annotationsQuestion } from './annotations-choice';

describe('annotationsQuestion', () => {
  const job = emptyJob({ uri: 'assets/human/body.obj' }, [{ uri: 'shirt.obj' }], { uri: 'assets/quadrupeds/fox/Fox.glb' });
  const newTarget: Command = { type: 'mesh.set', slot: 'target_body', from: { uri: 'assets/quadrupeds/fox/Fox.glb' }, to: { uri: 'lion.obj' } };

  it('asks after a new body when markers or loops were placed, naming both bodies and the counts', () => {
    const placed = { ...job, markers: [{ source: [0, 0, 0], target: [0, 0, 0] }, { source: [1, 0, 0], target: [1, 0, 0] }], loops: [{ name: 'waist', source: [], target: [] }] } as typeof job;
    expect(annotationsQuestion(placed, [newTarget])).toBe(
      'The target body is now lion.obj (was Fox). The 2 markers and 1 loop were placed on the old body and may not sit on the new one: keep them, clear them and place new ones, or have new ones suggested?',
    );
    const one = { ...job, markers: placed.markers.slice(0, 1) };
    expect(annotationsQuestion(one, [newTarget])).toMatch(/The 1 marker was placed/);
  });

  it('asks nothing when nothing was placed or no body changed', () => {
    expect(annotationsQuestion(job, [newTarget])).toBeNull();
    const placed = { ...job, markers: [{ source: [0, 0, 0], target: [0, 0, 0] }] } as typeof job;
    expect(annotationsQuestion(placed, [{ type: 'garments.set', from: job.garments, to: [{ uri: 'pants.obj' }] }])).toBeNull();
  });
});
