// Keyboard and screen-reader use (issue #21 item 8): focus stays on Generate through a generation, Space plays
// and pauses a focused player, and the form's controls have text names a screen reader can read.
import { expect, test, type Page } from '@playwright/test';

async function ready(page: Page) {
  await page.goto('/?models=fixtures');
  const ready = page.getByTestId('status').filter({ hasText: 'Ready' });
  await expect(ready.or(page.getByTestId('error'))).toBeVisible();
  await expect(ready).toBeVisible();
}

async function generated(page: Page) {
  const done = page.getByTestId('status').filter({ hasText: 'Generated' });
  await expect(done.or(page.getByTestId('error'))).toBeVisible({ timeout: 90_000 });
  await expect(done).toBeVisible();
}

test('Generate keeps the keyboard focus through a generation, and Enter on it generates again', async ({ page }) => {
  await ready(page);
  await page.getByLabel('Describe a motion').fill('a person walks forward and waves');
  const generate = page.getByRole('button', { name: 'Generate' });
  await generate.focus();
  await page.keyboard.press('Enter');
  // While it runs the button says so and is marked unavailable, but still holds the focus.
  await expect(page.getByRole('button', { name: 'Generating…' })).toBeFocused();
  await generated(page);
  await expect(generate).toBeFocused();

  const digest = await page.getByTestId('generated').getAttribute('data-digest');
  await page.getByLabel('Seed').fill('7');
  await generate.focus();
  await page.keyboard.press('Enter');
  await expect(page.getByTestId('generated')).not.toHaveAttribute('data-digest', digest!);
  await generated(page);
  await expect(generate).toBeFocused();
});

test('Space plays and pauses the focused player, and leaves its buttons their own Space', async ({ page }) => {
  await ready(page);
  await page.getByLabel('Describe a motion').fill('a person bows');
  await page.getByRole('button', { name: 'Generate' }).click();
  await generated(page);
  const player = page.getByTestId('generated-player');
  await expect(player.getByRole('button', { name: 'Pause' })).toBeVisible(); // auto-play

  await player.focus();
  await page.keyboard.press('Space');
  await expect(player.getByRole('button', { name: 'Play' })).toBeVisible();
  const frame = await player.locator('canvas').getAttribute('data-frame');
  await page.waitForTimeout(300);
  await expect(player.locator('canvas')).toHaveAttribute('data-frame', frame!); // paused: the clock holds
  await page.keyboard.press('Space');
  await expect(player.getByRole('button', { name: 'Pause' })).toBeVisible();

  // On the frame slider Space toggles too; on the Loop button it presses Loop, not play/pause.
  await player.getByLabel('Frame').focus();
  await page.keyboard.press('Space');
  await expect(player.getByRole('button', { name: 'Play' })).toBeVisible();
  const loop = player.getByRole('button', { name: 'Loop' });
  await loop.focus();
  await page.keyboard.press('Space');
  await expect(loop).toHaveAttribute('aria-pressed', 'false');
  await expect(player.getByRole('button', { name: 'Play' })).toBeVisible();
  // The page did not scroll for the player's Space.
  expect(await page.evaluate(() => window.scrollY)).toBeLessThan(400);
});

test('the random-seed button and both duration radios have text names', async ({ page }) => {
  await ready(page);
  const random = page.getByRole('button', { name: 'Random seed' });
  // Visible text, not an emoji (Debian Chromium draws the die as a missing glyph).
  await expect(random).toHaveText(/^[A-Za-z ]+$/);
  const seed = page.getByLabel('Seed');
  const seeds = new Set<string>();
  for (let i = 0; i < 3; i++) {
    await random.click();
    seeds.add(await seed.inputValue());
  }
  expect(seeds.size).toBeGreaterThan(1);

  const auto = page.getByRole('radio', { name: 'auto', exact: true });
  const fixed = page.getByRole('radio', { name: 'fixed', exact: true });
  await expect(auto).toBeChecked();
  await expect(page.getByLabel('Seconds')).toBeDisabled();
  await fixed.check();
  await expect(auto).not.toBeChecked();
  await expect(page.getByLabel('Seconds')).toBeEnabled();
  // Clicking the label's text picks the radio: it is the radio's real label, not text beside it.
  await page.getByText('auto', { exact: true }).click();
  await expect(auto).toBeChecked();
});
