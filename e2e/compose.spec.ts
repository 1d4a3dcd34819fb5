// Chaining, composing and continuing (issue #17 items 2-4, 6) on the fixture bundle: a chained prompt shows
// the segments the split made and generates them with seams; "while" makes a base row and a part row and
// keeps the base's other columns; the AR generator continues keeping every token, and what each generator
// cannot do is greyed with its reason; an opened motion is encoded, then edited.
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { expect, test, type Page } from '@playwright/test';
import { motionJson } from './downloads';
import { expectKeptOutside, form, ready, tokens } from './editing';

const C = 6;

async function waitFor(page: Page, text: string) {
  const done = page.getByTestId('status').filter({ hasText: text });
  const error = page.getByTestId('error');
  await expect(done.or(error)).toBeVisible({ timeout: 90_000 });
  if (await error.isVisible()) throw new Error(`Failed: ${await error.textContent()}`);
}

test('a chained prompt shows its segments, editable, and generates them with seams on the timeline', async ({ page }) => {
  await ready(page);
  await form(page, 'masked_joint2d', 2, 11);
  await page.getByLabel('Describe a motion').fill('walk forward, then wave with the right hand, then bow');
  const chain = page.getByTestId('chain-panel');
  await expect(chain.getByTestId('chain-segment')).toHaveCount(3);
  await expect(chain.getByLabel('Segment 1 prompt')).toHaveValue('walk forward');
  await expect(chain.getByLabel('Segment 2 prompt')).toHaveValue('wave with the right hand');
  await expect(chain.getByLabel('Segment 3 prompt')).toHaveValue('bow');

  // Editable: add, reorder and remove a segment; change one duration.
  await chain.getByRole('button', { name: 'Add segment' }).click();
  await chain.getByLabel('Segment 4 prompt').fill('jump');
  await chain.getByRole('button', { name: 'Move segment 4 up' }).click();
  await expect(chain.getByLabel('Segment 3 prompt')).toHaveValue('jump');
  await chain.getByRole('button', { name: 'Remove segment 3' }).click();
  await expect(chain.getByTestId('chain-segment')).toHaveCount(3);
  await expect(chain.getByLabel('Segment 3 prompt')).toHaveValue('bow');
  await chain.getByLabel('Segment 3 length (s)').fill('1');

  await chain.getByRole('button', { name: 'Make the chain' }).click();
  await waitFor(page, 'Generated a chain');
  const timeline = page.getByTestId('composition-timeline');
  await expect(timeline.getByTestId('timeline-row')).toHaveCount(1);
  const blocks = timeline.getByTestId('timeline-segment');
  await expect(blocks).toHaveText(['walk forward', 'wave with the right hand', 'bow']);
  expect(await blocks.evaluateAll((els) => els.map((e) => [e.getAttribute('data-start-frame'), e.getAttribute('data-end-frame')])))
    .toEqual([['0', '40'], ['40', '80'], ['80', '100']]);
  await expect(timeline.getByTestId('timeline-seam')).toHaveCount(2);
  expect(await tokens(page)).toHaveLength(25 * C);
  await expect(page.getByTestId('generated-player')).toContainText('100');

  // The motion file says how it was made: the joined prompt, every segment with its seed and frames, the seams.
  const provenance = (await motionJson(page)).provenance;
  expect(provenance.prompt).toBe('walk forward, then wave with the right hand, then bow');
  expect(provenance.chain.segments.map((s: { prompt: string; seed: number; start_frame: number; end_frame: number }) =>
    [s.prompt, s.seed, s.start_frame, s.end_frame])).toEqual([['walk forward', 11, 0, 40], ['wave with the right hand', 13, 40, 80], ['bow', 15, 80, 100]]);
  expect(provenance.chain.seams.map((s: { seed: number }) => s.seed)).toEqual([17, 18]);
});

test('"walk while waving the right hand" makes a base row and a part row; the base keeps its other columns', async ({ page }) => {
  await ready(page);
  await form(page, 'masked_joint2d', 2, 5);
  await page.getByLabel('Describe a motion').fill('a person walks forward');
  await page.getByRole('button', { name: 'Generate' }).click();
  await waitFor(page, 'Generated');
  const base = await tokens(page);
  const baseFrames: ([number, number] | null)[][] = (await motionJson(page)).frames;

  await page.getByLabel('Describe a motion').fill('a person walks forward while waving the right hand');
  const chain = page.getByTestId('chain-panel');
  await expect(chain.getByTestId('chain-segment')).toHaveCount(1);
  await expect(chain.getByLabel('Segment 1 prompt')).toHaveValue('a person walks forward');
  await expect(chain.getByLabel('Segment 1 part prompt')).toHaveValue('waving the right hand');
  await expect(chain.getByTestId('chain-parts').getByLabel('right arm')).toBeChecked();
  await expect(chain.getByTestId('chain-parts').getByLabel('left arm')).not.toBeChecked();
  await chain.getByRole('button', { name: 'Make the chain' }).click();
  await waitFor(page, 'Generated a chain');

  const rows = page.getByTestId('composition-timeline').getByTestId('timeline-row');
  await expect(rows).toHaveCount(2);
  await expect(rows.nth(0)).toHaveAttribute('data-row', 'base');
  await expect(rows.nth(0)).toContainText('base prompt: right leg, head, torso, left arm, left leg');
  await expect(rows.nth(1)).toContainText('part prompt: right arm');
  await expect(rows.nth(1).getByTestId('timeline-segment')).toHaveText('waving the right hand (right arm)');
  // A click on the part row selects its steps and columns in the editor.
  const panel = page.getByTestId('edit-panel');
  await rows.nth(1).getByTestId('timeline-segment').click();
  await expect(panel.getByLabel('right arm')).toBeChecked();
  await expect(panel.getByLabel('left arm')).not.toBeChecked();
  await expect(panel.getByLabel('Edit to step')).toHaveValue('10');
  const composed = await tokens(page);
  expect(composed).toHaveLength(base.length);
  expect(expectKeptOutside(base, composed, C, (_t, c) => c === 1)).toBeGreaterThan(0);
  // Joint compositing (contracts/README.md): every joint outside the right arm as the base alone has it, value for value.
  const rightArm = [2, 3, 4];
  const composedFrames: ([number, number] | null)[][] = (await motionJson(page)).frames;
  expect(composedFrames.length).toBe(baseFrames.length);
  const moved = composedFrames.flatMap((frame, f) => frame.flatMap((xy, j) => (
    !rightArm.includes(j) && JSON.stringify(xy) !== JSON.stringify(baseFrames[f][j]) ? [[f, j]] : [])));
  expect(moved, 'joints outside the right arm that moved').toEqual([]);
});

test('the AR generator continues keeping every token and resamples from a step; chaining and span editing are greyed', async ({ page }) => {
  await ready(page);
  await form(page, 'ar_conv2d', 2, 3);
  await page.getByLabel('Describe a motion').fill('walk forward, then bow');
  const chain = page.getByTestId('chain-panel');
  await expect(chain.getByTestId('chain-unavailable')).toHaveText('Chaining and composing need the masked generator: choose it above.');
  await expect(chain.getByRole('button', { name: 'Make the chain' })).toBeDisabled();
  await page.getByRole('button', { name: 'Generate' }).click();
  await waitFor(page, 'Generated');

  const panel = page.getByTestId('edit-panel');
  await expect(panel).toHaveAttribute('data-generator-kind', 'autoregressive');
  await expect(panel.getByTestId('edit-unavailable')).toHaveText('Span and part editing need a motion made by the masked generator.');
  await expect(panel.getByRole('button', { name: 'Resample selection' })).toBeDisabled();
  await expect(panel.getByRole('group', { name: /^Body parts/ }).getByRole('checkbox').first()).toBeDisabled();
  const first = await tokens(page);
  expect(first).toHaveLength(10);

  await panel.getByLabel('Continue by (s)').fill('1');
  await panel.getByRole('button', { name: 'Continue' }).click();
  await expect(panel).toHaveAttribute('data-edit-index', '1');
  const continued = await tokens(page);
  expect(continued).toHaveLength(15);
  expect(continued.slice(0, 10)).toEqual(first);

  await panel.getByLabel('Edit from step').fill('4');
  await panel.getByRole('button', { name: 'Resample from step 4' }).click();
  await expect(panel).toHaveAttribute('data-edit-index', '2');
  const resampled = await tokens(page);
  expect(resampled).toHaveLength(15);
  expect(resampled.slice(0, 4)).toEqual(continued.slice(0, 4));
  expect(resampled.slice(4)).not.toEqual(continued.slice(4));

  await panel.getByRole('button', { name: 'Undo' }).click();
  await expect(panel).toHaveAttribute('data-edit-index', '1');
  expect(await tokens(page)).toEqual(continued);
  // The exported provenance lists the edits up to the undo position.
  expect((await motionJson(page)).provenance.edits).toEqual([
    { kind: 'continue', start_step: 10, end_step: 15, prompt: 'walk forward, then bow', seed: 4, token_count: 15 },
  ]);

  // Masked: the same controls are on, and continuing inpaints a new tail after the kept map.
  await form(page, 'masked_joint2d', 2, 3);
  await page.getByRole('button', { name: 'Generate' }).click();
  await expect(panel).toHaveAttribute('data-generator-kind', 'masked');
  await expect(chain.getByRole('button', { name: 'Make the chain' })).toBeEnabled();
  await expect(panel.getByRole('button', { name: 'Resample selection' })).toBeEnabled();
  const masked = await tokens(page);
  await panel.getByLabel('Continue by (s)').fill('1');
  await panel.getByRole('button', { name: 'Continue' }).click();
  await expect(panel).toHaveAttribute('data-edit-index', '1');
  const tail = await tokens(page);
  expect(tail).toHaveLength(masked.length + 5 * C);
  expect(tail.slice(0, masked.length)).toEqual(masked);
});

test('an opened motion is encoded with the joint2d tokenizer, then a span edit keeps every other token', async ({ page }) => {
  await ready(page);
  const manifest = JSON.parse(readFileSync(path.resolve('public/models/fixtures/manifest.json'), 'utf8'));
  const mean: [number, number][] = manifest.motion.normalisation.mean;
  const frames = Array.from({ length: 40 }, (_, t) => mean.map(([x, y], j) => [x + 0.02 * Math.sin(t / 5 + j), y]));
  await page.getByLabel('Open a motion or keypoint file').setInputFiles({
    name: 'sway.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify({ fps: 20, frames })),
  });
  await expect(page.getByTestId('status')).toContainText('Opened sway.json');
  const panel = page.getByTestId('edit-panel');
  await panel.getByRole('button', { name: /^Encode for editing/ }).click();
  await expect(page.getByTestId('status')).toContainText('Encoded the opened motion as 10 steps of joint2d tokens');
  await expect(panel).toHaveAttribute('data-columns', String(C));
  const before = await tokens(page);
  expect(before).toHaveLength(10 * C);

  await panel.getByLabel('Edit prompt').fill('a person raises the left arm');
  await panel.getByLabel('Edit from step').fill('2');
  await panel.getByLabel('Edit to step').fill('6');
  await panel.getByLabel('left arm').check();
  await panel.getByRole('button', { name: 'Resample selection' }).click();
  await expect(panel).toHaveAttribute('data-edit-index', '1');
  expectKeptOutside(before, await tokens(page), C, (t, c) => t >= 2 && t < 6 && c === 4);
  await expect(panel.getByTestId('edit-changed')).toHaveText(/^frames \d+-\d+ changed$/);
});

test('a chain past max_tokens is edited in a window: the selection changes, every other token stays', async ({ page }) => {
  await ready(page);
  await form(page, 'masked_joint2d', 6, 21);
  await page.getByLabel('Describe a motion').fill('walk forward, then run');
  await page.getByTestId('chain-panel').getByRole('button', { name: 'Make the chain' }).click();
  await waitFor(page, 'Generated a chain');
  const panel = page.getByTestId('edit-panel');
  const before = await tokens(page);
  expect(before).toHaveLength(60 * C); // past the fixture's 49 max_tokens
  // A click on a segment selects its steps; on a seam, the seam's.
  await page.getByTestId('composition-timeline').getByRole('button', { name: 'run' }).click();
  await expect(panel.getByLabel('Edit from step')).toHaveValue('30');
  await expect(panel.getByLabel('Edit to step')).toHaveValue('60');
  await page.getByTestId('composition-timeline').getByRole('button', { name: 'Seam 1' }).click();
  await expect(panel.getByLabel('Edit from step')).toHaveValue('28');
  await expect(panel.getByLabel('Edit to step')).toHaveValue('32');
  await panel.getByLabel('Edit from step').fill('50');
  await panel.getByLabel('Edit to step').fill('58');
  await panel.getByLabel('head').check();
  await panel.getByRole('button', { name: 'Resample selection' }).click();
  await expect(panel).toHaveAttribute('data-edit-index', '1');
  expect(expectKeptOutside(before, await tokens(page), C, (t, c) => t >= 50 && t < 58 && c === 2)).toBeGreaterThan(0);
  // The segment rows stay on the timeline after the edit.
  await expect(page.getByTestId('composition-timeline').getByTestId('timeline-segment')).toHaveText(['walk forward', 'run']);
});
