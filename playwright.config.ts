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
  // Two workers by default: most of a spec's time is the page waiting (model loads, playback, the long session's
  // 60 s memory measurements), so two overlap on a 2-core machine. E2E_WORKERS=1 runs them one at a time.
  workers: Number(process.env.E2E_WORKERS ?? 2),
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
  webServer: [
    {
      // The app, with the widget's library build beside it (OUT_DIR/widget, docs/widget.md).
      command: `npx vite build --mode e2e --outDir ${OUT_DIR} && npx vite build -c vite.widget.config.ts --mode e2e --outDir ${OUT_DIR}/widget`
        // --bypass-lock: Vite locks one preview per root, config and mode, but each run serves its own OUT_DIR and port.
        + ` && npx vite preview --mode e2e --outDir ${OUT_DIR} --host 127.0.0.1 --strictPort --port ${PORT} --bypass-lock`,
      url: `http://127.0.0.1:${PORT}/`,
      timeout: 240_000,
      reuseExistingServer: false,
    },
    {
      // A third-party site on the next port (another origin, no COOP/COEP) embedding the widget (e2e/widget.spec.ts).
      command: 'node e2e/third-party/server.mjs',
      env: { THIRD_PARTY_PORT: String(PORT + 1), APP_ORIGIN: `http://127.0.0.1:${PORT}` },
      url: `http://127.0.0.1:${PORT + 1}/health`,
      timeout: 30_000,
      reuseExistingServer: false,
    },
  ],
});
