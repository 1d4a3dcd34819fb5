// Timing a visit to the app from the page's own status line: when it first reads Ready and Generated (shared by
// e2e/first-use.spec.ts and e2e/visit-phases.spec.ts).
import type { BrowserContext, Page } from '@playwright/test';

export type Marks = { ready?: number; generated?: number; error?: number };

/** Marks (performance.now(), ms from navigation start) when the status first reads Ready, Generated, or an error shows. */
export async function markStatus(context: BrowserContext) {
  await context.addInitScript(() => {
    const marks: Record<string, number> = {};
    (window as unknown as { __firstUse: Record<string, number> }).__firstUse = marks;
    const check = () => {
      const text = document.querySelector('[data-testid="status"]')?.textContent ?? '';
      if (marks.ready === undefined && text.startsWith('Ready')) marks.ready = performance.now();
      if (marks.generated === undefined && text.startsWith('Generated')) marks.generated = performance.now();
      if (marks.error === undefined && document.querySelector('[data-testid="error"]')) marks.error = performance.now();
    };
    new MutationObserver(check).observe(document, { subtree: true, childList: true, characterData: true });
  });
}

export const marksOf = (page: Page) => page.evaluate(() => ({ ...(window as unknown as { __firstUse: Marks }).__firstUse, origin: performance.timeOrigin }));

export async function waitForMark(page: Page, mark: 'ready' | 'generated'): Promise<Marks & { origin: number }> {
  await page.waitForFunction((m) => {
    const marks = (window as unknown as { __firstUse: Marks }).__firstUse;
    return marks[m as 'ready'] !== undefined || marks.error !== undefined;
  }, mark, { timeout: 180_000, polling: 20 });
  const marks = await marksOf(page);
  if (marks[mark] === undefined) throw new Error(`Expected "${mark}", got: ${await page.getByTestId('error').textContent()}`);
  return marks;
}

export const PROMPT = 'a person walks forward and waves';

/**
 * Opens `url`, waits for Ready, generates with the form as it stands and waits for the motion. (A navigation, not
 * a reload: the address bar then holds the last motion's link, which regenerates it rather than saying Ready.)
 */
export async function readyAndGenerate(page: Page, url: string): Promise<{ readyMs: number; firstMotionMs: number; firstMotionAt: number; origin: number }> {
  await page.goto(url);
  await waitForMark(page, 'ready');
  await page.getByLabel('Describe a motion').fill(PROMPT);
  await page.getByRole('button', { name: 'Generate' }).click();
  const marks = await waitForMark(page, 'generated');
  return { readyMs: marks.ready!, firstMotionMs: marks.generated!, firstMotionAt: marks.origin + marks.generated!, origin: marks.origin };
}
