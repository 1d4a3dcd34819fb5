// Where a visit's time goes (issue #20 item 3: a second visit ready in <= 1 s), BENCH=1 only: in fresh browser
// profiles, a cold visit that generates once, then (the service worker installed) a second and a third visit, each
// generating too. For each it prints navigation to Ready and to the first finished motion, and every loading phase
// the engine measured (web/engine/phases.ts: `motionscribe:*` User Timing measures in the page and the engine
// worker, and the worker's fetches of ORT's WASM files), as start and duration in ms since navigation. MODELS picks
// the bundle (bandai), BENCH_RUNS the number of profiles (3), VISIT_PHASES_OUT a JSON file to write them to.
// VISIT_BASELINE_URL (the origin of another build served the same way, or several, comma-separated, with
// BENCH_BASELINE_LABEL naming them alike) is measured too, run for run in turn.
import { writeFileSync } from 'node:fs';
import os from 'node:os';
import { expect, test, type Browser, type Page } from '@playwright/test';
import { speedProbe } from '../scripts/bench-probe.mjs';
import { markStatus, readyAndGenerate } from './visitTiming';

interface Phase { name: string; where: 'page' | 'worker'; start: number; duration: number }

/** The page's and engine worker's phases, in ms since the page's navigation started. */
async function phasesOf(page: Page): Promise<Phase[]> {
  const collect = () => ({
    origin: performance.timeOrigin,
    entries: [
      ...performance.getEntriesByType('measure').filter((e) => e.name.startsWith('motionscribe:'))
        .map((e) => ({ name: e.name.slice('motionscribe:'.length), start: e.startTime, duration: e.duration })),
      ...performance.getEntriesByType('resource').filter((e) => /\/(ort|assets)\/[^/]+$/.test(e.name))
        .map((e) => ({ name: `fetch ${new URL(e.name).pathname.replace(/-[\w-]{8}\.js$/, '.js')}`, start: e.startTime, duration: e.duration })),
      ...(performance.getEntriesByType('navigation') as PerformanceNavigationTiming[]).flatMap((e) => [
        { name: 'document', start: 0, duration: e.responseEnd },
        { name: 'DOMContentLoaded', start: 0, duration: e.domContentLoadedEventEnd },
      ]),
    ],
  });
  const pageSide = await page.evaluate(collect);
  // The engine worker only: ORT's thread workers sit blocked in Atomics.wait and never answer an evaluate.
  const engines = page.workers().filter((w) => w.url().includes('engine.worker'));
  const workerSides = await Promise.all(engines.map((w) => w.evaluate(collect)));
  const shift = (side: typeof pageSide, where: Phase['where']) => side.entries.map((e) => ({
    name: e.name, where, start: e.start + side.origin - pageSide.origin, duration: e.duration,
  }));
  return [...shift(pageSide, 'page'), ...workerSides.flatMap((s) => shift(s, 'worker'))].sort((a, b) => a.start - b.start);
}

interface Visit { readyMs: number; firstMotionMs: number; phases: Phase[] }

async function visit(page: Page, url: string): Promise<Visit> {
  const { readyMs, firstMotionMs } = await readyAndGenerate(page, url);
  return { readyMs, firstMotionMs, phases: await phasesOf(page) };
}

/** One fresh profile: cold, then a second and a third visit (each a new tab) once the service worker is in. */
async function measureRun(browser: Browser, baseURL: string, bundle: string) {
  const context = await browser.newContext({ baseURL });
  await markStatus(context);
  const page = await context.newPage();
  const url = `/?models=${bundle}`;
  const cold = await visit(page, url);
  const probe = await page.evaluate(speedProbe);
  const serviceWorker = await page.evaluate(() => Promise.race([
    navigator.serviceWorker.ready.then(() => true), new Promise<boolean>((r) => setTimeout(() => r(false), 15_000)),
  ]));
  await page.waitForTimeout(1000);
  await page.close();
  const visits: Record<string, Visit> = { cold };
  for (const name of ['second', 'third']) {
    const again = await context.newPage();
    visits[name] = await visit(again, url);
    await again.close();
  }
  await context.close();
  return { probe, serviceWorker, visits };
}

type Run = Awaited<ReturnType<typeof measureRun>>;

const median = (values: number[]) => {
  const s = [...values].sort((a, b) => a - b);
  return s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2;
};
const ms = (v: number) => v.toFixed(0).padStart(6);

/** A table per visit: medians over the runs of ready, first motion, and each phase's start and duration. */
function report(label: string, runs: Run[]): string {
  const lines = [`== ${label}: probe ${runs.map((r) => r.probe.toFixed(1)).join(', ')} ms; service worker ${runs.map((r) => r.serviceWorker).join(', ')}`];
  for (const name of Object.keys(runs[0].visits)) {
    const visits = runs.map((r) => r.visits[name]);
    lines.push(`-- ${name} visit: ready ${visits.map((v) => v.readyMs.toFixed(0)).join(', ')} ms (median ${median(visits.map((v) => v.readyMs)).toFixed(0)}),`
      + ` first motion ${visits.map((v) => v.firstMotionMs.toFixed(0)).join(', ')} ms (median ${median(visits.map((v) => v.firstMotionMs)).toFixed(0)})`);
    lines.push('  start    dur    end  where  phase (median over runs)');
    const keys = [...new Set(visits.flatMap((v) => v.phases.map((p) => `${p.where}|${p.name}`)))];
    const rows = keys.map((key) => {
      const found = visits.map((v) => v.phases.find((p) => `${p.where}|${p.name}` === key)).filter((p) => p !== undefined);
      return { key, start: median(found.map((p) => p.start)), duration: median(found.map((p) => p.duration)), seen: found.length };
    }).sort((a, b) => a.start - b.start);
    for (const r of rows) {
      const [where, phase] = r.key.split('|');
      lines.push(`${ms(r.start)} ${ms(r.duration)} ${ms(r.start + r.duration)}  ${where.padEnd(6)} ${phase}${r.seen < visits.length ? ` (${r.seen} of ${visits.length} runs)` : ''}`);
    }
  }
  return lines.join('\n');
}

test('visit phases: cold, second and third visit, each phase of loading timed (BENCH=1)', async ({ browser, baseURL }) => {
  test.skip(!process.env.BENCH, 'set BENCH=1 to time the phases of a visit');
  const runsWanted = Number(process.env.BENCH_RUNS ?? 3);
  test.setTimeout(240_000 * runsWanted);
  const bundle = process.env.MODELS ?? 'bandai';
  const baselineURL = process.env.VISIT_BASELINE_URL;
  const loadBefore = os.loadavg()[0];
  const measured: Run[] = [];
  // Several baselines: comma-separated origins (and labels).
  const baselineURLs = baselineURL ? baselineURL.split(',') : [];
  const baselineLabels = (process.env.BENCH_BASELINE_LABEL ?? '').split(',');
  const baselines: Run[][] = baselineURLs.map(() => []);
  for (let i = 0; i < runsWanted; i++) {
    for (const [k, url] of baselineURLs.entries()) baselines[k].push(await measureRun(browser, url, bundle));
    measured.push(await measureRun(browser, baseURL!, bundle));
  }
  const host = { cpus: os.cpus().length, load_1min_before: loadBefore, load_1min_after: os.loadavg()[0] };
  console.log(`host: ${JSON.stringify(host)}; chromium ${browser.version()}; bundle ${bundle}`);
  for (const [k, runs] of baselines.entries()) console.log(report(`baseline ${baselineLabels[k] || baselineURLs[k]}`, runs));
  console.log(report(process.env.BENCH_LABEL ?? 'this checkout', measured));
  if (process.env.VISIT_PHASES_OUT) {
    writeFileSync(process.env.VISIT_PHASES_OUT, `${JSON.stringify({ host, bundle, chromium: browser.version(), measured, baselines: baselines.map((runs, k) => ({ url: baselineURLs[k], label: baselineLabels[k], runs })) }, null, 1)}\n`);
  }
  expect(measured.length).toBe(runsWanted);
});
