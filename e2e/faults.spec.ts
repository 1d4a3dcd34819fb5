// Engine faults (issue #21 item 5), fixture bundle: a worker that crashes mid-generation is replaced and the
// user can retry; a browser without WebAssembly is told why nothing loads; a reload mid-generation keeps the
// prompt and settings. The masked generator loads on first use, so holding back its ONNX file (GET only: the
// load's size check uses HEAD) keeps a generation running for as long as a test needs.
import { expect, test, type Page } from '@playwright/test';

const MASKED_ONNX = '**/models/fixtures/generator_masked_joint2d.onnx';

async function ready(page: Page, url = '/?models=fixtures') {
  await page.goto(url);
  const ready = page.getByTestId('status').filter({ hasText: 'Ready' });
  await expect(ready.or(page.getByTestId('error'))).toBeVisible();
  await expect(ready).toBeVisible();
}

/** Holds every GET of the masked generator's file until the test unroutes it. */
async function holdMaskedGenerator(page: Page) {
  await page.route(MASKED_ONNX, async (route) => {
    if (route.request().method() !== 'GET') await route.continue();
    // else: never answered, so the generation waits on it
  });
}

async function fillMaskedForm(page: Page, text: string) {
  await page.getByLabel('Describe a motion').fill(text);
  await page.getByLabel('Generator').selectOption('masked_joint2d');
  await page.getByRole('radio', { name: 'fixed', exact: true }).check();
  await page.getByLabel('Seconds').fill('3');
  await page.getByRole('spinbutton', { name: 'Seed' }).fill('1234');
  await page.getByText('Sampling').click();
  await page.getByLabel('Steps').fill('4');
}

test('a worker crash mid-generation is reported, the worker restarts, and a retry generates', async ({ page }) => {
  await holdMaskedGenerator(page);
  await ready(page);
  await fillMaskedForm(page, 'a person jumps twice');
  await page.getByRole('button', { name: 'Generate' }).click();
  await expect(page.getByRole('button', { name: 'Generating…' })).toBeVisible();

  const worker = page.workers().find((w) => w.url().includes('engine'));
  expect(worker, `engine worker among ${page.workers().map((w) => w.url())}`).toBeDefined();
  const replaced = page.waitForEvent('worker');
  // An uncaught error inside the worker: the page sees the Worker's 'error' event, as with a crashed runtime.
  await worker!.evaluate(() => {
    setTimeout(() => {
      throw new Error('simulated engine crash');
    });
  });
  const error = page.getByTestId('error');
  await expect(error).toContainText('Generation failed: the engine stopped');
  await expect(error).toContainText('simulated engine crash');
  await expect(error).toContainText('was restarted, reloading the model bundle; try again');
  await replaced; // a new engine worker
  // Nothing the user had is lost, and Generate is usable again.
  await expect(page.getByLabel('Describe a motion')).toHaveValue('a person jumps twice');
  await expect(page.getByRole('button', { name: 'Generate' })).toBeEnabled();

  await page.unrouteAll({ behavior: 'ignoreErrors' });
  await page.getByRole('button', { name: 'Generate' }).click();
  const done = page.getByTestId('status').filter({ hasText: 'Generated' });
  await expect(done.or(error)).toBeVisible({ timeout: 90_000 });
  await expect(done).toContainText('seed 1234');
});

test('a reload mid-generation keeps the prompt and every setting', async ({ page }) => {
  await holdMaskedGenerator(page);
  await ready(page);
  await fillMaskedForm(page, 'an old man sits down slowly');
  await page.getByLabel('Temperature').fill('0.7');
  await page.getByRole('button', { name: 'Generate' }).click();
  await expect(page.getByRole('button', { name: 'Generating…' })).toBeVisible();

  await page.unrouteAll({ behavior: 'ignoreErrors' });
  await page.reload();
  await expect(page.getByTestId('status')).toContainText('The prompt and settings you had before the reload are back');
  await expect(page.getByLabel('Describe a motion')).toHaveValue('an old man sits down slowly');
  await expect(page.getByLabel('Generator')).toHaveValue('masked_joint2d');
  await expect(page.getByRole('radio', { name: 'fixed', exact: true })).toBeChecked();
  await expect(page.getByLabel('Seconds')).toHaveValue('3');
  await expect(page.getByRole('spinbutton', { name: 'Seed' })).toHaveValue('1234');
  await expect(page.getByLabel('Temperature')).toHaveValue('0.7');
  await expect(page.getByLabel('Steps')).toHaveValue('4');

  // A fresh visit (not a reload) starts from the link, not from the kept form.
  await ready(page);
  await expect(page.getByLabel('Describe a motion')).toHaveValue('');
});

test('a browser without WebAssembly is told why the models cannot load', async ({ page }) => {
  await page.addInitScript(() => {
    delete (globalThis as { WebAssembly?: unknown }).WebAssembly;
  });
  await page.goto('/?models=fixtures');
  await expect(page.getByTestId('error')).toContainText('This browser has no WebAssembly');
  await expect(page.getByRole('button', { name: 'Generate' })).toBeDisabled();
  await page.getByLabel('Describe a motion').fill('still editable');
  await expect(page.getByLabel('Describe a motion')).toHaveValue('still editable');
});

test('a damaged generator file is named, and the bundle\'s other generator still generates', async ({ page }) => {
  // Same size, one byte changed: the load's size check passes, the sha256 check when the graph loads does not.
  await page.route(MASKED_ONNX, async (route) => {
    if (route.request().method() !== 'GET') return route.continue();
    const response = await route.fetch();
    const body = Buffer.from(await response.body());
    body[body.length >> 1] ^= 0xff;
    await route.fulfill({ response, body });
  });
  await ready(page);
  await fillMaskedForm(page, 'a person waves');
  await page.getByRole('button', { name: 'Generate' }).click();
  const error = page.getByTestId('error');
  await expect(error).toContainText('A model could not be loaded');
  await expect(error).toContainText('"generator_masked_joint2d.onnx" has sha256');
  await expect(error).toContainText('the file is damaged or from another bundle version');

  await page.getByLabel('Generator').selectOption('ar_conv2d');
  await page.getByRole('button', { name: 'Generate' }).click();
  const done = page.getByTestId('status').filter({ hasText: 'Generated' });
  await expect(done.or(error)).toBeVisible({ timeout: 90_000 });
  await expect(done).toBeVisible();
});

test('a broken motion file is refused with its reason, and the motion on screen stays', async ({ page }) => {
  await ready(page);
  await page.getByLabel('Describe a motion').fill('a person bows');
  await page.getByRole('button', { name: 'Generate' }).click();
  await expect(page.getByTestId('status').filter({ hasText: 'Generated' })).toBeVisible({ timeout: 90_000 });
  const generated = page.getByTestId('generated');
  const digest = await generated.getAttribute('data-digest');

  const open = page.getByLabel('Open a motion or keypoint file');
  for (const [name, body, reason] of [
    ['pose.json', '{"version":1.3,"people":[]}', 'None of the 1 frames has a joint in it'],
    ['clip.json', JSON.stringify({ fps: 20, frames: [Array(18).fill([1e39, 0])] }), 'frames[0][0] (nose) must be [x, y] with two finite numbers'],
    ['poses.zip', 'PK\u0003\u0004 not really a zip', 'poses.zip is not a readable zip file'],
  ] as const) {
    await open.setInputFiles({ name, mimeType: 'application/octet-stream', buffer: Buffer.from(body) });
    await expect(page.getByTestId('error')).toContainText(`Could not open ${name}: ${reason}`);
    await expect(generated).toHaveAttribute('data-digest', digest!);
  }
});

test('a runtime that cannot start (its WebAssembly file unreachable) is said to be the runtime, not a model', async ({ page }) => {
  await page.route('**/ort/*.wasm', (route) => route.abort());
  await page.goto('/?models=fixtures');
  const error = page.getByTestId('error');
  await expect(error).toContainText('The WebAssembly runtime (ONNX Runtime) could not start');
  await expect(page.getByRole('button', { name: 'Generate' })).toBeDisabled();
});

test('a bundle that fails to load offers the other bundles, and one of them loads', async ({ page }) => {
  // The default bundle's manifest written for a newer app: refused by version, naming the file.
  await page.route('**/models/bandai/manifest.json', async (route) => {
    const response = await route.fetch();
    await route.fulfill({ response, json: { ...(await response.json()), schema_version: 2 } });
  });
  await page.goto('/?seed=3');
  const error = page.getByTestId('error');
  await expect(error).toContainText('bandai/manifest.json: has schema_version 2, and this app reads schema_version 1 manifests only');
  const others = page.getByTestId('other-bundles');
  await others.getByRole('link', { name: 'Fixture bundle (random weights, for tests)' }).click();
  await expect(page).toHaveURL(/models=fixtures/);
  await expect(page).toHaveURL(/seed=3/);
  await expect(page.getByTestId('status').filter({ hasText: 'Ready' })).toBeVisible();
  await expect(others).toHaveCount(0);
});
