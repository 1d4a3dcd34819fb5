// Types for fuzzing-table.mjs, which tests/web/fuzzTable.test.ts imports.
export function fuzzingTable(result: unknown, regressions: unknown): string;
