// <motion-scribe> on someone else's site: e2e/third-party/server.mjs serves pages on the next port (another
// origin, no COOP/COEP) that load the widget, and an iframe embed, from the app's origin.
import { readFileSync } from 'node:fs';
import { expect, test, type Frame, type Locator, type Page } from '@playwright/test';
import { snapshotCanvas } from './canvas';

test.describe.configure({ timeout: 240_000 });

function origins(baseURL: string | undefined) {
  const app = new URL(baseURL!);
  const port = Number(app.port) + 1;
  return { app: app.origin, site: `http://127.0.0.1:${port}`, otherSite: `http://localhost:${port}` };
}

/** The widget's canvas drawn: visible, laid out at a nonzero size, with lit (non-black) pixels. */
async function expectDrawn(canvas: Locator) {
  await expect(canvas).toBeVisible();
  const box = await canvas.boundingBox();
  expect(box!.width).toBeGreaterThan(50);
  expect(box!.height).toBeGreaterThan(50);
  await expect.poll(async () => (await snapshotCanvas(canvas)).lit).toBeGreaterThan(100);
}

interface Logged { from: string; type: string; detail: Record<string, unknown> }
const logOf = (page: Page) => page.evaluate(() => (window as unknown as { log: Logged[] }).log);

/** Waits until element `id` has generated, failing at once with its error if it reports one. */
async function waitForGenerated(page: Page, id: string) {
  await expect.poll(async () => {
    const log = await logOf(page);
    const failed = log.find((e) => e.from === id && e.type === 'error');
    if (failed) throw new Error(`#${id} failed: ${JSON.stringify(failed.detail)}`);
    return log.some((e) => e.from === id && e.type === 'generated');
  }, { timeout: 120_000 }).toBe(true);
}

/** The embed's own element, read inside the (cross-origin) frame. */
function embedState(frame: Frame) {
  return frame.evaluate(() => {
    const el = document.querySelector('motion-scribe')!;
    return { prompt: el.motion?.prompt ?? null, timeScale: el.timeScale, error: el.shadowRoot!.querySelector('[part="error"]')!.textContent };
  });
}

async function embedFrame(page: Page, app: string): Promise<Frame> {
  await expect.poll(() => page.frames().some((f) => f.url().startsWith(`${app}/embed.html`))).toBe(true);
  const frame = page.frames().find((f) => f.url().startsWith(`${app}/embed.html`))!;
  await expect.poll(async () => (await frame.evaluate(() => !!document.querySelector('motion-scribe')?.motion).catch(() => false)), { timeout: 120_000 }).toBe(true);
  return frame;
}

test('the docs snippet, pasted into a plain page on another origin, shows a generated motion and its events', async ({ page, baseURL }) => {
  const { site } = origins(baseURL);
  const consoleLines: string[] = [];
  page.on('console', (m) => consoleLines.push(m.text()));
  await page.goto(`${site}/snippet.html`);
  const widget = page.locator('motion-scribe');
  await expect.poll(() => {
    const failed = consoleLines.find((l) => l.startsWith('motion-scribe error'));
    if (failed) throw new Error(failed);
    return consoleLines.some((l) => l.startsWith('motion-scribe generated'));
  }, { timeout: 200_000 }).toBe(true);
  for (const type of ['load', 'progress', 'generated', 'play']) {
    expect(consoleLines.some((l) => l.startsWith(`motion-scribe ${type} `)), type).toBe(true);
  }
  const generated = JSON.parse(consoleLines.find((l) => l.startsWith('motion-scribe generated'))!.slice('motion-scribe generated '.length));
  expect(generated).toMatchObject({ prompt: 'a person bows', seed: 7, seconds: 4 });
  expect(generated.generator).toMatch(/masked/);
  expect(consoleLines.filter((l) => l.includes('not cross-origin isolated'))).toHaveLength(1);
  const canvas = widget.locator('canvas');
  await expect(canvas).toHaveAttribute('data-view', 'pose-map');
  await expectDrawn(canvas);
  await expect(widget.locator('[part="controls"]')).toBeVisible();
});

test('two elements and an iframe embed on a third-party page with `* { all: unset }` generate, send their events and stay intact', async ({ page, baseURL }) => {
  const { app, site } = origins(baseURL);
  const consoleLines: string[] = [];
  page.on('console', (m) => consoleLines.push(m.text()));
  await page.goto(`${site}/host.html`);
  await waitForGenerated(page, 'first');
  await waitForGenerated(page, 'second');

  const log = await logOf(page);
  for (const id of ['first', 'second']) {
    const types = log.filter((e) => e.from === id).map((e) => e.type);
    for (const type of ['load', 'progress', 'generated', 'play']) expect(types, `${id}: ${type}`).toContain(type);
    expect(types).not.toContain('error');
  }
  const first = log.find((e) => e.from === 'first' && e.type === 'generated')!.detail;
  expect(first).toMatchObject({ prompt: 'a person bows', seed: 7, generator: 'masked_joint2d', seconds: 2 });
  expect(log.find((e) => e.from === 'second' && e.type === 'generated')!.detail).toMatchObject({ generator: 'ar_conv2d', seed: 3 });
  expect(log.find((e) => e.from === 'first' && e.type === 'load')!.detail).toMatchObject({ bundle: 'fixtures', threads: 1 });
  // Said once per document: once for this page's two elements, once inside the embed's frame.
  expect(consoleLines.filter((l) => l.includes('not cross-origin isolated'))).toHaveLength(2);

  // The host's reset reaches neither the shadow's layout nor its drawing: made inline by it, each element keeps
  // its default 300 x 300 box.
  for (const id of ['first', 'second']) {
    await expectDrawn(page.locator(`#${id} canvas`));
    const box = await page.locator(`#${id} [part="frame"]`).boundingBox();
    expect([Math.round(box!.width), Math.round(box!.height)]).toEqual([300, 300]);
  }
  await expect(page.locator('#first [part="controls"]')).toBeVisible();
  await expect(page.locator('#first [part="play-button"]')).toHaveCSS('cursor', 'pointer');
  await expect(page.locator('#second [part="controls"]')).toBeHidden();
  await expect(page.locator('#first canvas')).toHaveAttribute('data-view', 'pose-map');

  // The controls: the button pauses (a pause event) and plays again.
  const button = page.locator('#first [part="play-button"]');
  await expect(button).toHaveAttribute('aria-label', 'Pause');
  await button.click();
  await expect(button).toHaveAttribute('aria-label', 'Play');
  expect((await logOf(page)).filter((e) => e.from === 'first' && e.type === 'pause')).toHaveLength(1);
  await button.click();
  await expect.poll(async () => (await logOf(page)).filter((e) => e.from === 'first' && e.type === 'play').length).toBe(2);

  // Playback API on the element.
  const state = await page.locator('#first').evaluate(async (el: HTMLElementTagNameMap['motion-scribe']) => {
    el.pause();
    el.currentTime = 0.5;
    const frame = el.shadowRoot!.querySelector('canvas')!.dataset.frame;
    const file = await el.export('controlnet', { preset: 'controlnet-512' });
    return { paused: el.paused, time: el.currentTime, frame, total: el.totalTime, file: file.name, size: file.size, type: file.type };
  });
  expect(state).toMatchObject({ paused: true, time: 0.5, frame: '10', total: 2, type: 'application/zip' });
  expect(state.size).toBeGreaterThan(100);
  const files = await page.locator('#first').evaluate(async (el: HTMLElementTagNameMap['motion-scribe']) => {
    const json = await el.export('motion-json');
    const png = await el.export('png-frames', { preset: 'animatediff', frames: 4 });
    const webm = await el.export('webm', { preset: 'controlnet-512', frames: 8 });
    const head = async (f: File, n: number) => Array.from(new Uint8Array(await f.slice(0, n).arrayBuffer()));
    return {
      json: JSON.parse(await json.text()),
      png: { name: png.name, size: png.size, head: await head(png, 2) },
      webm: { name: webm.name, type: webm.type, size: webm.size, head: await head(webm, 4) },
    };
  });
  expect(files.webm).toMatchObject({ name: 'motionscribe-7_controlnet-512_512x512.webm', type: 'video/webm', head: [0x1a, 0x45, 0xdf, 0xa3] }); // EBML
  expect(files.webm.size).toBeGreaterThan(1000);
  expect(files.json).toMatchObject({ format: 'motionscribe.motion', fps: 20, caption: 'a person bows',
    provenance: { source: 'generated', prompt: 'a person bows', seed: 7, generator: { id: 'masked_joint2d' }, bundle: { id: 'fixtures' } } });
  expect(files.json.frames).toHaveLength(40);
  expect(files.png.name).toBe('motionscribe-7_animatediff_512x512_frames.zip');
  expect(files.png.head).toEqual([0x50, 0x4b]); // "PK"
  expect(files.png.size).toBeGreaterThan(1000);

  // The embed: generated on its own, told its events to this page, and is drawn.
  const frame = await embedFrame(page, app);
  await expectDrawn(page.frameLocator('#embed').locator('motion-scribe canvas'));
  await expect.poll(() => page.evaluate(() => (window as unknown as { embedMessages: { origin: string; data: { event?: string } }[] })
    .embedMessages.filter((m) => m.data?.event === 'generated').map((m) => m.origin))).toEqual([app]);

  // Its API over postMessage, answered to this page's origin.
  const reply = await page.evaluate(async (app) => {
    const target = (document.getElementById('embed') as HTMLIFrameElement).contentWindow!;
    return new Promise<{ origin: string; data: { id: number; result?: { prompt: string; frameCount: number; seed: number }; error?: unknown } }>((resolve) => {
      window.addEventListener('message', function onReply(e) {
        if (e.data?.id !== 41) return;
        window.removeEventListener('message', onReply);
        resolve({ origin: e.origin, data: e.data });
      });
      target.postMessage({ source: 'motion-scribe', id: 41, method: 'generate', args: [{ prompt: 'a person sits down', seed: 5, seconds: 1 }] }, app);
    });
  }, app);
  expect(reply.origin).toBe(app);
  expect(reply.data.error).toBeUndefined();
  expect(reply.data.result).toMatchObject({ prompt: 'a person sits down', seed: 5 });
  expect(reply.data.result!.frameCount).toBeGreaterThan(0);
  expect((await embedState(frame)).prompt).toBe('a person sits down');
  const exported = await page.evaluate(async (app) => {
    const target = (document.getElementById('embed') as HTMLIFrameElement).contentWindow!;
    return new Promise<{ name: string; doc: { caption: string } }>((resolve) => {
      window.addEventListener('message', async function onReply(e) {
        if (e.data?.id !== 44) return;
        window.removeEventListener('message', onReply);
        const file = e.data.result as File;
        resolve({ name: file.name, doc: JSON.parse(await file.text()) });
      });
      target.postMessage({ source: 'motion-scribe', id: 44, method: 'export', args: ['motion-json'] }, app);
    });
  }, app);
  expect(exported).toMatchObject({ name: 'motionscribe-5.motion.json', doc: { caption: 'a person sits down' } });

  // A frame of an allowed origin that is not the embed's parent is ignored.
  const sibling = page.frames().find((f) => f.url().endsWith('/sibling.html'))!;
  await sibling.evaluate((app) => {
    const embed = [...Array(parent.frames.length).keys()].map((i) => parent.frames[i]).find((w) => w !== window)!;
    embed.postMessage({ source: 'motion-scribe', id: 42, method: 'setTimeScale', args: [0.25] }, app);
    embed.postMessage({ source: 'motion-scribe', id: 43, method: 'generate', args: [{ prompt: 'from a sibling frame' }] }, app);
  }, app);
  await page.waitForTimeout(3_000);
  expect(await embedState(frame)).toMatchObject({ prompt: 'a person sits down', timeScale: 1 });
});

test('the embed ignores messages from an origin its allow-origins does not list', async ({ page, baseURL }) => {
  const { app, site, otherSite } = origins(baseURL);
  // The same page on another origin (localhost, not 127.0.0.1) whose embed allows only the 127.0.0.1 one.
  await page.goto(`${otherSite}/host.html?allow=${encodeURIComponent(site)}`);
  const frame = await embedFrame(page, app);
  expect((await embedState(frame)).prompt).toBe('a person jumps');
  await page.evaluate((app) => {
    const target = (document.getElementById('embed') as HTMLIFrameElement).contentWindow!;
    target.postMessage({ source: 'motion-scribe', id: 1, method: 'setTimeScale', args: [0.25] }, app);
    target.postMessage({ source: 'motion-scribe', id: 2, method: 'generate', args: [{ prompt: 'not allowed' }] }, app);
  }, app);
  await page.waitForTimeout(3_000);
  expect(await embedState(frame)).toMatchObject({ prompt: 'a person jumps', timeScale: 1 });
  // Nothing was told to this origin either: the embed posts only to the origins it allows.
  const messages = await page.evaluate(() => (window as unknown as { embedMessages: unknown[] }).embedMessages.length);
  expect(messages).toBe(0);
});

test('two elements share one worker, one engine and one download of each model file', async ({ page, baseURL }) => {
  const { app, site } = origins(baseURL);
  const requests: string[] = [];
  // Whole-file downloads only: the engine also checks sizes (HEAD) and transformers.js probes files (Range GET).
  page.context().on('request', (r) => {
    if (r.method() === 'GET' && !r.headers().range) requests.push(r.url());
  });
  await page.goto(`${site}/pair.html`);
  await page.waitForFunction(() => [...document.querySelectorAll('motion-scribe')].every((el) => el.motion !== null), null, { timeout: 120_000 });
  // The manifest and the ONNX models (transformers.js reads the text tokenizer's small JSON files more than once
  // within one engine's load, a metadata read before the read, so they are not counted).
  const models = requests.filter((u) => u.startsWith(`${app}/models/fixtures/`) && /(\.onnx|manifest\.json)$/.test(u));
  const onnx = models.filter((u) => u.endsWith('.onnx'));
  expect(onnx.length).toBeGreaterThanOrEqual(3);
  const counts = new Map<string, number>();
  for (const u of models) counts.set(u, (counts.get(u) ?? 0) + 1);
  expect([...counts].filter(([, n]) => n !== 1)).toEqual([]);
  expect(requests.filter((u) => /\/widget\/assets\/engine\.worker-[^/]+\.js$/.test(u))).toHaveLength(1);
  expect(requests.filter((u) => u.endsWith('/ort/ort-wasm-simd-threaded.wasm'))).toHaveLength(1);
});

test('loading="lazy": no model bytes until the element nears the viewport', async ({ page, baseURL }) => {
  const { app, site } = origins(baseURL);
  const requests: string[] = [];
  page.context().on('request', (r) => requests.push(r.url()));
  await page.goto(`${site}/lazy.html`);
  await page.waitForTimeout(2_000);
  expect(requests.filter((u) => u.startsWith(`${app}/models/`))).toEqual([]);
  await expect(page.locator('motion-scribe [part="status"]')).toHaveText('Waiting to load the models');
  // The poster stands in until the first motion is drawn.
  const poster = page.locator('motion-scribe [part="poster"]');
  await expect(poster).toBeVisible();
  await poster.scrollIntoViewIfNeeded();
  await expect(poster).toHaveAttribute('src', `${site}/poster.svg`);
  await page.waitForFunction(() => document.querySelector('motion-scribe')!.motion !== null, null, { timeout: 120_000 });
  expect(requests.some((u) => u.startsWith(`${app}/models/fixtures/`))).toBe(true);
  await expect(poster).toBeHidden();
  await expectDrawn(page.locator('motion-scribe canvas'));
});

test('on a cross-origin isolated page (the app\'s demo page) the engine runs on more than one thread, without the one-thread note', async ({ page }) => {
  const consoleLines: string[] = [];
  page.on('console', (m) => consoleLines.push(m.text()));
  // Recorded from before the page's own scripts run, so no event can come before the listener.
  await page.addInitScript(() => {
    const log: { type: string; detail: unknown }[] = [];
    (window as unknown as { widgetLog: typeof log }).widgetLog = log;
    for (const type of ['load', 'error']) {
      document.addEventListener(type, (e) => {
        if ((e.target as Element).localName === 'motion-scribe') log.push({ type, detail: (e as CustomEvent).detail });
      }, true);
    }
  });
  await page.goto('/widget-demo.html?models=fixtures');
  expect(await page.evaluate(() => crossOriginIsolated)).toBe(true);
  const first = page.locator('motion-scribe').first();
  const readLog = () => page.evaluate(() => (window as unknown as { widgetLog: { type: string; detail: { threads?: number } }[] }).widgetLog);
  await expect.poll(async () => {
    const log = await readLog();
    const failed = log.find((e) => e.type === 'error');
    if (failed) throw new Error(JSON.stringify(failed.detail));
    return log.some((e) => e.type === 'load');
  }, { timeout: 120_000 }).toBe(true);
  const loaded = (await readLog()).find((e) => e.type === 'load')!.detail as { threads: number };
  const cores = await page.evaluate(() => navigator.hardwareConcurrency);
  expect(loaded.threads).toBe(Math.min(4, cores));
  await page.waitForFunction(() => document.querySelector('motion-scribe')!.motion !== null, null, { timeout: 120_000 });
  await expectDrawn(first.locator('canvas'));
  expect(consoleLines.filter((l) => l.includes('not cross-origin isolated'))).toEqual([]);
});

test('what goes wrong is shown in the element and sent as a typed error event (never a blank box); properties reflect; the version is package.json\'s', async ({ page, baseURL }) => {
  const { site } = origins(baseURL);
  await page.goto(`${site}/errors.html`);
  const errorOf = (id: string) => page.locator(`#${id} [part="error"]`);
  await expect(errorOf('no-bundle')).toContainText('There is no model bundle "no-such-bundle" in models/index.json (available: "fixtures", "bandai")');
  await expect(errorOf('bad-seed')).toHaveText('seed must be a whole number, got "1.5"');
  await expect(errorOf('no-generator')).toContainText('This model bundle has no generator "diffusion"');
  // An empty prompt, asked for through the API: the promise rejects and the element says why.
  const rejected = await page.locator('#idle').evaluate((el: HTMLElementTagNameMap['motion-scribe']) => el.generate({ prompt: '  ' }).then(() => null, (e: Error) => e.message));
  expect(rejected).toBe('Type a description of the motion first.');
  await expect(errorOf('idle')).toHaveText('Type a description of the motion first.');

  const log = await logOf(page);
  // One error event each, with its type.
  const typesOf = (id: string) => log.filter((e) => e.from === id).map((e) => e.detail.type);
  expect(['no-bundle', 'bad-seed', 'no-generator', 'idle'].map(typesOf)).toEqual([['manifest'], ['attribute'], ['request'], ['text']]);
  for (const id of ['no-bundle', 'bad-seed', 'no-generator', 'idle']) await expect(errorOf(id)).toBeVisible();
  // Properties mirror the attributes in kebab-case, and refuse what the attribute would.
  const reflected = await page.locator('#idle').evaluate((el: HTMLElementTagNameMap['motion-scribe']) => {
    el.timeScale = 2;
    el.loop = true;
    el.view = 'pose-map';
    const set = { timeScale: el.getAttribute('time-scale'), loop: el.getAttribute('loop'), view: el.getAttribute('view') };
    el.loop = false;
    el.setAttribute('wasm-base', '/ort/');
    let refused = '';
    try { el.seed = 1.5; } catch (e) { refused = (e as Error).message; }
    return { set, loopAfter: el.hasAttribute('loop'), wasmBase: el.wasmBase, refused, seed: el.getAttribute('seed') };
  });
  expect(reflected).toEqual({ set: { timeScale: '2', loop: '', view: 'pose-map' }, loopAfter: false, wasmBase: '/ort/',
    refused: 'seed must be a whole number, got "1.5"', seed: null });
  // The semver version of package.json, on the class and in every file's banner.
  const { version } = JSON.parse(readFileSync('package.json', 'utf8')) as { version: string };
  expect(await page.evaluate(() => (customElements.get('motion-scribe') as unknown as { version: string }).version)).toBe(version);
  const banner = await page.evaluate(async (url) => (await (await fetch(url)).text()).split('\n')[0], `${origins(baseURL).app}/widget/motion-scribe.js`);
  expect(banner).toBe(`/*! motion-scribe ${version} | MotionScribe widget | docs/widget.md */`);
  // A corrected attribute takes its message away.
  await page.locator('#bad-seed').evaluate((el) => el.setAttribute('seed', '2'));
  await expect(errorOf('bad-seed')).toBeHidden();
});

test('on a cross-origin isolated third-party page the widget runs on several threads too', async ({ page, baseURL }) => {
  const { site } = origins(baseURL);
  const consoleLines: string[] = [];
  page.on('console', (m) => consoleLines.push(m.text()));
  await page.addInitScript(() => {
    const log: { type: string; detail: unknown }[] = [];
    (window as unknown as { widgetLog: typeof log }).widgetLog = log;
    for (const type of ['load', 'generated', 'error']) {
      document.addEventListener(type, (e) => {
        if ((e.target as Element).localName === 'motion-scribe') log.push({ type, detail: (e as CustomEvent).detail });
      }, true);
    }
  });
  await page.goto(`${site}/isolated.html`);
  expect(await page.evaluate(() => crossOriginIsolated)).toBe(true);
  const readLog = () => page.evaluate(() => (window as unknown as { widgetLog: { type: string; detail: { threads?: number } }[] }).widgetLog);
  await expect.poll(async () => {
    const log = await readLog();
    const failed = log.find((e) => e.type === 'error');
    if (failed) throw new Error(JSON.stringify(failed.detail));
    return log.some((e) => e.type === 'generated');
  }, { timeout: 120_000 }).toBe(true);
  const cores = await page.evaluate(() => navigator.hardwareConcurrency);
  expect((await readLog()).find((e) => e.type === 'load')!.detail.threads).toBe(Math.min(4, cores));
  await expectDrawn(page.locator('motion-scribe canvas'));
  expect(consoleLines.filter((l) => l.includes('not cross-origin isolated'))).toEqual([]);
});
