// Span and part editing (issue #17 item 1) on the fixture bundle's masked generator: only the selected
// token steps x body part change, and undo/redo restore either token map exactly; with joint compositing
// (contracts/README.md) every joint outside the edited part keeps its value in the exported motion JSON.
import { expect, test } from '@playwright/test';
import { motionJson } from './downloads';
import { expectKeptOutside, form, ready, tokens } from './editing';

type Frames = ([number, number] | null)[][];

/** [frame, joint] pairs whose values differ between two exports, for joints in `joints` or (outside) not in it. */
function differing(a: Frames, b: Frames, joints: readonly number[], inside: boolean): [number, number][] {
  const out: [number, number][] = [];
  a.forEach((frame, f) => frame.forEach((xy, j) => {
    if (joints.includes(j) === inside && JSON.stringify(xy) !== JSON.stringify(b[f][j])) out.push([f, j]);
  }));
  return out;
}

test('a span and one body part regenerate alone; undo and redo restore the token maps', async ({ page }) => {
  await ready(page);

  // An AR motion cannot be edited.
  await form(page, 'ar_conv2d', 4);
  await page.getByLabel('Describe a motion').fill('a person walks forward and waves');
  await page.getByRole('button', { name: 'Generate' }).click();
  await expect(page.getByTestId('status').filter({ hasText: 'Generated' })).toBeVisible({ timeout: 90_000 });
  await expect(page.getByTestId('edit-unavailable')).toHaveText('Span and part editing need a motion made by the masked generator.');

  await form(page, 'masked_joint2d', 4, 7);
  await page.getByRole('button', { name: 'Generate' }).click();
  const panel = page.getByTestId('edit-panel');
  await expect(panel).toHaveAttribute('data-columns', '6');
  const before = await tokens(page);
  const C = 6;
  const T = before.length / C;
  expect(T).toBe(20); // 4 s at 20 fps, 4 frames a token

  // Steps 5..11, left arm (column 4 of right leg | right arm | head | torso | left arm | left leg).
  await panel.getByLabel('Edit from step').fill('5');
  await panel.getByLabel('Edit to step').fill('12');
  await panel.getByLabel('left arm').check();
  await panel.getByLabel('Edit variant').fill('12345');
  const digestBefore = await page.getByTestId('generated').getAttribute('data-digest');
  await panel.getByRole('button', { name: 'Resample selection' }).click();
  await expect(panel).toHaveAttribute('data-edit-index', '1');
  const after = await tokens(page);
  expect(after.length).toBe(before.length);
  expect(expectKeptOutside(before, after, C, (t, c) => t >= 5 && t < 12 && c === 4)).toBeGreaterThan(0);
  await expect(page.getByTestId('edit-changed')).toHaveText(/^frames \d+-\d+ changed$/);
  await expect(page.getByTestId('edit-changed-band')).toBeVisible();
  const [, first, last] = (await page.getByTestId('edit-changed').textContent())!.match(/frames (\d+)-(\d+)/)!.map(Number);
  expect(first).toBeLessThanOrEqual(5 * 4 + 4 * 7 - 1);
  expect(last).toBeGreaterThanOrEqual(first);
  const digestAfter = await page.getByTestId('generated').getAttribute('data-digest');
  expect(digestAfter).not.toBe(digestBefore);

  await panel.getByRole('button', { name: 'Undo' }).click();
  await expect(panel).toHaveAttribute('data-edit-index', '0');
  expect(await tokens(page)).toEqual(before);
  await expect(page.getByTestId('generated')).toHaveAttribute('data-digest', digestBefore!);

  await panel.getByRole('button', { name: 'Redo' }).click();
  await expect(panel).toHaveAttribute('data-edit-index', '1');
  expect(await tokens(page)).toEqual(after);
  await expect(page.getByTestId('generated')).toHaveAttribute('data-digest', digestAfter!);
});

test('a part edit keeps every other joint of the exported motion identical; unticked, the whole decode moves them', async ({ page }) => {
  await ready(page);
  await form(page, 'masked_joint2d', 4, 7);
  await page.getByLabel('Describe a motion').fill('a person walks forward and waves');
  await page.getByRole('button', { name: 'Generate' }).click();
  const panel = page.getByTestId('edit-panel');
  await expect(panel).toHaveAttribute('data-columns', '6');
  const before: Frames = (await motionJson(page)).frames;
  const rightArm = [2, 3, 4];   // contracts/editing.json body_parts

  const compositing = panel.getByTestId('edit-joint-compositing');
  await expect(compositing).toBeChecked();     // the contract's default
  await panel.getByLabel('Edit from step').fill('4');
  await panel.getByLabel('Edit to step').fill('12');
  await panel.getByLabel('right arm').check();
  await panel.getByLabel('Edit variant').fill('321');
  await panel.getByRole('button', { name: 'Resample selection' }).click();
  await expect(panel).toHaveAttribute('data-edit-index', '1');
  const composited: Frames = (await motionJson(page)).frames;
  expect(composited.length).toBe(before.length);
  expect(differing(before, composited, rightArm, false), 'joints outside the right arm').toEqual([]);
  expect(differing(before, composited, rightArm, true).length, 'right arm joints changed').toBeGreaterThan(0);
  const editedTokens = await panel.getAttribute('data-tokens');

  // The same edit decoded whole: the same tokens, but the decoder's column mixing moves other joints too.
  await panel.getByRole('button', { name: 'Undo' }).click();
  await expect(panel).toHaveAttribute('data-edit-index', '0');
  await compositing.uncheck();
  await panel.getByRole('button', { name: 'Resample selection' }).click();
  await expect(panel).toHaveAttribute('data-edit-index', '1');
  expect(await panel.getAttribute('data-tokens')).toBe(editedTokens);
  const whole: Frames = (await motionJson(page)).frames;
  expect(differing(before, whole, rightArm, false).length, 'joints outside the right arm, decoded whole').toBeGreaterThan(0);
});
