// The committed fuzzing table is the one its results file gives (scripts/fuzz-importers.mjs --table-only), and the
// results file counts every regression input the fuzz tests replay: a table edited by hand, a regression added
// without re-running the script, or a results file from other tests fails here.
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { describe, expect, it } from 'vitest';
import { fuzzingTable } from '../../scripts/lib/fuzzing-table.mjs';

const ROOT = path.resolve(__dirname, '../..');
const read = (file: string) => readFileSync(path.join(ROOT, file), 'utf8');
const RESULT = JSON.parse(read('export/results/fuzzing.json'));
const REGRESSIONS = JSON.parse(read('tests/fixtures/fuzz_regressions.json'));

describe('docs/results/fuzzing.md', () => {
  it('is generated from export/results/fuzzing.json', () => {
    expect(read('docs/results/fuzzing.md')).toBe(fuzzingTable(RESULT, REGRESSIONS));
  });

  it('counts each regression input once, as fixed and as replayed, and nothing failing', () => {
    const rows: { side: string; importer: string; failures_found_and_fixed: number; regressions_replayed: number }[] = RESULT.rows;
    for (const [side, found] of [['browser', REGRESSIONS.web], ['python', REGRESSIONS.python]] as const) {
      for (const importer of new Set((found as { importer: string }[]).map((r) => r.importer))) {
        const row = rows.find((r) => r.side === side && r.importer === importer)!;
        const expected = (found as { importer: string }[]).filter((r) => r.importer === importer).length;
        expect(row.failures_found_and_fixed).toBe(expected);
        expect(row.regressions_replayed).toBe(expected);
      }
    }
    expect(RESULT.totals.failing_now).toBe(0);
  });
});
