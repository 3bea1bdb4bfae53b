import { describe, expect, it } from 'vitest';
import { reportSections } from './report';

describe('reportSections', () => {
  it("lays out the report's figures, skipping what is missing", () => {
    const sections = reportSections({
      timings_ms: { scale: 130.4, correspondence: 3135, total: 3390 },
      loops: [{ name: 'waist', source_length: 8.2279, target_length: 2.4731, ratio: 0.30058 }],
      scale: { min: 0.235, max: 0.331, mean: 0.302 },
      correspondence: { distance_mean: 0.00645, flipped_triangles: 0.245 },
      metrics: [
        {
          garment: 'shirt',
          penetration_rate: 0,
          hem_planarity: [3.53, 1.54],
          pushed_out: 59,
          texture_before: { texture_anisotropy: 2.4627 },
          texture_after: { texture_anisotropy: 1.3269 },
        },
      ],
    });
    const byTitle = Object.fromEntries(sections.map((s) => [s.title, Object.fromEntries(s.rows)]));
    expect(byTitle.Timings).toEqual({ scale: '130 ms', correspondence: '3,135 ms', total: '3,390 ms' });
    expect(byTitle['Loops (target / source)']?.waist).toBe('0.3006 (2.473 / 8.228)');
    expect(byTitle['Garment: shirt']?.['penetration rate']).toBe('0');
    expect(byTitle['Garment: shirt']?.['hem planarity (per opening)']).toBe('3.53, 1.54');
    expect(byTitle['Garment: shirt']?.['anisotropy, old UVs → new']).toBe('2.463 → 1.327');
    expect(reportSections({})).toEqual([]);
  });
});
