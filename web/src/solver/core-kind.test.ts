import { describe, expect, it } from 'vitest';
import { coreKind } from './errors';

describe('coreKind', () => {
  it("keeps the core's bad input as input and reads every other kind of the core as internal", () => {
    const thrown = (kind: unknown) => Object.assign(new Error('x'), { kind });
    expect(coreKind(thrown('input'))).toBe('input');
    for (const kind of ['not_converged', 'non_finite', 'internal']) expect(coreKind(thrown(kind))).toBe('internal');
  });
  it('gives nothing for an error the core did not name, so the call site decides', () => {
    expect(coreKind(new Error('plain'))).toBeUndefined();
    expect(coreKind('a string')).toBeUndefined();
    expect(coreKind(null)).toBeUndefined();
  });
});
