// WebGPU, asked for with ?ep=webgpu (web/engine/session.ts: ExecutionProvider). This machine has no GPU: Chromium's
// SwiftShader adapter (a software WebGPU) stands in, so these check that the graphs run on ORT's WebGPU build and
// that the page says where they run, not how fast a GPU would be. (Without an adapter: generate.spec.ts.)
import { expect, test, type Page } from '@playwright/test';
import { generate, waitForGenerated, waitForReady } from './appSteps';

const SOFTWARE_WEBGPU = ['--no-sandbox', '--enable-unsafe-webgpu', '--use-webgpu-adapter=swiftshader', '--enable-features=Vulkan',
  '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'];

/** SwiftShader runs the graphs on the CPU, slowly: longer waits than the app's other specs. */
async function readyThenGenerated(page: Page) {
  await waitForReady(page, 60_000);
  await generate(page, 'a person walks forward');
  await waitForGenerated(page, 120_000);
}

test.use({ launchOptions: { executablePath: '/usr/bin/chromium', args: SOFTWARE_WEBGPU } });

test('?ep=webgpu loads ORT\'s WebGPU build, generates on it and says a link may give another motion', async ({ page }) => {
  const urls: string[] = [];
  const consoleErrors: string[] = [];
  page.context().on('request', (r) => urls.push(new URL(r.url()).pathname));
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  await page.goto('/?models=fixtures&ep=webgpu');
  await readyThenGenerated(page);
  await expect(page.getByTestId('runtime')).toContainText('WebGPU');
  await expect(page.getByTestId('webgpu-note')).toContainText('a link\'s seed may give another motion');
  await expect(page.getByTestId('runtime-note')).toHaveCount(0);
  expect(urls).toContain('/ort/ort-wasm-simd-threaded.asyncify.wasm');
  expect(consoleErrors).toEqual([]);
});

test('without ?ep= the same browser runs on WebAssembly and never fetches the WebGPU build', async ({ page }) => {
  const urls: string[] = [];
  page.context().on('request', (r) => urls.push(new URL(r.url()).pathname));
  await page.goto('/?models=fixtures');
  await readyThenGenerated(page);
  await expect(page.getByTestId('runtime')).toContainText('thread');
  await expect(page.getByTestId('webgpu-note')).toHaveCount(0);
  expect(urls.filter((u) => u.includes('asyncify'))).toEqual([]);
});
