import { defineConfig } from 'vitest/config';

export default defineConfig({
  test: {
    include: ['tests/web/**/*.test.ts'],
    environment: 'node',
    testTimeout: 120_000,
    hookTimeout: 120_000,
    // One fork at a time: the machine is small and shared, and ORT's WASM heap is large.
    pool: 'forks',
    fileParallelism: false,
  },
});
