// Types for privacy-table.mjs, which e2e/privacy.spec.ts and tests/web/sessionTables.test.ts import.
export function privacyTable(result: unknown): string;
