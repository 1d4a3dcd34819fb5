// Long sessions (issue #21 item 7): 200 generations in one page, alternating the bundle's generators, each with
// a new prompt and seed. Every 10 generations the page and the engine worker are garbage-collected and measured
// through the DevTools protocol: V8 heap in use, ArrayBuffer backing stores, the elements in the document, and (in
// the warm-up and end blocks) the page's JavaScript objects from a heap snapshot; after warm-up and at the end the
// browser also measures each realm whole (measureUserAgentSpecificMemory), the engine worker's with its WebAssembly
// memory, which holds ORT's sessions and tensors (ORT's thread workers share that memory; their own JS heaps, nested
// a level deeper, are not measured apart). The test fails when any figure but the two that include the page's
// compiled code has grown by more than 10% from after warm-up (generations 20-40) to the end (180-200). Latency is
// recorded per block of 20, not asserted (speed is a benchmark's job): WRITE_RESULTS=1 writes it with the
// memory to export/results/long_session.json and docs/results/long_session.md (scripts/lib/long-session-table.mjs).
// MODELS=bandai WRITE_RESULTS=1 runs the same against the shipped bundle (a benchmark, not CI).
import { readFileSync, writeFileSync, existsSync } from 'node:fs';
import os from 'node:os';
import { expect, test, type CDPSession, type Page } from '@playwright/test';
import { longSessionTable } from '../scripts/lib/long-session-table.mjs';

const MODELS = process.env.MODELS ?? 'fixtures';
const GENERATIONS = Number(process.env.GENERATIONS ?? 200);
const EVERY = 10;
const WARM = [20, 40];
const END = [GENERATIONS - 20, GENERATIONS];
const ALLOWED_GROWTH = 0.1;
/** The browser's measurement of the page's realm: its V8 heap with compiled code, so recorded, as that heap is. */
const PAGE_ALL = 'page, all (measureUserAgentSpecificMemory, with compiled code)';
const STATUS = /Generated (.+?) in (\d+) ms \(text (\d+), tokens (\d+), decode (\d+)\)/;
const PROMPTS = ['a person walks forward', 'a person waves with the right hand', 'a person jumps', 'a person bows',
  'a person turns around', 'a person runs in a circle', 'a person kicks with the left leg', 'a person sits down'];

test.skip(!Number.isInteger(GENERATIONS) || GENERATIONS < 60 || GENERATIONS % EVERY !== 0, 'GENERATIONS must be a multiple of 10, at least 60');

interface HeapUsage { usedSize: number; totalSize: number; backingStorageSize: number }

/** Sends DevTools commands to the page's workers: auto-attached (non-flat) sessions, reached through the page's session. */
class WorkerTargets {
  private next = 1;
  private readonly pending = new Map<number, { resolve: (v: unknown) => void; reject: (e: Error) => void }>();
  readonly workers = new Map<string, { sessionId: string; title: string; url: string }>();

  constructor(private readonly cdp: CDPSession) {
    cdp.on('Target.attachedToTarget', (e) => {
      if (e.targetInfo.type === 'worker') this.workers.set(e.sessionId, { sessionId: e.sessionId, title: e.targetInfo.title, url: e.targetInfo.url });
    });
    cdp.on('Target.detachedFromTarget', (e) => { if (e.sessionId) this.workers.delete(e.sessionId); });
    cdp.on('Target.receivedMessageFromTarget', (e) => {
      const message = JSON.parse(e.message) as { id?: number; result?: unknown; error?: { message: string } };
      const waiting = message.id === undefined ? undefined : this.pending.get(message.id);
      if (!waiting) return;
      this.pending.delete(message.id!);
      if (message.error) waiting.reject(new Error(message.error.message));
      else waiting.resolve(message.result);
    });
  }

  start() {
    return this.cdp.send('Target.setAutoAttach', { autoAttach: true, waitForDebuggerOnStart: false, flatten: false });
  }

  send<T>(sessionId: string, method: string, params: object = {}): Promise<T> {
    const id = this.next++;
    return new Promise<T>((resolve, reject) => {
      this.pending.set(id, { resolve: resolve as (v: unknown) => void, reject });
      this.cdp.send('Target.sendMessageToTarget', { sessionId, message: JSON.stringify({ id, method, params }) }).catch(reject);
    });
  }
}

interface Sample {
  generation: number;
  page: HeapUsage & { jsObjects?: number; nodes: number; nodesWithDetached: number; listeners: number };
  workers: Record<string, HeapUsage>;
}

/**
 * The browser's own measurement of the page's memory (performance.measureUserAgentSpecificMemory, which needs the
 * cross-origin isolation the app has): bytes per realm, the engine worker's including its WebAssembly memory, where
 * ORT keeps its sessions' weights and native tensors (a SharedArrayBuffer under threads, which the heap usage's
 * backing stores leave out). Chromium 156 answers 60 s later, every time (neither forced collections nor the
 * ForceEagerMeasureMemory switches, as blink or base feature, bring that forward), so the two calls idle 2 min.
 */
async function userAgentMemory(page: Page): Promise<{ page: number; engineWorker: number }> {
  const result = await page.evaluate(() => (performance as unknown as { measureUserAgentSpecificMemory(): Promise<{ breakdown: { bytes: number; attribution: { scope: string; url: string }[] }[] }> })
    .measureUserAgentSpecificMemory());
  const sum = (test: (a: { scope: string; url: string }) => boolean) =>
    result.breakdown.filter((b) => b.attribution.some(test)).reduce((n, b) => n + b.bytes, 0);
  return { page: sum((a) => a.scope === 'Window'), engineWorker: sum((a) => a.scope === 'DedicatedWorkerGlobalScope' && /engine\.worker/.test(a.url)) };
}

/**
 * The page's JavaScript objects, from a heap snapshot: the self sizes of every object, string, array, closure and
 * number, without V8's compiled code (which keeps growing as more functions get optimised) and without the
 * browser's native objects (performance-timeline entries, the editing undo stack, DevTools' network buffers).
 */
async function jsObjectBytes(cdp: CDPSession): Promise<number> {
  await cdp.send('HeapProfiler.collectGarbage');
  const chunks: string[] = [];
  const onChunk = (e: { chunk: string }) => chunks.push(e.chunk);
  cdp.on('HeapProfiler.addHeapSnapshotChunk', onChunk);
  await cdp.send('HeapProfiler.takeHeapSnapshot', { reportProgress: false });
  cdp.off('HeapProfiler.addHeapSnapshotChunk', onChunk);
  const snapshot = JSON.parse(chunks.join('')) as { snapshot: { meta: { node_fields: string[]; node_types: [string[]] } }; nodes: number[] };
  const fields = snapshot.snapshot.meta.node_fields;
  const types = snapshot.snapshot.meta.node_types[0];
  const typeAt = fields.indexOf('type'), sizeAt = fields.indexOf('self_size');
  const skipped = new Set(['code', 'native', 'hidden', 'synthetic']);
  let bytes = 0;
  for (let i = 0; i < snapshot.nodes.length; i += fields.length) {
    if (!skipped.has(types[snapshot.nodes[i + typeAt]])) bytes += snapshot.nodes[i + sizeAt];
  }
  return bytes;
}

async function measure(cdp: CDPSession, targets: WorkerTargets, generation: number, pageNodes: () => Promise<number>): Promise<Sample> {
  const workers: Record<string, HeapUsage> = {};
  // Twice: a worker's collection can free what keeps the page's objects alive (message ports), and back.
  for (let round = 0; round < 2; round++) {
    await cdp.send('HeapProfiler.collectGarbage');
    for (const w of targets.workers.values()) await targets.send(w.sessionId, 'HeapProfiler.collectGarbage');
  }
  const page = await cdp.send('Runtime.getHeapUsage') as unknown as HeapUsage;
  const metrics = Object.fromEntries((await cdp.send('Performance.getMetrics')).metrics.map((m) => [m.name, m.value]));
  const names = new Map<string, number>();
  for (const w of targets.workers.values()) {
    const usage = await targets.send<HeapUsage>(w.sessionId, 'Runtime.getHeapUsage');
    // ORT's thread workers are nameless and alike: numbered in the order they were attached.
    const base = w.title && w.title !== w.url ? w.title : `worker ${new URL(w.url).pathname.split('/').pop()}`;
    const n = names.get(base) ?? 0;
    names.set(base, n + 1);
    workers[n ? `${base} #${n + 1}` : base] = { usedSize: usage.usedSize, totalSize: usage.totalSize, backingStorageSize: usage.backingStorageSize };
  }
  return {
    generation,
    // Nodes in the document; Blink's Nodes counter also holds detached ones, of which its editing undo stack keeps
    // one per prompt typed into the text field (up to its 1000 steps), so it is recorded, not compared.
    page: { usedSize: page.usedSize, totalSize: page.totalSize, backingStorageSize: page.backingStorageSize, nodes: await pageNodes(), nodesWithDetached: metrics.Nodes, listeners: metrics.JSEventListeners },
    workers,
  };
}

function median(values: number[]): number {
  const sorted = [...values].sort((a, b) => a - b);
  const mid = Math.floor(sorted.length / 2);
  return sorted.length % 2 ? sorted[mid] : (sorted[mid - 1] + sorted[mid]) / 2;
}

async function generateOnce(page: Page, i: number, generators: string[]) {
  const before = await page.getByTestId('generated').getAttribute('data-digest').catch(() => null);
  await page.getByLabel('Generator').selectOption(generators[i % generators.length]);
  await page.getByRole('spinbutton', { name: 'Seed' }).fill(String(1000 + i));
  await page.getByLabel('Describe a motion').fill(`${PROMPTS[i % PROMPTS.length]} (${i})`);
  await page.getByRole('button', { name: 'Generate' }).click();
  let text = '';
  await expect.poll(async () => {
    if (await page.getByTestId('error').isVisible()) throw new Error(`Generation ${i} failed: ${await page.getByTestId('error').textContent()}`);
    text = (await page.getByTestId('status').textContent()) ?? '';
    return STATUS.test(text) && (await page.getByTestId('generated').getAttribute('data-digest')) !== before;
  }, { timeout: 120_000, intervals: [20, 50, 100] }).toBe(true);
  const m = STATUS.exec(text)!;
  return { generator: generators[i % generators.length], total_ms: +m[2], text_ms: +m[3], tokens_ms: +m[4], decode_ms: +m[5] };
}

test(`${GENERATIONS} generations in one page: page and worker memory steady after warm-up`, async ({ page }) => {
  test.setTimeout(120_000 + GENERATIONS * 6_000);
  const cdp = await page.context().newCDPSession(page);
  await cdp.send('Performance.enable');
  const targets = new WorkerTargets(cdp);
  await page.goto(`/?models=${MODELS}`);
  const ready = page.getByTestId('status').filter({ hasText: 'Ready' });
  await expect(ready.or(page.getByTestId('error'))).toBeVisible({ timeout: 180_000 });
  await expect(ready).toBeVisible();
  await targets.start();
  await expect.poll(() => targets.workers.size).toBeGreaterThan(0);
  const manifest = await (await page.request.get(`/models/${MODELS}/manifest.json`)).json() as { generators: { id: string }[] };
  const generators = manifest.generators.map((g) => g.id);

  // A fixed 4 s for every generation: set once, the form keeps it across generations and generator switches.
  await page.getByRole('radio', { name: 'fixed', exact: true }).check();
  await page.getByLabel('Seconds').fill('4');
  const runs = [];
  const samples: Sample[] = [];
  const loadBefore = os.loadavg()[0];
  const userAgent: Record<string, { page: number; engineWorker: number }> = {};
  for (let i = 1; i <= GENERATIONS; i++) {
    runs.push(await generateOnce(page, i, generators));
    if (i % EVERY === 0) {
      const sample = await measure(cdp, targets, i, () => page.evaluate(() => document.querySelectorAll('*').length));
      if ((i >= WARM[0] && i <= WARM[1]) || i >= END[0]) sample.page.jsObjects = await jsObjectBytes(cdp);
      samples.push(sample);
    }
    if (i === WARM[1] || i === END[1]) userAgent[i] = await userAgentMemory(page);
  }

  const inBlock = ([from, to]: number[]) => samples.filter((s) => s.generation >= from && s.generation <= to);
  // The page's V8 heap in use is recorded, not compared: it includes compiled code, which grows with the JIT's
  // warm-up for longer than the warm-up here (a heap snapshot diff of generations 40 and 120: +0.6 MB of code
  // objects, no growth of the app's objects); its JavaScript objects stand for it.
  const recordedOnly = new Set(['page JS heap (V8, with compiled code)', PAGE_ALL]);
  const series: Record<string, (s: Sample) => number | undefined> = {
    'page JS heap (V8, with compiled code)': (s) => s.page.usedSize,
    'page JS objects (heap snapshot)': (s) => s.page.jsObjects,
    'page ArrayBuffers': (s) => s.page.backingStorageSize,
    'page DOM elements in the document': (s) => s.page.nodes,
  };
  for (const name of Object.keys(samples.at(-1)!.workers)) {
    series[`${name} JS heap`] = (s) => s.workers[name]?.usedSize;
    series[`${name} ArrayBuffers`] = (s) => s.workers[name]?.backingStorageSize;
  }
  const memory = Object.entries(series).map(([what, read]) => {
    const warm = median(inBlock(WARM).map(read).filter((v): v is number => v !== undefined));
    const end = median(inBlock(END).map(read).filter((v): v is number => v !== undefined));
    return { what, unit: what.startsWith('page DOM') ? 'elements' : 'bytes', warm, end, growth: end / warm - 1, asserted: !recordedOnly.has(what) };
  });
  for (const [what, key] of [[PAGE_ALL, 'page'], ['engine worker, all with WebAssembly memory (measureUserAgentSpecificMemory)', 'engineWorker']] as const) {
    const warm = userAgent[WARM[1]][key], end = userAgent[END[1]][key];
    memory.push({ what, unit: 'bytes', warm, end, growth: end / warm - 1, asserted: !recordedOnly.has(what) });
  }
  const blocks = [];
  for (let from = 1; from <= GENERATIONS; from += 20) {
    const block = runs.slice(from - 1, from + 19);
    blocks.push({
      generations: [from, from + block.length - 1],
      by_generator: Object.fromEntries(generators.map((g) => {
        const mine = block.filter((r) => r.generator === g);
        return [g, { runs: mine.length, median_total_ms: median(mine.map((r) => r.total_ms)), median_tokens_ms: median(mine.map((r) => r.tokens_ms)) }];
      })),
    });
  }
  console.log(memory.map((m) => `${m.what}: ${m.warm} -> ${m.end} ${m.unit} (${(m.growth * 100).toFixed(1)}%)`).join('\n'));

  if (process.env.WRITE_RESULTS) {
    const file = 'export/results/long_session.json';
    const all = existsSync(file) ? JSON.parse(readFileSync(file, 'utf8')) : { runs: {} };
    all.runs[MODELS] = {
      bundle: MODELS, generations: GENERATIONS, generators, seconds: 4, chromium: page.context().browser()?.version(),
      isolated: await page.evaluate(() => crossOriginIsolated), measured_at: new Date().toISOString(),
      host: { cpus: os.cpus().length, load_1min_before: loadBefore, load_1min_after: os.loadavg()[0] },
      allowed_growth: ALLOWED_GROWTH, warm_up: WARM, end: END, memory, blocks, samples,
    };
    all.runs = Object.fromEntries(Object.entries(all.runs).sort(([a], [b]) => (a === 'fixtures' ? -1 : b === 'fixtures' ? 1 : a.localeCompare(b))));
    writeFileSync(file, `${JSON.stringify(all, null, 1)}\n`);
    writeFileSync('docs/results/long_session.md', longSessionTable(all));
  }
  expect(memory.find((m) => m.what.startsWith('engine worker, all'))!.warm, 'the engine worker is measured with its WebAssembly memory').toBeGreaterThan(1e6);
  for (const m of memory.filter((r) => r.asserted)) expect(m.growth, `${m.what}: ${m.warm} ${m.unit} after warm-up, ${m.end} at the end`).toBeLessThanOrEqual(ALLOWED_GROWTH);
});
