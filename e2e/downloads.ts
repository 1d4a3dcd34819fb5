// Reading what the app downloads, for e2e assertions: the file a button's click saves, and the motion JSON.
import { readFileSync } from 'node:fs';
import type { Locator, Page } from '@playwright/test';

export interface Saved { name: string; bytes: Buffer }

/**
 * Clicks the button named `button` inside `scope` (the page by default) and returns the file it downloads.
 * `timeout` is for exports that encode first (video, PNG frames).
 */
export async function save(page: Page, button: string, { scope = page, timeout }: { scope?: Page | Locator; timeout?: number } = {}): Promise<Saved> {
  const [file] = await Promise.all([page.waitForEvent('download', timeout ? { timeout } : {}), scope.getByRole('button', { name: button }).click()]);
  return { name: file.suggestedFilename(), bytes: readFileSync((await file.path())!) };
}

/** The motion JSON export of what is on screen, parsed. */
export async function motionJson(page: Page) {
  return JSON.parse((await save(page, 'Motion JSON')).bytes.toString('utf8'));
}
