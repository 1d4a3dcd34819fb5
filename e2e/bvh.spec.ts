// Opening a BVH file in the app (fixture bundle): the synthetic CMU-named clip of the BVH golden
// (tests/fixtures/golden/bvh_import.json) plays in the player, encodes for editing and exports as motion JSON
// with as many frames as the Python pipeline makes of it; a broken BVH leaves the motion on screen.
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { expect, test, type Page } from '@playwright/test';
import { motionJson } from './downloads';

const GOLDEN = JSON.parse(readFileSync(path.resolve('tests/fixtures/golden/bvh_import.json'), 'utf8')); // from the repo root
const CLIP: { bvh: string; frames: unknown[] } = GOLDEN.cases[0];

async function waitFor(page: Page, text: string | RegExp) {
  const done = page.getByTestId('status').filter({ hasText: text });
  const error = page.getByTestId('error');
  await expect(done.or(error)).toBeVisible({ timeout: 90_000 });
  if (await error.isVisible()) throw new Error(`Expected "${text}", got: ${await error.textContent()}`);
}

const digest = (page: Page) => page.getByTestId('generated').getAttribute('data-digest');

test('a BVH file opens, plays, encodes for editing and exports', async ({ page }) => {
  await page.goto('/?models=fixtures');
  await waitFor(page, 'Ready');
  const input = page.getByLabel('Open a motion or keypoint file');
  await input.setInputFiles({ name: 'Stroll.BVH', mimeType: 'application/octet-stream', buffer: Buffer.from(CLIP.bvh) });
  await waitFor(page, `Opened Stroll.BVH: BVH (cmu rig, 36 frames at 30 fps), ${CLIP.frames.length} frames at 20 fps.`);
  expect(await digest(page)).toBeTruthy();
  const player = page.getByTestId('generated-player');
  await expect(player.getByRole('button', { name: 'Pause' })).toBeVisible(); // it plays on its own

  await page.getByRole('button', { name: /^Encode for editing/ }).click();
  await waitFor(page, 'Encoded the opened motion');
  await expect(page.getByTestId('edit-panel')).toHaveAttribute('data-tokens', /\d/);

  const doc = await motionJson(page);
  expect(doc.format).toBe('motionscribe.motion');
  expect(doc.frames).toHaveLength(CLIP.frames.length);
  expect(doc.provenance.imported_from).toContain('BVH (cmu rig');

  const shown = await digest(page);
  await input.setInputFiles({ name: 'broken.bvh', mimeType: 'application/octet-stream', buffer: Buffer.from('HIERARCHY\nROOT Hips\n{\n') });
  await expect(page.getByTestId('error')).toContainText('Could not open broken.bvh: broken.bvh: No MOTION section');
  expect(await digest(page)).toBe(shown);
});
