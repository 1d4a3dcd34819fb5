// WebGPU, asked for with ?ep=webgpu (web/engine/session.ts: ExecutionProvider). This machine has no GPU: Chromium's
// SwiftShader adapter (a software WebGPU) stands in, so these check that the graphs run on ORT's WebGPU build and
// that the page says where they run, not how fast a GPU would be. (Without an adapter: generate.spec.ts.)
import { expect, test, type Page } from '@playwright/test';

const SOFTWARE_WEBGPU = ['--no-sandbox', '--enable-unsafe-webgpu', '--use-webgpu-adapter=swiftshader', '--enable-features=Vulkan',
  '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'];

async function readyThenGenerated(page: Page) {
  const error = page.getByTestId('error');
  await expect(page.getByTestId('status').filter({ hasText: 'Ready' }).or(error)).toBeVisible({ timeout: 60_000 });
  if (await error.isVisible()) throw new Error(`The bundle did not load: ${await error.textContent()}`);
  await page.getByLabel('Describe a motion').fill('a person walks forward');
  await page.getByRole('button', { name: 'Generate' }).click();
  await expect(page.getByTestId('status').filter({ hasText: 'Generated' }).or(error)).toBeVisible({ timeout: 120_000 });
  if (await error.isVisible()) throw new Error(`Generation failed: ${await error.textContent()}`);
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
