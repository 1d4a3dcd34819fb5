// Share links, history, and every export read back in (fixture bundle): a link regenerates the same motion
// after a reload, and each export imported through the app gives the same pixels when exported again.
import { expect, test, type Page } from '@playwright/test';
import { strFromU8, unzipSync } from 'fflate';
import { save } from './downloads';

async function waitFor(page: Page, text: string) {
  const done = page.getByTestId('status').filter({ hasText: text });
  const error = page.getByTestId('error');
  await expect(done.or(error)).toBeVisible({ timeout: 90_000 });
  if (await error.isVisible()) throw new Error(`Expected "${text}", got: ${await error.textContent()}`);
}

const digest = (page: Page) => page.getByTestId('generated').getAttribute('data-digest');

async function generate(page: Page) {
  await page.getByRole('button', { name: 'Generate' }).click();
  await waitFor(page, 'Generated');
  return digest(page);
}

async function open(page: Page, file: { name: string; bytes: Buffer }) {
  await page.getByLabel('Open a motion or keypoint file').setInputFiles({ name: file.name, mimeType: 'application/octet-stream', buffer: file.bytes });
  await waitFor(page, `Opened ${file.name}`);
}

/** Every frame's pose_keypoints_2d in pixels, from whichever export this is. */
function keypoints(file: { name: string; bytes: Buffer }): number[][] {
  if (file.name.endsWith('.zip')) {
    const entries = unzipSync(new Uint8Array(file.bytes));
    return Object.keys(entries).sort().map((k) => JSON.parse(strFromU8(entries[k])).people[0].pose_keypoints_2d);
  }
  const list = JSON.parse(file.bytes.toString('utf8'));
  return list.map((f: { canvas_width: number; canvas_height: number; people: { pose_keypoints_2d: number[] }[] }) =>
    f.people[0].pose_keypoints_2d.map((v, i) => (i % 3 === 2 ? v : v * (i % 3 === 0 ? f.canvas_width : f.canvas_height))));
}

test('a share link regenerates the same motion after a reload; history restores an earlier one', async ({ page, context }) => {
  await context.grantPermissions(['clipboard-read', 'clipboard-write']);
  await page.goto('/?models=fixtures');
  await waitFor(page, 'Ready');
  await page.getByLabel('Describe a motion').fill('a person jumps & waves');
  await page.getByLabel('Generator').selectOption({ index: 1 }); // masked: steps travel in the link too
  await page.getByRole('spinbutton', { name: 'Seed' }).fill('7');
  await page.locator('summary', { hasText: 'Sampling' }).click();
  await page.getByLabel('Temperature').fill('0.8');
  await page.getByLabel('Steps').fill('6');
  const first = await generate(page);
  expect(first).toMatch(/^\d+:[0-9a-f]{8}$/);

  await page.getByRole('button', { name: 'Copy link' }).click();
  await waitFor(page, 'Link copied');
  const link = await page.evaluate(() => navigator.clipboard.readText());
  expect(new URL(link).searchParams.get('models')).toBe('fixtures');
  expect(new URL(link).searchParams.get('steps')).toBe('6');

  await page.goto(link); // a fresh page: nothing but the URL carries the settings
  await waitFor(page, 'Generated');
  expect(await digest(page)).toBe(first);
  await expect(page.getByLabel('Describe a motion')).toHaveValue('a person jumps & waves');
  await expect(page.getByLabel('Steps')).toHaveValue('6');

  await page.getByRole('spinbutton', { name: 'Seed' }).fill('8');
  const second = await generate(page);
  expect(second).not.toBe(first);
  const history = page.getByTestId('history').getByRole('button');
  await expect(history).toHaveCount(2);
  await history.nth(1).click();
  expect(await digest(page)).toBe(first);
  await expect(page.getByRole('spinbutton', { name: 'Seed' })).toHaveValue('7');
  expect(new URL(page.url()).searchParams.get('seed')).toBe('7');

  await page.goto('/?models=fixtures&text=walk&seed=1.5');
  await expect(page.getByTestId('error')).toContainText('seed ("seed") must be a whole number, got "1.5"');
  await expect(page.getByLabel('Describe a motion')).toHaveValue('walk');
});

test('each export opens again in the app and exports the same pixels; a bad file changes nothing', async ({ page }) => {
  await page.goto('/?models=fixtures');
  await waitFor(page, 'Ready');
  await page.getByLabel('Describe a motion').fill('a person walks forward');
  const generated = await generate(page);

  const motion = await save(page, 'Motion JSON');
  const doc = JSON.parse(motion.bytes.toString('utf8'));
  expect(doc.provenance).toMatchObject({ source: 'generated', prompt: 'a person walks forward', seed: 42, bundle: { id: 'fixtures' } });
  const exports = [await save(page, 'OpenPose JSON (zip)'), await save(page, 'ControlNet JSON (zip)'), await save(page, 'ComfyUI POSE_KEYPOINT')];

  await open(page, motion);
  expect(await digest(page)).toBe(generated); // bit for bit
  expect(JSON.parse((await save(page, 'Motion JSON')).bytes.toString('utf8')).provenance).toEqual(doc.provenance);

  const roundTrip = async (file: { name: string; bytes: Buffer }) => {
    await open(page, file);
    const button = file.name.endsWith('_openpose.zip') ? 'OpenPose JSON (zip)' : file.name.endsWith('_controlnet.zip') ? 'ControlNet JSON (zip)' : 'ComfyUI POSE_KEYPOINT';
    const before = keypoints(file), after = keypoints(await save(page, button));
    expect(after.length).toBe(before.length);
    let worst = 0;
    before.forEach((kp, t) => kp.forEach((v, i) => { worst = Math.max(worst, Math.abs(v - after[t][i])); }));
    expect(worst, file.name).toBeLessThan(0.5);
  };
  for (const file of exports) await roundTrip(file);
  // At another frame rate (AnimateDiff, 8 fps) too: keypoint files open at the panel's rate.
  await page.getByTestId('export-panel').getByLabel('Preset').selectOption({ label: 'AnimateDiff 512x512, 8 fps' });
  await roundTrip(await save(page, 'OpenPose JSON (zip)'));
  await expect(page.getByTestId('status')).toContainText('at 8 fps');

  const shown = await digest(page);
  await page.getByLabel('Open a motion or keypoint file').setInputFiles({ name: 'bad.json', mimeType: 'application/json', buffer: Buffer.from('{"version": 1.3, "people": [{"pose_keypoints_2d": [1, 2]}]}') });
  await expect(page.getByTestId('error')).toContainText('Could not open bad.json: bad.json: people[0].pose_keypoints_2d must be 54 numbers');
  expect(await digest(page)).toBe(shown);
});
