// Reconstruction view: a dataset clip or an uploaded file through a tokenizer, side by side with the MPJPE.
import { expect, test, type Page } from '@playwright/test';
import { waitForReady } from './appSteps';
import { snapshotCanvas } from './canvas';

async function reconstruct(page: Page) {
  await page.getByRole('button', { name: 'Reconstruct', exact: true }).click();
  const done = page.getByTestId('reconstruct-status').filter({ hasText: 'Reconstructed' });
  const error = page.getByTestId('reconstruct-error');
  await expect(done.or(error)).toBeVisible({ timeout: 60_000 });
  if (await error.isVisible()) throw new Error(`Reconstruction failed: ${await error.textContent()}`);
}

async function expectBothDrawn(page: Page) {
  for (const id of ['original-player', 'reconstruction-player']) {
    const shot = await snapshotCanvas(page.getByTestId(id).locator('canvas'));
    expect(shot.lit, `${id} draws a skeleton`).toBeGreaterThan(300);
    expect(shot.colours, `${id} uses the OpenPose colours`).toBeGreaterThan(5);
  }
}

const MPJPE = /MPJPE (\d+\.\d{4}) units .*· (\d+\.\d) px at a 512-px frame/;

test('a dataset clip through the conv2d tokenizer: both skeletons drawn, MPJPE shown', async ({ page }) => {
  await page.goto('/?models=fixtures');
  await waitForReady(page);
  const panel = page.getByTestId('reconstruct-panel');
  await expect(panel.getByRole('button', { name: 'Reconstruct', exact: true })).toBeDisabled(); // no source yet
  await panel.getByLabel('Clip to reconstruct').selectOption({ index: 1 });
  await panel.getByRole('combobox', { name: /^Tokenizer/ }).selectOption('conv2d');
  await reconstruct(page);

  const figure = page.getByTestId('mpjpe');
  await expect(figure).toHaveText(MPJPE);
  const [, units, pixels] = (await figure.textContent())!.match(MPJPE)!;
  expect(Number(units)).toBeGreaterThan(0);
  expect(Math.abs(Number(pixels) - Number(units) * 409.6)).toBeLessThan(0.1 + 409.6 * 0.00005);
  await expect(figure).toContainText('conv2d');
  await expectBothDrawn(page);
  // one clock for both: the frame counters agree
  await page.getByTestId('reconstruct-panel').getByRole('button', { name: 'Pause' }).click();
  const frames = await Promise.all(['original-player', 'reconstruction-player'].map((id) =>
    page.getByTestId(id).locator('canvas').getAttribute('data-frame')));
  expect(frames[0]).toBe(frames[1]);
});

test('a malformed upload is refused with a clear message and the last reconstruction stays', async ({ page }) => {
  await page.goto('/?models=fixtures');
  await waitForReady(page);
  const panel = page.getByTestId('reconstruct-panel');
  await panel.getByLabel('Clip to reconstruct').selectOption({ index: 1 });
  await reconstruct(page);
  const before = await page.getByTestId('mpjpe').textContent();

  const upload = panel.getByLabel('Upload a motion file (JSON)');
  await upload.setInputFiles({ name: 'bad.json', mimeType: 'application/json', buffer: Buffer.from('{"fps": 20, "frames": [[[0, 1], [2, 3]]]}') });
  await expect(page.getByTestId('reconstruct-error')).toContainText('Could not use "bad.json": frames[0] has 2 joints');
  await expect(page.getByTestId('mpjpe')).toHaveText(before!);
  await expectBothDrawn(page);
  await upload.setInputFiles({ name: 'notjson.json', mimeType: 'application/json', buffer: Buffer.from('{"frames": [') });
  await expect(page.getByTestId('reconstruct-error')).toContainText('not valid JSON');

  // a good file in the same format as a clip then replaces the source
  const frame = Array.from({ length: 18 }, (_, j) => [(j % 5) * 0.05 - 0.1, j * 0.05 - 0.45]);
  const good = { fps: 20, caption: 'uploaded pose', frames: Array.from({ length: 10 }, () => frame) };
  await upload.setInputFiles({ name: 'pose.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify(good)) });
  await expect(page.getByTestId('reconstruct-status')).toContainText('Loaded pose.json: 10 frames at 20 fps');
  await reconstruct(page);
  await expect(page.getByTestId('mpjpe')).toContainText('last 2 frames left out');
  await expect(page.getByTestId('original-player')).toContainText('uploaded pose');
});

test('a bundle without generators: Generate is off with a reason, reconstruction works', async ({ page }) => {
  await page.context().route('**/models/fixtures/manifest.json', async (route) => {
    const response = await route.fetch();
    const manifest = await response.json();
    manifest.generators = [];
    await route.fulfill({ response, json: manifest });
  });
  await page.goto('/?models=fixtures');
  await waitForReady(page);
  await expect(page.getByRole('button', { name: 'Generate' })).toBeDisabled();
  await expect(page.getByTestId('no-generator')).toHaveText('This bundle has no text-to-motion generator; choose another bundle');
  const panel = page.getByTestId('reconstruct-panel');
  await panel.getByLabel('Clip to reconstruct').selectOption({ index: 2 });
  await panel.getByRole('combobox', { name: /^Tokenizer/ }).selectOption('joint2d');
  await reconstruct(page);
  await expect(page.getByTestId('mpjpe')).toHaveText(MPJPE);
  await expectBothDrawn(page);
});
