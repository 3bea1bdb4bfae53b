import { describe, expect, it } from 'vitest';
import { emptyJob } from '../job/job';
import type { PatternFigures } from '../solver/protocol';
import { UNIT_PRESETS, jobUnits, patternName, patternSummary, readPatternSettings } from './pattern-view';

describe('readPatternSettings', () => {
  const fields = { units: '0.01', allowanceCm: '1.5', cutDepth: '2' };

  it('reads metres per unit, the allowance in cm as metres, and the cut depth', () => {
    expect(readPatternSettings(fields)).toEqual({ settings: { metresPerUnit: 0.01, seamAllowanceM: 0.015, cutDepth: 2 } });
    expect(readPatternSettings({ ...fields, units: ' 1 ', allowanceCm: '0' })).toEqual({ settings: { metresPerUnit: 1, seamAllowanceM: 0, cutDepth: 2 } });
  });

  it('asks for the units when none are given, and names a bad value in words', () => {
    expect(readPatternSettings({ ...fields, units: '' })).toEqual({ problem: expect.stringMatching(/^How many metres is one model unit\? .*cm, m or inch/) });
    expect(readPatternSettings({ ...fields, units: 'abc' })).toEqual({ problem: expect.stringMatching(/^Units: 'abc' is not a number/) });
    expect(readPatternSettings({ ...fields, units: '0' })).toEqual({ problem: expect.stringMatching(/^Units: 0 metres per model unit is not a size; give a number > 0/) });
    expect(readPatternSettings({ ...fields, units: '-2' })).toEqual({ problem: expect.stringMatching(/^Units: -2 /) });
    expect(readPatternSettings({ ...fields, allowanceCm: '-1' })).toEqual({ problem: expect.stringMatching(/^Seam allowance: '-1' is not a width from 0 to 10 cm/) });
    expect(readPatternSettings({ ...fields, allowanceCm: '' })).toEqual({ problem: expect.stringMatching(/^Seam allowance/) });
    expect(readPatternSettings({ ...fields, cutDepth: '4' })).toEqual({ problem: expect.stringMatching(/^Cut depth: '4' is not a whole number from 0 to 3/) });
  });

  it('offers centimetres, metres and inches', () => {
    expect(UNIT_PRESETS.map((preset) => [preset.label, preset.metres])).toEqual([['cm', 0.01], ['m', 1], ['inch', 0.0254]]);
  });
});

describe('jobUnits', () => {
  const job = emptyJob({ uri: 'body.obj' }, [{ uri: 'shirt.obj' }], { uri: 'cow.obj' });
  it("is the job's options.units when it is a size, else null (the view asks)", () => {
    expect(jobUnits(job)).toBeNull();
    expect(jobUnits({ ...job, options: { units: 0.01 } })).toBe(0.01);
    expect(jobUnits({ ...job, options: { units: 0 } })).toBeNull();
    expect(jobUnits({ ...job, options: { units: '1' } })).toBeNull();
  });
});

describe('patternName', () => {
  it("is the garments' file names without folder and extension", () => {
    expect(patternName(emptyJob({ uri: 'b.obj' }, [{ uri: 'assets/human/shirt.obj' }], { uri: 'cow.obj' }))).toBe('shirt');
    expect(patternName(emptyJob({ uri: 'b.obj' }, [{ uri: 'shirt.obj' }, { uri: 'x/pants.glb?v=2' }], { uri: 'cow.obj' }))).toBe('shirt-pants');
  });
});

describe('patternSummary', () => {
  it('says the panels, seams, sheet size and the range of the distortion per panel', () => {
    const panel = (area: number, edge: number) => ({ name: 'A', triangles: 10, area_log_mean: area, edge_error_p95: edge, flipped: 0, width_m: 0.3, height_m: 0.4 });
    const figures: PatternFigures = {
      garment: 'shirt',
      sheet_m: [3.28, 3.771],
      panels: [panel(0.034, 0.08), panel(0.161, 0.26)],
      seams: [{ label: 'A', panels: ['panel 1', 'panel 2'], lengths_m: [0.5, 0.52], ease: 0.04 }],
      openings: [],
    };
    expect(patternSummary(figures)).toBe('2 panels, 1 seam, sheet 328.0 x 377.1 cm; per panel: area |log| 0.034-0.161, edge error p95 0.080-0.260');
  });
});
