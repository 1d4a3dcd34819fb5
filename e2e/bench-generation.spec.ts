// Browser speed benchmark (opt-in: BENCH=1 [MODELS=bandai] npx playwright test e2e/bench-generation.spec.ts,
// or `npm run bench:browser`). For every generator of the bundle it times token generation for
// export/configs/browser_budgets.json's duration with the generator's default sampling, as the app runs it
// (Web Worker, WASM, cross-origin isolated), and writes export/results/browser_speed.json (or BENCH_OUT, with
// BENCH_LABEL naming what was measured: a baseline checkout, say). BENCH_THREADS=1,2 measures each ONNX
// Runtime thread count in turn (the page's ?threads=); unset, the app's default.
import { readFileSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import { expect, test, type Page } from '@playwright/test';

test.skip(!process.env.BENCH, 'set BENCH=1 to run the browser speed benchmark');

const config = JSON.parse(readFileSync('export/configs/browser_budgets.json', 'utf8')) as { seconds: number; runs: number };
const models = process.env.MODELS ?? 'bandai';
const STATUS = /Generated (.+?) in (\d+) ms \(text (\d+), tokens (\d+), decode (\d+)\)/;

/**
 * A fixed arithmetic workload timed in the page (median of 5, ms): this machine's CPU speed drifts by half
 * between minutes, so the results file records it before and after, to read the generators' times against.
 */
async function speedProbe(page: Page): Promise<number> {
  return page.evaluate(() => {
    const a = new Float32Array(1 << 16).map((_, i) => (i % 7) * 0.1);
    const times: number[] = [];
    let sink = 0;
    for (let r = 0; r < 5; r++) {
      const t = performance.now();
      for (let k = 0; k < 300; k++) for (let i = 0; i < a.length; i++) sink += a[i] * a[(i + k) & 0xffff];
      times.push(performance.now() - t);
    }
    if (!Number.isFinite(sink)) throw new Error('speed probe overflowed');
    return times.sort((x, y) => x - y)[2];
  });
}

function median(values: number[]): number {
  const sorted = [...values].sort((a, b) => a - b);
  const mid = Math.floor(sorted.length / 2);
  return sorted.length % 2 ? sorted[mid] : (sorted[mid - 1] + sorted[mid]) / 2;
}

const threadCounts: (number | undefined)[] = process.env.BENCH_THREADS ? process.env.BENCH_THREADS.split(',').map(Number) : [undefined];
if (threadCounts.some((n) => n !== undefined && !(Number.isInteger(n) && n >= 1))) {
  throw new Error(`BENCH_THREADS must list whole numbers >= 1, such as 1,2; got "${process.env.BENCH_THREADS}"`);
}

test('generation time per generator in the browser', async ({ page }) => {
  test.setTimeout(300_000 * threadCounts.length);
  const loadBefore = os.loadavg()[0];
  const manifest = await (await page.request.get(`/models/${models}/manifest.json`)).json();
  const rows = [];
  let browser = {};
  let probeBefore: number | null = null;
  for (const asked of threadCounts) {
    await page.goto(`/?models=${models}${asked ? `&threads=${asked}` : ''}`);
    await expect(page.getByTestId('status').filter({ hasText: 'Ready' })).toBeVisible({ timeout: 120_000 });
    browser = await page.evaluate(() => ({ isolated: globalThis.crossOriginIsolated, cores: navigator.hardwareConcurrency }));
    const shown = /(\d+) threads?\)/.exec((await page.getByLabel('Model bundle').textContent()) ?? '');
    const threads = shown ? Number(shown[1]) : null;
    if (asked) expect(threads, `the page runs ${asked} threads`).toBe(asked);
    probeBefore ??= await speedProbe(page);
    rows.push(...await measure(page, manifest, threads));
  }
  const result = {
    label: process.env.BENCH_LABEL ?? 'this checkout', bundle: models, seconds: config.seconds, browser, chromium: page.context().browser()?.version(),
    host: {
      cpus: os.cpus().length, load_1min_before: loadBefore, load_1min_after: os.loadavg()[0],
      speed_probe_ms_before: probeBefore, speed_probe_ms_after: await speedProbe(page),
    },
    measured_at: new Date().toISOString(), rows,
  };
  writeFileSync(process.env.BENCH_OUT ?? 'export/results/browser_speed.json', `${JSON.stringify(result, null, 1)}\n`);
  expect(rows.length).toBe(manifest.generators.length * threadCounts.length);
});

async function measure(page: Page, manifest: { generators: { id: string; kind: string; defaults: Record<string, number> }[] }, threads: number | null) {
  const rows = [];
  for (const gen of manifest.generators) {
    await page.getByLabel('Generator').selectOption(gen.id);
    await page.getByRole('radio').nth(1).check();
    await page.getByLabel('Seconds').fill(String(config.seconds));
    await page.getByLabel('Describe a motion').fill('a person walks forward happily');
    const runs: { tokens_ms: number; text_ms: number; decode_ms: number; total_ms: number }[] = [];
    for (let i = 0; i <= config.runs; i++) {         // run 0 warms the sessions up and is not counted
      await page.getByLabel('Seed').fill(String(100 + i));
      const before = await page.getByTestId('status').textContent();
      await page.getByRole('button', { name: 'Generate' }).click();
      let text = '';
      await expect.poll(async () => {
        if (await page.getByTestId('error').isVisible()) throw new Error(`Generation failed: ${await page.getByTestId('error').textContent()}`);
        text = (await page.getByTestId('status').textContent()) ?? '';
        return text !== before && STATUS.test(text);
      }, { timeout: 120_000 }).toBe(true);
      const m = STATUS.exec(text)!;
      if (i > 0) runs.push({ total_ms: +m[2], text_ms: +m[3], tokens_ms: +m[4], decode_ms: +m[5] });
      await page.getByLabel('Describe a motion').fill(`a person walks forward happily ${i}`);  // a new prompt: no cache hit
    }
    rows.push({
      generator: gen.id, kind: gen.kind, threads, defaults: gen.defaults, runs,
      median_tokens_ms: median(runs.map((r) => r.tokens_ms)), median_total_ms: median(runs.map((r) => r.total_ms)),
    });
  }
  return rows;
}
