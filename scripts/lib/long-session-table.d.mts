// Types for long-session-table.mjs, which e2e/long-session.spec.ts and tests/web/sessionTables.test.ts import.
export function longSessionTable(all: unknown): string;
