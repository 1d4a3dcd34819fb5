import { defineConfig } from '@playwright/test';

// E2E_PORT / E2E_OUT_DIR let two Playwright runs share a machine (each builds and serves its own copy).
const PORT = Number(process.env.E2E_PORT ?? 4173);
// Side by side with `npm start` (dist/, port 5173): Vite 8 refuses a second preview of the same root, config
// and mode ("Found another Vite preview process"), and a rebuild of dist/ would swap the files under the
// running app. So the tests build and serve their own mode, into their own folder.
const OUT_DIR = process.env.E2E_OUT_DIR ?? 'dist-e2e';

export default defineConfig({
  testDir: 'e2e',
  timeout: 120_000,
  expect: { timeout: 60_000 },
  workers: 1,
  outputDir: process.env.E2E_PORT ? `test-results-${PORT}` : 'test-results',
  reporter: [['list']],
  use: {
    baseURL: `http://127.0.0.1:${PORT}`,
    browserName: 'chromium',
    viewport: { width: 1280, height: 800 },
    launchOptions: {
      executablePath: '/usr/bin/chromium',
      args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
        '--disable-component-update', '--disable-sync'],
    },
  },
  webServer: {
    command: `npx vite build --mode e2e --outDir ${OUT_DIR} && npx vite preview --mode e2e --outDir ${OUT_DIR} --host 127.0.0.1 --strictPort --port ${PORT}`,
    url: `http://127.0.0.1:${PORT}/`,
    timeout: 240_000,
    reuseExistingServer: false,
  },
});
