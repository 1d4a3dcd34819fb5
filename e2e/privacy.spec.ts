// Privacy (issue #21 item 6): a whole session (load, generate with both generators, edit, chain, open a file,
// every export, the widget's demo page with its embed, and the widget on a third-party page) with every request
// recorded, asserting none leaves the page's origin (the third-party page's may also go to the widget's origin,
// which it names), and no Content Security Policy violation anywhere. WRITE_RESULTS=1 writes the audit to
// export/results/privacy.json and docs/results/privacy.md (scripts/lib/privacy-table.mjs).
import { writeFileSync } from 'node:fs';
import { expect, test, type BrowserContext, type Frame, type Page } from '@playwright/test';
import { contentSecurityPolicy } from '../scripts/lib/csp.mjs';
import { privacyTable } from '../scripts/lib/privacy-table.mjs';
import { save } from './downloads';

test.describe.configure({ timeout: 480_000 });

interface Recorded { phase: string; url: string; type: string; frameUrl: string }

/** Every request of the context (pages, frames, workers), labelled with the phase of the session it belongs to. */
function recordRequests(context: BrowserContext, phaseOf: () => string): Recorded[] {
  const requests: Recorded[] = [];
  context.on('request', (r) => {
    let frameUrl = '';
    try { frameUrl = r.frame().url(); } catch { /* a worker's request has no frame */ }
    requests.push({ phase: phaseOf(), url: r.url(), type: r.resourceType(), frameUrl });
  });
  return requests;
}

/**
 * CSP violations: each frame's securitypolicyviolation events (an init script, so none comes before the listener),
 * logged to the console with a marker, and Chromium's own "Content Security Policy" console errors, from the
 * pages and their frames. A worker's violations reach neither (Playwright's worker console carries console calls
 * only), but every worker here has work to finish (load the models, generate, export) that fails on one.
 */
async function recordViolations(context: BrowserContext, page: Page): Promise<string[]> {
  const violations: string[] = [];
  await context.addInitScript(() => {
    const log = (e: SecurityPolicyViolationEvent) =>
      console.error(`csp-violation ${JSON.stringify({ directive: e.effectiveDirective, blocked: e.blockedURI, source: e.sourceFile, line: e.lineNumber, document: location.href })}`);
    document.addEventListener('securitypolicyviolation', log);
  });
  const listen = (text: string, where: string) => {
    if (text.startsWith('csp-violation ') || /Content Security Policy/i.test(text)) violations.push(`${where}: ${text}`);
  };
  page.on('console', (m) => listen(m.text(), page.url()));
  page.on('worker', (w) => w.on('console', (m) => listen(m.text(), `worker ${w.url()}`)));
  return violations;
}

async function waitFor(page: Page, text: string) {
  const done = page.getByTestId('status').filter({ hasText: text });
  const error = page.getByTestId('error');
  await expect(done.or(error)).toBeVisible({ timeout: 120_000 });
  if (await error.isVisible()) throw new Error(`Expected "${text}", got: ${await error.textContent()}`);
}

const EXPORTS = ['Motion JSON', 'OpenPose JSON (zip)', 'ControlNet JSON (zip)', 'ComfyUI POSE_KEYPOINT', 'PNG frames (zip)', 'MP4 (H.264)', 'WebM (VP9)'];

/** The app at /: every kind of work it does, on the fixture bundle. */
async function appSession(page: Page, phase: (name: string) => void) {
  phase('load');
  await page.goto('/?models=fixtures');
  await waitFor(page, 'Ready');
  expect(await page.locator('meta[http-equiv="Content-Security-Policy"]').getAttribute('content')).toBe(contentSecurityPolicy());

  phase('generate');
  await page.getByLabel('Generator').selectOption('ar_conv2d');
  await page.getByRole('radio', { name: 'fixed', exact: true }).check();
  await page.getByLabel('Seconds').fill('2');
  await page.getByLabel('Describe a motion').fill('a person walks forward');
  await page.getByRole('button', { name: 'Generate' }).click();
  await waitFor(page, 'Generated');
  await page.getByLabel('Generator').selectOption('masked_joint2d');
  await page.getByRole('radio', { name: 'fixed', exact: true }).check();
  await page.getByLabel('Seconds').fill('2');
  await page.getByRole('spinbutton', { name: 'Seed' }).fill('7');
  await page.getByRole('button', { name: 'Generate' }).click();
  await waitFor(page, 'Generated');

  phase('edit');
  const panel = page.getByTestId('edit-panel');
  await panel.getByLabel('Edit from step').fill('2');
  await panel.getByLabel('Edit to step').fill('6');
  await panel.getByLabel('left arm').check();
  await panel.getByRole('button', { name: 'Resample selection' }).click();
  await expect(panel).toHaveAttribute('data-edit-index', '1');
  await page.getByLabel('Describe a motion').fill('walk forward, then wave with the right hand');
  await page.getByTestId('chain-panel').getByRole('button', { name: 'Make the chain' }).click();
  await waitFor(page, 'Generated a chain');

  phase('export');
  const files = [];
  for (const button of EXPORTS) files.push(await save(page, button, { timeout: 120_000 }));
  expect(files.map((f) => f.bytes.length > 100)).toEqual(EXPORTS.map(() => true));

  phase('open a file');
  const motion = files[0];
  await page.getByLabel('Open a motion or keypoint file').setInputFiles({ name: motion.name, mimeType: 'application/json', buffer: motion.bytes });
  await waitFor(page, `Opened ${motion.name}`);
}

type Widget = HTMLElement & { motion: unknown; generate(o: { prompt: string; seconds: number }): Promise<unknown>; export(kind: string, o?: object): Promise<File> };

/** Waits until every <motion-scribe> in `frame` with a prompt has a motion. */
async function widgetsGenerated(frame: Frame | Page) {
  await expect.poll(() => frame.evaluate(() => [...document.querySelectorAll('motion-scribe')]
    .filter((el) => el.hasAttribute('prompt'))
    .every((el) => (el as Widget).motion)).catch(() => false), { timeout: 180_000 }).toBe(true);
}

async function embedFrame(page: Page, appOrigin: string): Promise<Frame> {
  await expect.poll(() => page.frames().some((f) => f.url().startsWith(`${appOrigin}/embed.html`))).toBe(true);
  return page.frames().find((f) => f.url().startsWith(`${appOrigin}/embed.html`))!;
}

/** The widget's own demo page on the app's origin: its elements, the driven one's exports, and its iframe embed. */
async function widgetDemo(page: Page, appOrigin: string) {
  await page.goto('/widget-demo.html?models=fixtures');
  expect(await page.locator('meta[http-equiv="Content-Security-Policy"]').getAttribute('content')).toBe(contentSecurityPolicy());
  await widgetsGenerated(page);
  const sizes = await page.locator('#driven').evaluate(async (el: Widget) => {
    await el.generate({ prompt: 'a person jumps', seconds: 2 });
    return Promise.all(['motion-json', 'png-frames', 'webm'].map(async (kind) => (await el.export(kind)).size));
  });
  expect(sizes.every((s) => s > 100)).toBe(true);
  await page.locator('#embed').scrollIntoViewIfNeeded(); // the embed loads its models once in view
  const embed = await embedFrame(page, appOrigin);
  expect(await embed.locator('meta[http-equiv="Content-Security-Policy"]').getAttribute('content')).toBe(contentSecurityPolicy());
  await widgetsGenerated(embed);
}

const THIRD_PARTY = 'widget on a third-party page';
const THIRD_PARTY_WITH_POLICY = 'widget on a third-party page with its own policy';
const PHASES = ['app: load', 'app: generate', 'app: edit', 'app: export', 'app: open a file', 'widget demo page and its embed', THIRD_PARTY, THIRD_PARTY_WITH_POLICY];

/**
 * e2e/third-party/pages/host.html on the next port: two elements and an embed, loaded from the app's origin;
 * then csp.html, the same under a policy of the page's own that names the widget's origin.
 */
async function thirdParty(page: Page, site: string, appOrigin: string, phase: (name: string) => void) {
  for (const [name, label] of [['host.html', THIRD_PARTY], ['csp.html', THIRD_PARTY_WITH_POLICY]]) {
    phase(label);
    await page.goto(`${site}/${name}`);
    await widgetsGenerated(page);
    await widgetsGenerated(await embedFrame(page, appOrigin));
  }
}

test('a whole session sends nothing off the page\'s origin and breaks no rule of the Content Security Policy', async ({ page, context, baseURL }) => {
  const appOrigin = new URL(baseURL!).origin;
  const site = `http://127.0.0.1:${Number(new URL(baseURL!).port) + 1}`;
  let current = '';
  const requests = recordRequests(context, () => current);
  const violations = await recordViolations(context, page);
  const headers = (await page.request.get('/')).headers();
  expect(headers['content-security-policy']).toBe(contentSecurityPolicy());

  await appSession(page, (name) => { current = `app: ${name}`; });
  current = 'widget demo page and its embed';
  await widgetDemo(page, appOrigin);
  await thirdParty(page, site, appOrigin, (name) => { current = name; });

  // Where each request went, named by its role: the app's origin, the third-party page's, or itself (a failure).
  // A blob: URL's origin is its creator's; a data: URL goes nowhere.
  const role = (url: string) => {
    const u = new URL(url);
    if (u.protocol === 'data:') return 'data: (in the page)';
    const where = u.origin === appOrigin ? 'app origin' : u.origin === site ? 'third-party page origin' : u.origin;
    return u.protocol === 'blob:' ? `${where}, blob:` : where;
  };
  const allowed: Record<string, string[]> = { [THIRD_PARTY]: ['third-party page origin', 'app origin'], [THIRD_PARTY_WITH_POLICY]: ['third-party page origin', 'app origin'] };
  const offOrigin = requests.filter((r) => {
    const to = role(r.url).replace(/, blob:$/, '');
    return to !== 'data: (in the page)' && !(allowed[r.phase] ?? ['app origin']).includes(to);
  });
  expect(offOrigin.map((r) => `${r.phase}: ${r.type} ${r.url}`), 'requests that left the page\'s origin').toEqual([]);
  expect(violations, 'Content Security Policy violations').toEqual([]);
  expect(requests.length).toBeGreaterThan(20);

  expect(requests.every((r) => PHASES.includes(r.phase))).toBe(true);
  if (process.env.WRITE_RESULTS) {
    const result = {
      policy: contentSecurityPolicy(),
      bundle: 'fixtures',
      chromium: context.browser()?.version(),
      measured_at: new Date().toISOString(),
      phases: PHASES.map((phase) => {
        const mine = requests.filter((r) => r.phase === phase);
        const byOrigin: Record<string, Record<string, number>> = {};
        for (const r of mine) {
          const to = (byOrigin[role(r.url)] ??= {});
          to[r.type] = (to[r.type] ?? 0) + 1;
        }
        return { phase, allowed_origins: allowed[phase] ?? ['app origin'], requests: mine.length, by_origin: byOrigin };
      }),
      totals: { requests: requests.length, off_origin: offOrigin.length, csp_violations: violations.length },
    };
    writeFileSync('export/results/privacy.json', `${JSON.stringify(result, null, 1)}\n`);
    writeFileSync('docs/results/privacy.md', privacyTable(result));
  }
});
