// Live marker previews (issue 18) with a fake worker: one preview in flight, the latest position
// next; a target drag over a result only; the drag's end waits for the one in flight; a cancelled
// drag puts the result back; a refused preview says why once and the drag goes on without them.
import { describe, expect, it } from 'vitest';
import { type Job, type Vec3, emptyJob } from '../job/job';
import { MeshInputError } from '../solver/errors';
import type { MarkerPreview } from '../solver/result-edits';
import { NoTextureEditor } from '../solver/result-edits';
import { type MarkerPreviewHost, MarkerPreviews } from './marker-previews';

const JOB: Job = { ...emptyJob({ uri: 'human.obj' }, [{ uri: 'shirt.obj' }], { uri: 'cow.obj' }), markers: [{ name: 'nose', source: [0, 1, 0], target: [0, 0, 1] }, { name: 'tail', source: [0, 0, -1], target: [0, 0, -1] }] };

/** A host whose worker answers each preview when `answer()` is called (or fails with `failWith`). */
function fakeHost(available = true) {
  const asked: Vec3[] = [];
  const replies: { resolve(p: MarkerPreview): void; reject(e: Error): void }[] = [];
  const events: string[] = [];
  const host: MarkerPreviewHost = {
    job: () => JOB,
    available: () => available,
    preview: (job) => {
      asked.push(job.markers[0]?.target as Vec3);
      return new Promise((resolve, reject) => replies.push({ resolve, reject }));
    },
    show: (garments) => {
      events.push(`show ${garments[0]?.positions[0]}`);
      return true;
    },
    restore: () => events.push('restore'),
    hint: (message) => events.push(`hint ${message}`),
    shown: (_, count) => events.push(`shown ${count}`),
  };
  const answer = (x: number) => replies.shift()?.resolve({ garments: [{ positions: new Float32Array([x, 0, 0]), normals: new Float32Array([0, 1, 0]) }], report: {}, ms: 5 });
  const failWith = (error: Error) => replies.shift()?.reject(error);
  return { host, asked, events, answer, failWith, replies };
}

const flush = () => new Promise((resolve) => setTimeout(resolve, 0));

describe('marker previews', () => {
  it('keeps one preview in flight and sends the latest position next, dropping those in between', async () => {
    const fake = fakeHost();
    const previews = new MarkerPreviews(fake.host);
    previews.moved(0, 'target', [1, 0, 0]);
    previews.moved(0, 'target', [2, 0, 0]);
    previews.moved(0, 'target', [3, 0, 0]);
    expect(fake.asked).toEqual([[1, 0, 0]]);
    fake.answer(1);
    await flush();
    expect(fake.asked).toEqual([[1, 0, 0], [3, 0, 0]]);
    fake.answer(3);
    await flush();
    expect(fake.events).toEqual(['show 1', 'shown 1', 'show 3', 'shown 2']);
    expect(previews.count).toBe(2);
    // the other marker keeps its target in what is asked
    expect(JOB.markers[0]?.target).toEqual([0, 0, 1]);
  });

  it('previews target drags over a result only, and a drag end says whether one was going on', async () => {
    const none = fakeHost(false);
    const without = new MarkerPreviews(none.host);
    without.moved(0, 'target', [1, 0, 0]);
    expect(none.asked).toEqual([]);
    expect(without.ended()).toBe(false);

    const fake = fakeHost();
    const previews = new MarkerPreviews(fake.host);
    previews.moved(0, 'source', [1, 0, 0]);
    expect(fake.asked).toEqual([]);
    expect(previews.ended()).toBe(false);
    previews.moved(0, 'target', [1, 0, 0]);
    expect(previews.ended()).toBe(true);
    let settled = false;
    void previews.settled().then(() => (settled = true));
    await flush();
    expect(settled).toBe(false); // the final transfer waits for the preview in flight
    fake.answer(1);
    await flush();
    expect(settled).toBe(true);
    expect(fake.events).toEqual([]); // the drag had ended: its preview is not drawn over the final run
    expect(previews.ended()).toBe(false);
  });

  it('puts the result back when the drag is cancelled', async () => {
    const fake = fakeHost();
    const previews = new MarkerPreviews(fake.host);
    previews.moved(0, 'target', [1, 0, 0]);
    fake.answer(1);
    await flush();
    previews.moved(0, 'target', [2, 0, 0]);
    const done = previews.cancelled();
    fake.answer(2);
    await done;
    expect(fake.events).toEqual(['show 1', 'shown 1', 'restore']);
  });

  it('says once why a preview was refused, then lets the drag go on without previews', async () => {
    const fake = fakeHost();
    const previews = new MarkerPreviews(fake.host);
    previews.moved(0, 'target', [1, 0, 0]);
    fake.failWith(new MeshInputError("a preview follows the last transfer's job with only markers' targets moved: this one changed more"));
    await flush();
    previews.moved(0, 'target', [2, 0, 0]);
    await flush();
    expect(fake.asked).toEqual([[1, 0, 0]]);
    expect(fake.events).toEqual(["hint No live preview for this drag: a preview follows the last transfer's job with only markers' targets moved: this one changed more. The result updates when the drag ends."]);
    expect(previews.ended()).toBe(true);
    // the next drag tries again; a worker that is gone is said so
    previews.moved(0, 'target', [3, 0, 0]);
    fake.failWith(new NoTextureEditor('no finished transfer to preview from'));
    await flush();
    expect(fake.events.at(-1)).toBe('hint No live preview for this drag: the last transfer is gone (it was cancelled). The result updates when the drag ends.');
  });
});
