// Refreshes docs/img/app.png (opt-in: SCREENSHOT=1 [MODELS=bandai] npx playwright test e2e/screenshot.spec.ts).
import { expect, test } from '@playwright/test';

test.skip(!process.env.SCREENSHOT, 'set SCREENSHOT=1 to refresh docs/img/app.png');

test('screenshot of the app after a generation', async ({ page }) => {
  await page.setViewportSize({ width: 1000, height: 900 });
  await page.goto(`/?models=${process.env.MODELS ?? 'fixtures'}`);
  await page.getByLabel('Describe a motion').fill('a person walks forward, turns around and waves');
  await page.getByRole('button', { name: 'Generate' }).click();
  await expect(page.getByTestId('status')).toContainText('Generated', { timeout: 90_000 });
  const player = page.getByTestId('generated-player');
  await page.waitForTimeout(800);
  await player.getByRole('button', { name: 'Pause' }).click();
  await page.screenshot({ path: 'docs/img/app.png', fullPage: true });
});
