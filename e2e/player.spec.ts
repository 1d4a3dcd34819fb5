// The player's controls (issue #16): speed, loop, onion-skin trail and joint labels change what is drawn or how
// fast it plays; the page fits a 390 px phone; the canvas is sized by devicePixelRatio; the caption names the
// generator that made the motion, not the one the form shows now.
import { expect, test, type Locator, type Page } from '@playwright/test';

/**
 * Lit pixels on the canvas, and how many pixels differ from the picture kept by the last `keep` call, all
 * counted in the page (snapshotCanvas's raw bytes take seconds to reach the test at this size).
 */
async function readCanvas(canvas: Locator, keep = false): Promise<{ lit: number; differing: number }> {
  return canvas.evaluate((el, keep) => {
    const c = el as HTMLCanvasElement & { kept?: Uint8ClampedArray };
    const { data } = c.getContext('2d')!.getImageData(0, 0, c.width, c.height);
    let lit = 0, differing = 0;
    for (let i = 0; i < data.length; i += 4) {
      if (data[i] + data[i + 1] + data[i + 2] > 60) lit += 1;
      if (c.kept && (c.kept[i] !== data[i] || c.kept[i + 1] !== data[i + 1] || c.kept[i + 2] !== data[i + 2])) differing += 1;
    }
    if (keep) c.kept = data;
    return { lit, differing };
  }, keep);
}

async function generate(page: Page, text = 'a person walks forward and waves') {
  await page.goto('/?models=fixtures');
  await expect(page.getByTestId('status').filter({ hasText: 'Ready' })).toBeVisible();
  await page.getByLabel('Describe a motion').fill(text);
  await page.getByRole('button', { name: 'Generate' }).click();
  const done = page.getByTestId('status').filter({ hasText: 'Generated' });
  await expect(done.or(page.getByTestId('error'))).toBeVisible({ timeout: 90_000 });
  await expect(done).toBeVisible();
}

/** Pauses (the scrubber alone does not when it already shows `frame`) and shows `frame`. */
async function pauseAt(player: Locator, frame: number) {
  const pause = player.getByRole('button', { name: 'Pause' });
  if (await pause.isVisible()) await pause.click();
  await expect(player.getByRole('button', { name: 'Play' })).toBeVisible();
  await player.getByLabel('Frame').fill(String(frame));
  await expect(player.locator('canvas')).toHaveAttribute('data-frame', String(frame));
}

/** Presses Play, and returns the frame shown `ms` later (both inside the page, so test latency cannot count). */
async function framesAfter(player: Locator, ms: number): Promise<number> {
  return player.evaluate(async (el, ms) => {
    const canvas = el.querySelector('canvas')!;
    (el.querySelector('button[aria-label="Play"]') as HTMLButtonElement).click();
    const start = performance.now();
    while (performance.now() - start < ms) await new Promise((r) => requestAnimationFrame(r));
    const frame = Number(canvas.getAttribute('data-frame'));
    (el.querySelector('button[aria-label="Pause"]') as HTMLButtonElement | null)?.click();
    return frame;
  }, ms);
}

test('speed, loop, trail and joint labels', async ({ page }) => {
  await generate(page);
  const player = page.getByTestId('generated-player');
  const canvas = player.locator('canvas');
  const scrubber = player.getByLabel('Frame');
  const last = Number(await scrubber.getAttribute('max'));
  expect(last).toBeGreaterThan(40);

  // Speed: from frame 0, 0.25x covers an eighth of what 2x does in the same time.
  await pauseAt(player, 0);
  await player.getByLabel('Speed').selectOption('0.25');
  const slow = await framesAfter(player, 800);
  await pauseAt(player, 0);
  await player.getByLabel('Speed').selectOption('2');
  const fast = await framesAfter(player, 800);
  expect(slow, `0.25x: frame ${slow}, 2x: frame ${fast}`).toBeLessThanOrEqual(8);
  expect(fast, `0.25x: frame ${slow}, 2x: frame ${fast}`).toBeGreaterThanOrEqual(slow + 12);

  // Loop off: playing from near the end stops on the last frame; Play then starts over.
  const loop = player.getByRole('button', { name: 'Loop' });
  await expect(loop).toHaveAttribute('aria-pressed', 'true');
  await loop.press('Enter'); // keyboard-operable
  await expect(loop).toHaveAttribute('aria-pressed', 'false');
  await pauseAt(player, last - 4);
  await player.getByRole('button', { name: 'Play' }).click();
  await expect(player.getByRole('button', { name: 'Play' })).toBeVisible({ timeout: 10_000 });
  await expect(canvas).toHaveAttribute('data-frame', String(last));
  await player.getByRole('button', { name: 'Play' }).click();
  await player.getByRole('button', { name: 'Pause' }).click();
  expect(Number(await canvas.getAttribute('data-frame'))).toBeLessThan(last - 4);

  // Trail and labels draw more on the same frame; off again, the picture is the plain one.
  await pauseAt(player, Math.floor(last / 2));
  const plain = await readCanvas(canvas, true);
  const trail = player.getByRole('button', { name: 'Trail' });
  await trail.click();
  await expect(canvas).toHaveAttribute('data-trail', 'true');
  const trailed = await readCanvas(canvas);
  expect(trailed.lit).toBeGreaterThan(plain.lit + 100);
  await trail.click();
  await expect(canvas).not.toHaveAttribute('data-trail');
  expect((await readCanvas(canvas)).differing).toBe(0);

  const labels = player.getByRole('button', { name: 'Joint labels' });
  await labels.click();
  await expect(canvas).toHaveAttribute('data-labels', 'true');
  expect((await readCanvas(canvas)).differing).toBeGreaterThan(200);
  await labels.click();
  await expect(canvas).not.toHaveAttribute('data-labels');
  expect((await readCanvas(canvas)).differing).toBe(0);
});

test('the caption names the generator that made the motion', async ({ page }) => {
  await generate(page);
  const select = page.getByLabel('Generator');
  const options = await select.locator('option').allTextContents();
  expect(options.length).toBeGreaterThanOrEqual(2);
  const [made, other] = options.map((o) => o.replace(/ \((autoregressive|masked)\)$/, ''));
  const caption = page.getByTestId('generated-player').locator('figcaption');
  await expect(caption).toContainText(made);
  await select.selectOption({ index: 1 });
  await expect(caption).toContainText(made);
  await expect(caption).not.toContainText(other);
});

test.describe('on a 390 px phone at 2x', () => {
  test.use({ viewport: { width: 390, height: 844 }, deviceScaleFactor: 2 });

  test('no sideways scroll, and the canvas backing store is its displayed size x 2', async ({ page }) => {
    await generate(page);
    const wide = await page.evaluate(() => Array.from(document.querySelectorAll('body *'))
      .filter((el) => el.getBoundingClientRect().right > 390)
      .map((el) => `${el.tagName}.${el.className} ${Math.round(el.getBoundingClientRect().right)}`));
    expect(wide, 'elements reaching past 390 px').toEqual([]);
    expect(await page.evaluate(() => document.documentElement.scrollWidth)).toBeLessThanOrEqual(390);
    const canvas = page.getByTestId('generated-player').locator('canvas');
    const size = await canvas.evaluate((el) => {
      const c = el as HTMLCanvasElement;
      return { css: c.clientWidth, cssHeight: c.clientHeight, width: c.width, height: c.height };
    });
    expect(size.css).toBeLessThan(390);
    expect(size.css).toBeGreaterThan(200);
    expect(size.cssHeight).toBe(size.css);
    expect(size.width).toBe(size.css * 2);
    expect(size.height).toBe(size.width);
    expect((await readCanvas(canvas)).lit).toBeGreaterThan(300 * 4);
  });
});
