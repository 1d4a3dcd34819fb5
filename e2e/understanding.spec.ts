// "Understood as" under the prompt, on the shipped bandai bundle (the fixture bundle's hashed text encoder has
// no meaning to read): the line for a known motion, the out-of-domain warning with what the models know and
// one-click suggestions, the English-only message, and that generating stays possible.
import { expect, test, type Page } from '@playwright/test';
import { waitForReady } from './appSteps';
import { motionJson } from './downloads';

test('the prompt is read as a known motion, or said plainly to be outside what the models know', async ({ page }) => {
  test.setTimeout(240_000);
  await page.goto('/?models=bandai');
  await waitForReady(page, 120_000);
  const prompt = page.getByLabel('Describe a motion');
  const understood = page.getByTestId('understood');

  // An empty prompt offers the example prompts; picking one fills the prompt, which reads as in domain.
  const examples = page.getByTestId('examples').getByRole('button');
  await expect(examples.first()).toBeVisible();
  const example = (await examples.first().textContent())!;
  await examples.first().click();
  await expect(prompt).toHaveValue(example);
  await expect(understood).toHaveAttribute('data-in-domain', 'true');
  await expect(understood).toContainText('Understood as:');

  await prompt.fill('a person walks backward');
  await expect(understood).toContainText('Understood as: walking backward');

  await prompt.fill('a person kicks');
  await expect(understood).toContainText('weakly supported');

  await prompt.fill('una persona camina hacia adelante');
  await expect(understood).toHaveAttribute('data-in-domain', 'false');
  await expect(understood).toContainText('does not look English');

  await prompt.fill('do jumping jacks in the park');
  await expect(understood).toHaveAttribute('data-in-domain', 'false');
  await expect(understood).toContainText('not trained on motion like this');
  await expect(understood).toContainText('It knows: ');
  await expect(understood).toContainText('walking forward');

  // The user can still generate: the prompt and the warning stay.
  await page.getByRole('button', { name: 'Generate' }).click();
  const done = page.getByTestId('status').filter({ hasText: 'Generated' });
  await expect(done.or(page.getByTestId('error'))).toBeVisible({ timeout: 120_000 });
  await expect(done).toBeVisible();
  await expect(prompt).toHaveValue('do jumping jacks in the park');
  await expect(understood).toHaveAttribute('data-in-domain', 'false');

  // A suggestion is one click: it becomes the prompt and reads as in domain.
  const suggestion = understood.getByRole('button').first();
  const text = (await suggestion.textContent())!;
  await suggestion.click();
  await expect(prompt).toHaveValue(text);
  await expect(understood).toHaveAttribute('data-in-domain', 'true');
});

/** Generates with the form as it is, waits for the motion (failing on an error), and returns its motion JSON export. */
async function generateAndExport(page: Page) {
  await page.getByRole('button', { name: 'Generate' }).click();
  const done = page.getByTestId('status').filter({ hasText: 'Generated' });
  await expect(done.or(page.getByTestId('error'))).toBeVisible({ timeout: 120_000 });
  await expect(done).toBeVisible();
  return motionJson(page);
}

test('the style menu sets the style: the motion file records the pick and the caption the generator read', async ({ page }) => {
  test.setTimeout(240_000);
  await page.goto('/?models=bandai');
  await waitForReady(page, 120_000);
  await page.getByLabel('Describe a motion').fill('a person walks backward');
  const understood = page.getByTestId('understood');
  await expect(understood).toContainText('Understood as: walking backward');
  const menu = page.getByTestId('style-menu');
  await expect(menu.locator('option')).toHaveCount(20);      // "from the prompt" and the bundle's 19 styles
  await menu.selectOption('elderly');
  await expect(understood).toContainText('in this style');
  const motion = await generateAndExport(page);
  expect(new URL(page.url()).searchParams.get('style')).toBe('elderly');
  expect(motion.provenance.prompt).toBe('a person walks backward');
  expect(motion.provenance.style.id).toBe('elderly');
  expect(motion.provenance.style.conditioning).toMatch(/^A person .*backward.* like an old person\.$/);

  // Back to "from the prompt": the next motion records no style.
  await menu.selectOption('');
  await page.getByRole('button', { name: 'Generate' }).click();
  await expect.poll(() => new URL(page.url()).searchParams.has('style'), { timeout: 120_000 }).toBe(false);
  await expect(page.getByTestId('status').filter({ hasText: 'Generated' })).toBeVisible();
});

test('with a style picked, each chain segment shows the style caption the generator reads; from the prompt, none', async ({ page }) => {
  test.setTimeout(240_000);
  await page.goto('/?models=bandai');
  await waitForReady(page, 120_000);
  await page.getByLabel('Generator').selectOption('masked_joint2d_c6');
  const prompt = page.getByLabel('Describe a motion');
  await prompt.fill('a person walks backward');
  await expect(page.getByTestId('understood')).toContainText('Understood as: walking backward');
  const menu = page.getByTestId('style-menu');
  await menu.selectOption('elderly');
  // The caption a plain generation read for the first segment's prompt: the row must show the same one.
  const conditioning: string = (await generateAndExport(page)).provenance.style.conditioning;
  expect(conditioning).toMatch(/^A person .*backward.* like an old person\.$/);

  await prompt.fill('a person walks backward, then a person walks forward');
  const chain = page.getByTestId('chain-panel');
  const rows = chain.getByTestId('chain-segment');
  await expect(rows).toHaveCount(2);
  await expect(rows.nth(0).getByTestId('chain-reads-text')).toHaveText(`reads: ${conditioning}`);
  await expect(rows.nth(1).getByTestId('chain-reads-text')).toHaveText(/^reads: A person .*forward.* like an old person\.$/);
  await expect(chain.getByTestId('chain-reads-part')).toHaveCount(0);

  // An edited segment shows its new prompt's caption.
  await chain.getByLabel('Segment 2 prompt').fill('a person walks backward');
  await expect(rows.nth(1).getByTestId('chain-reads-text')).toHaveText(`reads: ${conditioning}`);

  await menu.selectOption('');
  await expect(chain.getByTestId('chain-reads')).toHaveCount(0);
});
