// The committed privacy and long-session tables are the ones their results files give (scripts/lib/privacy-table.mjs,
// scripts/lib/long-session-table.mjs), and the results say what the e2e tests assert: nothing off-origin, no
// Content Security Policy violation, memory within its allowed growth.
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { describe, expect, it } from 'vitest';
import { contentSecurityPolicy } from '../../scripts/lib/csp.mjs';
import { longSessionTable } from '../../scripts/lib/long-session-table.mjs';
import { privacyTable } from '../../scripts/lib/privacy-table.mjs';

const ROOT = path.resolve(__dirname, '../..');
const read = (file: string) => readFileSync(path.join(ROOT, file), 'utf8');

describe('docs/results/privacy.md', () => {
  const result = JSON.parse(read('export/results/privacy.json'));
  it('is generated from export/results/privacy.json', () => {
    expect(read('docs/results/privacy.md')).toBe(privacyTable(result));
  });
  it('records a session under the current policy with nothing off-origin and no violation', () => {
    expect(result.policy).toBe(contentSecurityPolicy());
    expect(result.totals).toMatchObject({ off_origin: 0, csp_violations: 0 });
    const counted = result.phases.reduce((n: number, p: { by_origin: Record<string, Record<string, number>> }) =>
      n + Object.values(p.by_origin).flatMap((t) => Object.values(t)).reduce((a, b) => a + b, 0), 0);
    expect(counted).toBe(result.totals.requests);
  });
});

describe('docs/results/long_session.md', () => {
  const result = JSON.parse(read('export/results/long_session.json'));
  it('is generated from export/results/long_session.json', () => {
    expect(read('docs/results/long_session.md')).toBe(longSessionTable(result));
  });
  it('holds the CI run on the fixture bundle, every memory figure within its allowed growth', () => {
    const fixtures = result.runs.fixtures;
    expect(fixtures.generations).toBe(200);
    expect(fixtures.memory.length).toBeGreaterThanOrEqual(4);
    for (const run of Object.values(result.runs) as { memory: { what: string; growth: number; asserted: boolean }[]; allowed_growth: number }[]) {
      for (const m of run.memory.filter((r) => r.asserted)) expect(m.growth, m.what).toBeLessThanOrEqual(run.allowed_growth);
    }
  });
});
