// A plain page load is clean: no failed request (the favicon included) and nothing logged as an error.
import { expect, test } from '@playwright/test';

test('the page loads with no failed request and no console error', async ({ page }) => {
  const problems: string[] = [];
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console error: ${m.text()}`); });
  page.on('pageerror', (err) => problems.push(`page error: ${err.message}`));
  // Responses, not 'requestfailed': Chromium reports every HEAD of the bundle-file check as net::ERR_ABORTED
  // once its headers are read, though each answered 200.
  page.context().on('response', (r) => { if (r.status() >= 400) problems.push(`HTTP ${r.status()} ${r.url()}`); });

  await page.goto('/?models=fixtures');
  await expect(page.getByTestId('status').filter({ hasText: 'Ready' }).or(page.getByTestId('error'))).toBeVisible();
  await expect(page.getByTestId('error')).toHaveCount(0);

  // Headless Chromium may not ask for the icon itself, so fetch what the page links to.
  const icon = await page.locator('link[rel="icon"]').getAttribute('href');
  expect(icon, 'index.html links an icon').toBeTruthy();
  const response = await page.request.get(new URL(icon!, page.url()).href);
  expect(response.status(), `icon ${icon}`).toBe(200);
  expect(response.headers()['content-type']).toContain('image/svg+xml');
  expect(problems).toEqual([]);
});
