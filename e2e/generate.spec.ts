// The app end to end on the fixture bundle: prompt -> Generate -> a moving, drawn skeleton, offline.
import { expect, test, type Page } from '@playwright/test';
import { generate, waitForGenerated, waitForReady } from './appSteps';
import { differingPixels, pixelsChangedWhilePlaying, snapshotCanvas } from './canvas';

/** Records every request the page (and its workers) makes. */
function recordRequests(page: Page): string[] {
  const urls: string[] = [];
  page.context().on('request', (r) => urls.push(r.url()));
  return urls;
}


test('a prompt becomes a moving OpenPose skeleton, with no request leaving our origin', async ({ page }) => {
  const urls = recordRequests(page);
  await page.goto('/?models=fixtures');
  await waitForReady(page);
  await expect(page.getByTestId('fixture-note')).toBeVisible();
  await expect(page.getByTestId('licence')).toContainText('Licence:');

  await generate(page, 'a person walks forward and waves');
  await waitForGenerated(page);

  const player = page.getByTestId('generated-player');
  const canvas = player.locator('canvas');
  const frames: number[] = [];
  const first = await snapshotCanvas(canvas);
  frames.push(Number(await canvas.getAttribute('data-frame')));
  await page.waitForTimeout(600);
  const second = await snapshotCanvas(canvas);
  frames.push(Number(await canvas.getAttribute('data-frame')));

  // Drawn: a skeleton in several OpenPose colours, not an empty (all-black) canvas.
  for (const s of [first, second]) {
    expect(s.lit).toBeGreaterThan(300);
    expect(s.colours).toBeGreaterThanOrEqual(6);
  }
  // Moving: the clock advanced, and the picture follows it while it plays (a constant or collapsed decoder
  // output, or a canvas that stopped redrawing, would not). Both readings in one page evaluate: comparing
  // snapshots taken seconds apart by the test once landed on the same frame of the 5.4 s loop.
  expect(frames[1]).not.toBe(frames[0]);
  const moved = await pixelsChangedWhilePlaying(canvas);
  expect(moved.to, `frame ${moved.from} -> ${moved.to}`).not.toBe(moved.from);
  expect(moved.differing, `frame ${moved.from} -> ${moved.to}`).toBeGreaterThan(100);
  // Seeking to two distant frames shows two different poses.
  await player.getByRole('button', { name: 'Pause' }).click();
  const scrubber = player.getByLabel('Frame');
  await scrubber.fill('0');
  const start = await snapshotCanvas(canvas);
  const last = Number(await scrubber.getAttribute('max'));
  expect(last).toBeGreaterThan(3);
  await scrubber.fill(String(last));
  await expect(player.getByTestId('frame-counter')).toContainText(`${last + 1} / ${last + 1}`);
  expect(differingPixels(start, await snapshotCanvas(canvas))).toBeGreaterThan(100);

  const origin = new URL(page.url()).origin;
  expect(urls.length).toBeGreaterThan(5);
  const foreign = urls.filter((u) => new URL(u).origin !== origin);
  expect(foreign, `requests that left ${origin}`).toEqual([]);
});

test('an error keeps the text and the last good animation', async ({ page }) => {
  await page.goto('/?models=fixtures');
  await waitForReady(page);
  await generate(page, 'someone jumps');
  await waitForGenerated(page);
  const canvas = page.getByTestId('generated-player').locator('canvas');

  await page.getByLabel('Describe a motion').fill('   ');
  await page.getByRole('button', { name: 'Generate' }).click();
  await expect(page.getByTestId('error')).toContainText('Type a description');
  expect((await snapshotCanvas(canvas)).lit).toBeGreaterThan(300);

  const long = 'a person walks slowly in a wide circle while waving both arms above the head '.repeat(8);
  await page.getByLabel('Describe a motion').fill(long);
  await page.getByRole('button', { name: 'Generate' }).click();
  await expect(page.getByTestId('error')).toContainText(/tokens long; this model reads at most \d+/);
  await expect(page.getByLabel('Describe a motion')).toHaveValue(long);
  expect((await snapshotCanvas(canvas)).lit).toBeGreaterThan(300);
});

test('an unknown bundle id shows which bundles exist', async ({ page }) => {
  await page.goto('/?models=does-not-exist');
  const error = page.getByTestId('error');
  await expect(error).toContainText('There is no model bundle "does-not-exist"');
  await expect(error).toContainText('available: "fixtures"');
  await expect(page.getByRole('button', { name: 'Generate' })).toBeDisabled();
});

test('?threads= sets the engine threads, and a bad value is named', async ({ page }) => {
  await page.goto('/?models=fixtures&threads=1');
  await waitForReady(page);
  await expect(page.getByLabel('Model bundle')).toContainText('1 thread)');
  await generate(page, 'a person walks forward');
  await waitForGenerated(page);

  await page.goto('/?models=fixtures&threads=lots');
  await expect(page.getByTestId('error')).toContainText('?threads= must be a whole number from 1 to 64, got "lots"');
});

test('?ep=webgpu where the browser has no WebGPU adapter runs on WebAssembly and says why; a bad ?ep= is named', async ({ page }) => {
  await page.goto('/?models=fixtures&ep=webgpu');
  await waitForReady(page);
  await expect(page.getByTestId('runtime')).toContainText('thread');
  await expect(page.getByTestId('runtime-note')).toContainText('running on WebAssembly');
  await generate(page, 'a person walks forward');
  await waitForGenerated(page);

  await page.goto('/?models=fixtures&ep=cuda');
  await expect(page.getByTestId('error')).toContainText('?ep= must be "wasm" or "webgpu", got "cuda"');
});

test('a broken manifest is reported by field and file', async ({ page }) => {
  await page.context().route('**/models/fixtures/manifest.json', async (route) => {
    const response = await route.fetch();
    const manifest = await response.json();
    manifest.generators[0].kind = 'diffusion';
    await route.fulfill({ response, json: manifest });
  });
  await page.goto('/?models=fixtures');
  const error = page.getByTestId('error');
  await expect(error).toContainText("manifest is not valid");
  await expect(error).toContainText('fixtures/manifest.json');
  await expect(error).toContainText('/generators/0/kind must be one of "autoregressive", "masked"');
});

test('a missing model file is named', async ({ page }) => {
  let missing = '';
  await page.context().route('**/models/fixtures/**/*.onnx', async (route) => {
    if (!missing) missing = new URL(route.request().url()).pathname.split('/').pop()!;
    if (route.request().url().endsWith(missing)) await route.fulfill({ status: 404, body: 'gone' });
    else await route.continue();
  });
  await page.goto('/?models=fixtures');
  const error = page.getByTestId('error');
  await expect(error).toContainText('is missing');
  expect(missing).not.toBe('');
  await expect(error).toContainText(missing);
});
