// The app's edit panel as the compose and edit specs drive it: the fixture bundle loaded, the form set, the
// token map the panel shows, and the check that an edit changed tokens only inside its selection.
import { expect, type Page } from '@playwright/test';

export async function ready(page: Page) {
  await page.goto('/?models=fixtures');
  await expect(page.getByTestId('status').filter({ hasText: 'Ready' })).toBeVisible();
}

/** The form at a generator, a fixed duration and (when given) a seed (drafts take the form's duration when the prompt is typed). */
export async function form(page: Page, generator: string, seconds: number, seed?: number) {
  await page.getByLabel('Generator').selectOption(generator);
  await page.getByRole('radio', { name: 'fixed', exact: true }).check();
  await page.getByLabel('Seconds').fill(String(seconds));
  if (seed !== undefined) await page.getByRole('spinbutton', { name: 'Seed' }).fill(String(seed));
}

/** The token map the edit panel shows, flat [steps * columns]. */
export async function tokens(page: Page): Promise<number[]> {
  const attr = await page.getByTestId('edit-panel').getAttribute('data-tokens');
  return (attr ?? '').split(',').map(Number);
}

/** Expects every token outside the selection (`inside(step, column)`) as it was; returns how many inside changed. */
export function expectKeptOutside(before: readonly number[], after: readonly number[], columns: number,
  inside: (step: number, column: number) => boolean): number {
  let changed = 0;
  for (let i = 0; i < before.length; i++) {
    const [t, c] = [Math.floor(i / columns), i % columns];
    if (!inside(t, c)) expect(after[i], `token ${t},${c} outside the selection`).toBe(before[i]);
    else if (after[i] !== before[i]) changed++;
  }
  return changed;
}
