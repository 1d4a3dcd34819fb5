// First use (issue #20 item 3) on the production build. Always: a first visit fetches no bundle file that the
// first generation does not need (the chosen generator with its text and length graphs, its tokenizer's decoder,
// the text encoder and its tokenizer files), none twice, and makes no HEAD request. With BENCH=1 (`npm run
// bench:first-use`): cold start with an empty cache (navigation to ready, to the first finished motion, bytes and
// requests before it, per file), then a second visit and an offline reload in the same browser profile, written
// to export/results/first_use.json (or FIRST_USE_OUT, with BENCH_LABEL naming what was measured) for
// scripts/first-use-table.mjs. MODELS picks the bundle (bandai), BENCH_RUNS the number of fresh profiles (3).
// FIRST_USE_BASELINE_URL (the origin of another build served the same way, BENCH_BASELINE_LABEL naming it) measures
// that build too, run for run in turn with this one, into export/results/first_use_baseline.json: this host's speed
// drifts between minutes, so the two are compared within one run.
import { readFileSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { expect, test, type Browser, type BrowserContext, type Page, type Request } from '@playwright/test';
import { speedProbe } from '../scripts/bench-probe.mjs';
import { markStatus, marksOf, PROMPT, readyAndGenerate, type Marks } from './visitTiming';

interface BundleManifest {
  text_encoder: { tokenizer_dir: string; onnx: { file: string } };
  tokenizers: { id: string; encoder: { file: string }; decoder: { file: string } }[];
  generators: { id: string; tokenizer: string; onnx: { file: string }; text_onnx?: { file: string }; length_estimator?: { file: string } }[];
  understanding?: { file: string };
}

const readManifest = (bundle: string): BundleManifest => JSON.parse(readFileSync(`public/models/${bundle}/manifest.json`, 'utf8'));

/**
 * The site paths the first generation with `generatorId` needs: the bundle list and manifest, the text encoder and
 * its tokenizer files, the generator's graphs, its tokenizer's decoder, and the understanding file (the result's
 * "Understood as") where the bundle has one.
 */
function neededPaths(bundle: string, m: BundleManifest, generatorId: string): string[] {
  const at = (file: string) => new URL(file, `http://x/models/${bundle}/`).pathname;
  const g = m.generators.find((x) => x.id === generatorId)!;
  const dir = m.text_encoder.tokenizer_dir.replace(/\/+$/, '');
  return [
    '/models/index.json', at('manifest.json'), at(m.text_encoder.onnx.file), at(`${dir}/tokenizer.json`), at(`${dir}/tokenizer_config.json`),
    at(g.onnx.file), ...[g.text_onnx, g.length_estimator].filter((f) => f !== undefined).map((f) => at(f.file)),
    at(m.tokenizers.find((t) => t.id === g.tokenizer)!.decoder.file), ...(m.understanding ? [at(m.understanding.file)] : []),
  ];
}

interface Fetched {
  path: string; method: string; status: number | null; type: string;
  /** Bytes over the wire (response body as encoded, plus headers); 0 for one answered by the service worker. */
  bytes: number;
  /** Wall clock (ms since the epoch) when it was sent. */
  sentAt: number;
  fromServiceWorker: boolean; failure?: string;
}

/**
 * Every request of the context (page and its workers), with its transferred size from Playwright's request sizes
 * (Chromium's CDP Network events: encodedDataLength and the header bytes).
 */
function recordFetches(context: BrowserContext) {
  const sent = new Map<Request, number>();
  let pending: Promise<Fetched>[] = [];
  context.on('request', (r) => sent.set(r, Date.now()));
  const finish = (r: Request, failure?: string) => {
    if (!/^https?:/.test(r.url())) return;
    pending.push((async (): Promise<Fetched> => {
      const response = await r.response().catch(() => null);
      const fromServiceWorker = response?.fromServiceWorker() ?? false;
      const sizes = failure || fromServiceWorker ? null : await r.sizes().catch(() => null);
      return {
        path: new URL(r.url()).pathname, method: r.method(), status: response?.status() ?? null, type: r.resourceType(),
        bytes: sizes ? sizes.responseBodySize + sizes.responseHeadersSize : 0, sentAt: sent.get(r) ?? Date.now(), fromServiceWorker,
        ...(failure && { failure }),
      };
    })());
  };
  context.on('requestfinished', (r) => finish(r));
  context.on('requestfailed', (r) => finish(r, r.failure()?.errorText ?? 'failed'));
  return {
    /** What was recorded since the last take, and starts afresh. */
    take: async () => {
      const now = pending;
      pending = [];
      return Promise.all(now);
    },
  };
}

test('a first visit fetches only what the first generation needs, each file once, with no HEAD request', async ({ browser, baseURL }) => {
  const bundle = 'fixtures';
  const manifest = readManifest(bundle);
  const generators = [undefined, manifest.generators[1].id];
  for (const chosen of generators) {
    const context = await browser.newContext({ baseURL });
    const fetches = recordFetches(context);
    await markStatus(context);
    const page = await context.newPage();
    const { firstMotionAt } = await readyAndGenerate(page, `/?models=${bundle}${chosen ? `&gen=${chosen}` : ''}`);
    const before = (await fetches.take()).filter((f) => f.sentAt <= firstMotionAt);
    await context.close();

    const generator = chosen ?? manifest.generators[0].id;
    const needed = neededPaths(bundle, manifest, generator);
    const models = before.filter((f) => f.path.startsWith('/models/'));
    expect(before.filter((f) => f.method !== 'GET').map((f) => `${f.method} ${f.path}`), 'requests other than GET').toEqual([]);
    expect(models.map((f) => f.path).filter((p) => !needed.includes(p)), `bundle files fetched before the first ${generator} motion that it does not need`).toEqual([]);
    expect(needed.filter((p) => !models.some((f) => f.path === p)), `files the first ${generator} motion needs`).toEqual([]);
    const twice = models.map((f) => f.path).filter((p, i, all) => all.indexOf(p) !== i);
    expect(twice, 'bundle files fetched more than once').toEqual([]);
  }
});

test('after a first visit the app opens, and generates, offline', async ({ browser, baseURL }) => {
  const context = await browser.newContext({ baseURL });
  await markStatus(context);
  const page = await context.newPage();
  await readyAndGenerate(page, '/?models=fixtures');
  await page.evaluate(async () => {
    await navigator.serviceWorker.ready;
    // clients.claim() hands this page to the new worker: wait for that, so the reload goes through it.
    if (!navigator.serviceWorker.controller) await new Promise((r) => navigator.serviceWorker.addEventListener('controllerchange', r, { once: true }));
  });
  await context.setOffline(true);
  const offline = await readyAndGenerate(page, '/?models=fixtures');
  expect(offline.firstMotionMs).toBeGreaterThan(offline.readyMs);
  expect(await page.evaluate(() => globalThis.crossOriginIsolated), 'still cross-origin isolated (threads)').toBe(true);
  await context.close();
});

const median = (values: number[]) => {
  const s = [...values].sort((a, b) => a - b);
  return s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2;
};
const sum = (fs: Fetched[]) => fs.reduce((a, f) => a + f.bytes, 0);

/** Bytes and requests per site path, largest first. */
function perFile(fs: Fetched[]) {
  const byPath = new Map<string, { path: string; requests: number; methods: string[]; bytes: number }>();
  for (const f of fs) {
    const row = byPath.get(f.path) ?? { path: f.path, requests: 0, methods: [], bytes: 0 };
    row.requests += 1;
    if (!row.methods.includes(f.method)) row.methods.push(f.method);
    row.bytes += f.bytes;
    byPath.set(f.path, row);
  }
  return [...byPath.values()].sort((a, b) => b.bytes - a.bytes);
}

const network = (fs: Fetched[]) => fs.filter((f) => !f.fromServiceWorker && !f.failure);

/**
 * Transferred bytes per resource from PerformanceResourceTiming (page and engine worker) sent up to `until` (epoch
 * ms), and when the last byte of those sent up to `readyAt` arrived (epoch ms).
 */
async function resourceTimingBytes(page: Page, until: number, readyAt: number): Promise<{ total: number; lastByteAt: number; files: { path: string; bytes: number }[] }> {
  const collect = () => [...performance.getEntriesByType('navigation'), ...performance.getEntriesByType('resource')].map((e) => {
    const r = e as PerformanceResourceTiming;
    return { path: new URL(r.name).pathname, bytes: r.transferSize, sentAt: performance.timeOrigin + r.startTime, doneAt: performance.timeOrigin + r.responseEnd };
  });
  // The engine worker only: ORT's thread workers sit blocked in Atomics.wait and never answer an evaluate.
  const engines = page.workers().filter((w) => w.url().includes('engine.worker'));
  const lists = [await page.evaluate(collect), ...await Promise.all(engines.map((w) => w.evaluate(collect)))];
  const entries = lists.flat().filter((e) => e.sentAt <= until && e.bytes > 0);
  const files = new Map<string, number>();
  for (const e of entries) files.set(e.path, (files.get(e.path) ?? 0) + e.bytes);
  return { total: entries.reduce((a, e) => a + e.bytes, 0), lastByteAt: Math.max(...entries.filter((e) => e.sentAt <= readyAt).map((e) => e.doneAt)), files: [...files].map(([path, bytes]) => ({ path, bytes })).sort((a, b) => b.bytes - a.bytes) };
}

/** One fresh browser profile: a cold first visit, a second visit once the first is done, and an offline reload. */
async function measureRun(browser: Browser, baseURL: string | undefined, bundle: string) {
  const context = await browser.newContext({ baseURL });
  const fetches = recordFetches(context);
  await markStatus(context);
  const page = await context.newPage();
  const url = `/?models=${bundle}`;
  const cold = await readyAndGenerate(page, url);
  const coldAll = await fetches.take();
  const beforeMotion = coldAll.filter((f) => f.sentAt <= cold.firstMotionAt);
  const timing = await resourceTimingBytes(page, cold.firstMotionAt, cold.origin + cold.readyMs);
  const browserInfo = await page.evaluate(() => ({ isolated: globalThis.crossOriginIsolated, cores: navigator.hardwareConcurrency }));
  const probe = await page.evaluate(speedProbe);
  // A user comes back later: by then the service worker (if any: it registers after the first motion) has
  // installed and the caches are written.
  const serviceWorker = await page.evaluate(() => Promise.race([
    navigator.serviceWorker.ready.then(() => true), new Promise<boolean>((r) => setTimeout(() => r(false), 15_000)),
  ]));
  await page.waitForTimeout(1000);
  const afterFirstVisit = await fetches.take();
  await page.close();

  const again = await context.newPage();
  const second = await readyAndGenerate(again, url);
  const secondAll = await fetches.take();

  let offline: { ready: boolean; generated: boolean; readyMs?: number; firstMotionMs?: number; error?: string };
  await context.setOffline(true);
  try {
    const o = await readyAndGenerate(again, url);
    offline = { ready: true, generated: true, readyMs: o.readyMs, firstMotionMs: o.firstMotionMs };
  } catch (err) {
    const marks = await marksOf(again).catch(() => ({} as Marks));
    offline = { ready: marks.ready !== undefined, generated: false, error: (err as Error).message.split('\n')[0] };
  }
  const offlineAll = await fetches.take();
  await context.close();

  const coldNet = network(beforeMotion);
  return {
    browserInfo, probe,
    run: {
      cold: {
        ready_ms: cold.readyMs, first_motion_ms: cold.firstMotionMs, last_byte_before_ready_ms: timing.lastByteAt - cold.origin,
        requests_before_first_motion: beforeMotion.length, head_requests: coldAll.filter((f) => f.method === 'HEAD').length,
        bytes_before_first_motion: sum(coldNet), files_before_first_motion: perFile(coldNet),
        bytes_before_first_motion_resource_timing: timing.total, files_before_first_motion_resource_timing: timing.files,
        bytes_whole_first_visit: sum(network([...coldAll, ...afterFirstVisit])), requests_whole_first_visit: coldAll.length + afterFirstVisit.length,
        service_worker: serviceWorker,
      },
      second_visit: {
        ready_ms: second.readyMs, first_motion_ms: second.firstMotionMs, requests: secondAll.length,
        requests_over_network: network(secondAll).length, bytes: sum(network(secondAll)), files: perFile(network(secondAll)),
      },
      offline: { ...offline, requests: offlineAll.length, failed_requests: offlineAll.filter((f) => f.failure).map((f) => f.path) },
    },
  };
}

test('first use: cold start, second visit and offline reload (BENCH=1)', async ({ browser, baseURL }) => {
  test.skip(!process.env.BENCH, 'set BENCH=1 to measure first use (npm run bench:first-use)');
  const runsWanted = Number(process.env.BENCH_RUNS ?? 3);
  test.setTimeout(240_000 * runsWanted);
  const bundle = process.env.MODELS ?? 'bandai';
  const manifest = readManifest(bundle);
  const budgets = JSON.parse(readFileSync('export/configs/first_use_budgets.json', 'utf8'));
  const baselineURL = process.env.FIRST_USE_BASELINE_URL;
  const loadBefore = os.loadavg()[0];
  const measured: Awaited<ReturnType<typeof measureRun>>[] = [];
  const baselineMeasured: typeof measured = [];
  for (let i = 0; i < runsWanted; i++) {
    measured.push(await measureRun(browser, baseURL, bundle));
    if (baselineURL) baselineMeasured.push(await measureRun(browser, baselineURL, bundle));
  }
  const host = { cpus: os.cpus().length, load_1min_before: loadBefore, load_1min_after: os.loadavg()[0] };
  const measuredAt = new Date().toISOString();
  const write = (out: string, label: string, m: typeof measured) => {
    const result = summarise(m, { label, bundle, generator: manifest.generators[0].id, chromium: browser.version(), budgets, host, measuredAt });
    writeFileSync(out, `${JSON.stringify(result, null, 1)}\n`);
    console.log(`wrote ${path.relative('.', out)}: ${JSON.stringify(result.summary)}`);
  };
  write(process.env.FIRST_USE_OUT ?? 'export/results/first_use.json', process.env.BENCH_LABEL ?? 'this checkout', measured);
  if (baselineURL) write('export/results/first_use_baseline.json', process.env.BENCH_BASELINE_LABEL ?? baselineURL, baselineMeasured);
  expect(measured.length).toBe(runsWanted);
});

/** The results file for one build's runs. */
function summarise(measured: Awaited<ReturnType<typeof measureRun>>[], about: {
  label: string; bundle: string; generator: string; chromium: string; budgets: unknown;
  host: { cpus: number; load_1min_before: number; load_1min_after: number }; measuredAt: string;
}) {
  const runs = measured.map((m) => m.run);
  const pick = (f: (r: (typeof runs)[number]) => number | undefined) => {
    const values = runs.map(f).filter((v): v is number => v !== undefined);
    return values.length ? { median: median(values), min: Math.min(...values), max: Math.max(...values) } : null;
  };
  return {
    label: about.label, bundle: about.bundle, generator: about.generator, prompt: PROMPT, runs_count: runs.length,
    chromium: about.chromium, browser: measured[0].browserInfo, budgets: about.budgets,
    host: { ...about.host, speed_probe_ms: measured.map((m) => m.probe) },
    measured_at: about.measuredAt,
    summary: {
      cold_ready_ms: pick((r) => r.cold.ready_ms), cold_first_motion_ms: pick((r) => r.cold.first_motion_ms),
      cold_last_byte_ms: pick((r) => r.cold.last_byte_before_ready_ms),
      bytes_before_first_motion: pick((r) => r.cold.bytes_before_first_motion),
      bytes_before_first_motion_resource_timing: pick((r) => r.cold.bytes_before_first_motion_resource_timing),
      requests_before_first_motion: pick((r) => r.cold.requests_before_first_motion),
      head_requests: pick((r) => r.cold.head_requests), second_visit_ready_ms: pick((r) => r.second_visit.ready_ms),
      second_visit_bytes: pick((r) => r.second_visit.bytes), offline_ready_ms: pick((r) => r.offline.readyMs),
      offline_generated: runs.every((r) => r.offline.generated),
    },
    runs,
  };
}
