// Steps the specs take on the app page, each failing at once with the page's own error message: wait for the
// bundle, type a prompt and press Generate, wait for the motion.
import { expect, type Page } from '@playwright/test';

/** Waits for the bundle to load (`timeout`: Playwright's default unless given). */
export async function waitForReady(page: Page, timeout?: number) {
  const ready = page.getByTestId('status').filter({ hasText: 'Ready' });
  const error = page.getByTestId('error');
  await expect(ready.or(error)).toBeVisible({ timeout });
  if (await error.isVisible()) throw new Error(`The bundle did not load: ${await error.textContent()}`);
}

/** Waits for a generation to finish. */
export async function waitForGenerated(page: Page, timeout = 90_000) {
  const done = page.getByTestId('status').filter({ hasText: 'Generated' });
  const error = page.getByTestId('error');
  await expect(done.or(error)).toBeVisible({ timeout });
  if (await error.isVisible()) throw new Error(`Generation failed: ${await error.textContent()}`);
}

export async function generate(page: Page, text: string) {
  await page.getByLabel('Describe a motion').fill(text);
  await page.getByRole('button', { name: 'Generate' }).click();
}
