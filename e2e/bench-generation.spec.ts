// The speed benchmark's browser phase (issue 20; opt-in: `npm run bench:browser` runs it after the native phase,
// motionscribe.bench.native, whose <BENCH_WORK>/native.json holds the plan both phases measure). Production
// build, headless Chromium, WASM, cross-origin isolated, at each thread count of export/configs/browser_budgets.json:
// - every request cell of the plan through the app's own engine worker (the built engine.worker module and its
//   typed protocol, on a bare cross-origin isolated page of the same origin, so nothing else runs beside it):
//   the worker's text / tokens / decode / whole-request timings and the page's round trip, and the renderer's
//   resident memory (peak and current, from /proc);
// - every graph of the plan alone at its request's shapes, the MatMul-only graphs (the MatMul rate) and the
//   tokenizer study's decoders (issue 20 item 5; motionscribe.bench.decoders), in a second worker on the same ONNX Runtime Web build the app bundles (node_modules/onnxruntime-web);
// - the CPU speed probe in the page before and after.
// It writes export/results/browser_speed.json (or BENCH_OUT) with native.json folded in; the table is
// scripts/browser-speed-table.mjs.
import { readdirSync, readFileSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { expect, test, type Browser, type Page } from '@playwright/test';
import { speedProbe } from '../scripts/bench-probe.mjs';
import { spread } from '../scripts/lib/speed-math.mjs';

test.skip(!process.env.BENCH, 'set BENCH=1 to run the speed benchmark (npm run bench:browser)');

interface FeedSpec { dtype: 'int64' | 'float32'; dims: number[]; fill: number | 'randn' | { fill: 'ids'; modulo: number } }
interface Bench { prompt: string; seconds: number[]; threads: number[]; runs: number; min_runs: number; browser_cell_seconds: number }
interface NativeCell { key: string; generator: string; kind: string; seconds: number; iterations: number | null; guidance: number }
interface Native {
  run: string; bundle: string; cells: NativeCell[];
  graphs: Record<string, { file: string; feeds: Record<string, FeedSpec> }>;
  matmul: { name: string; file: string; flops: number; feeds: Record<string, FeedSpec> }[];
  decoder_study: { name: string; file?: string; feeds?: Record<string, FeedSpec> }[];
}

const configured = JSON.parse(readFileSync('export/configs/browser_budgets.json', 'utf8')).bench as Bench;
// BENCH_RUNS=n: a quick development run (n runs a cell); the committed results use the config's counts.
const quick = process.env.BENCH_RUNS ? Number(process.env.BENCH_RUNS) : null;
const bench = quick ? { ...configured, runs: quick, min_runs: Math.min(quick, configured.min_runs) } : configured;
const WORK = process.env.BENCH_WORK ?? path.join(os.tmpdir(), 'motionscribe-bench');
const models = process.env.MODELS ?? 'bandai';
const ISOLATION = { 'Cross-Origin-Opener-Policy': 'same-origin', 'Cross-Origin-Embedder-Policy': 'require-corp' };
const ORT_MODULE = 'node_modules/onnxruntime-web/dist/ort.wasm.min.mjs';   // the "extern wasm" build the app bundles
const GRAPH_CELL_MS = 2000;
const STUDY_ROUNDS = 4;

/**
 * Resident memory (MB) of some renderer processes, sampled every 50 ms from /proc (VmRSS): Chromium resets VmHWM
 * itself, so the peak is the sampled maximum. `mark()` gives the peak since the last mark and the current value.
 */
function memorySampler(pids: number[]) {
  const rss = () => pids.reduce((sum, pid) => {
    try {
      return sum + Number(/VmRSS:\s+(\d+) kB/.exec(readFileSync(`/proc/${pid}/status`, 'utf8'))?.[1] ?? 0) / 1024;
    } catch {
      return sum;   // a renderer that has exited
    }
  }, 0);
  let peak = rss();
  const timer = setInterval(() => { peak = Math.max(peak, rss()); }, 50);
  return {
    mark() {
      const now = rss();
      const out = { peak_mb: Math.max(peak, now), rss_mb: now, processes: pids.length };
      peak = now;
      return out;
    },
    stop: () => clearInterval(timer),
  };
}

async function rendererPids(cdp: Awaited<ReturnType<Browser['newBrowserCDPSession']>>): Promise<number[]> {
  const { processInfo } = await cdp.send('SystemInfo.getProcessInfo') as { processInfo: { type: string; id: number }[] };
  return processInfo.filter((p) => p.type === 'renderer').map((p) => p.id);
}

/** The built engine worker module (vite build's asset), as the app's page starts it. */
function engineWorkerPath(): string {
  const assets = path.join(process.env.E2E_OUT_DIR ?? 'dist-e2e', 'assets');
  const found = readdirSync(assets).filter((f) => /^engine\.worker.*\.js$/.test(f));
  if (found.length !== 1) throw new Error(`expected one engine.worker module in ${assets}, found ${found.length}`);
  return `/assets/${found[0]}`;
}

/** In the page: the app's engine worker driven over its protocol, and a graph-timing worker on the same ORT build. */
function installBench({ workerUrl, ortSource, wasmPaths, threads }: { workerUrl: string; ortSource: string; wasmPaths: string; threads: number }) {
  type Reply = { type: string; id: number; result?: { timings: Record<string, number> }; error?: { message: string }; threads?: number };
  function channel(worker: Worker) {
    let next = 1;
    const pending = new Map<number, { resolve: (m: Reply) => void; reject: (e: Error) => void }>();
    worker.onmessage = (event: MessageEvent<Reply>) => {
      const m = event.data;
      const p = pending.get(m.id);
      if (!p || m.type === 'progress') return;
      pending.delete(m.id);
      if (m.type === 'error') p.reject(new Error(m.error?.message ?? 'worker error'));
      else p.resolve(m);
    };
    worker.onerror = (e) => { for (const p of pending.values()) p.reject(new Error(e.message)); };
    return (msg: object, transfer: Transferable[] = []) => new Promise<Reply>((resolve, reject) => {
      const id = next++;
      pending.set(id, { resolve, reject });
      worker.postMessage({ ...msg, id }, transfer);
    });
  }
  const engine = channel(new Worker(workerUrl, { type: 'module', name: 'motionscribe-engine' }));
  const ortUrl = URL.createObjectURL(new Blob([ortSource], { type: 'text/javascript' }));
  const graphWorkerCode = `
    const ort = await import(${JSON.stringify(ortUrl)});
    ort.env.wasm.wasmPaths = ${JSON.stringify(wasmPaths)};
    ort.env.wasm.numThreads = ${threads};
    ort.env.wasm.proxy = false;
    const sessions = new Map();
    let s = 12345;
    const randn = () => { s = (s * 1103515245 + 12345) % 2147483648; return (s / 2147483648 - 0.5) * 0.35; };
    function feeds(spec) {
      const out = {};
      for (const [name, f] of Object.entries(spec)) {
        const size = f.dims.reduce((a, b) => a * b, 1);
        if (f.dtype === 'int64') {
          const data = new BigInt64Array(size);
          for (let i = 0; i < size; i++) data[i] = BigInt(typeof f.fill === 'object' ? (i * 7) % f.fill.modulo : f.fill);
          out[name] = new ort.Tensor('int64', data, f.dims);
        } else {
          const data = new Float32Array(size);
          for (let i = 0; i < size; i++) data[i] = f.fill === 'randn' ? randn() : f.fill;
          out[name] = new ort.Tensor('float32', data, f.dims);
        }
      }
      return out;
    }
    self.onmessage = async (event) => {
      const { id, key, url, bytes, feedSpec, runs, minRuns, capMs } = event.data;
      try {
        let session = sessions.get(key);
        if (!session) {
          const data = bytes ? new Uint8Array(bytes) : new Uint8Array(await (await fetch(url)).arrayBuffer());
          session = await ort.InferenceSession.create(data, { executionProviders: ['wasm'], graphOptimizationLevel: 'all' });
          sessions.set(key, session);
        }
        const input = feeds(feedSpec);
        await session.run(input);
        const times = [];
        const start = performance.now();
        while (times.length < runs && (times.length < minRuns || performance.now() - start < capMs)) {
          const t = performance.now();
          await session.run(input);
          times.push(performance.now() - t);
        }
        self.postMessage({ type: 'timed', id, result: { times } });
      } catch (err) {
        self.postMessage({ type: 'error', id, error: { message: String(err && err.message || err) } });
      }
    };`;
  const graphs = channel(new Worker(URL.createObjectURL(new Blob([graphWorkerCode], { type: 'text/javascript' })), { type: 'module' }));
  (globalThis as unknown as { bench: object }).bench = {
    load: async (manifestUrl: string) => (await engine({ type: 'load', manifestUrl, threads })).threads,
    /** One request cell: a warm-up, then `runs` requests (fewer, at least minRuns, past capMs). */
    async requests(request: object, runs: number, minRuns: number, capMs: number, firstSeed: number) {
      await engine({ type: 'generate', request: { ...request, seed: firstSeed } });
      const out: Record<string, number>[] = [];
      const start = performance.now();
      while (out.length < runs && (out.length < minRuns || performance.now() - start < capMs)) {
        const t = performance.now();
        const reply = await engine({ type: 'generate', request: { ...request, seed: firstSeed + 1 + out.length } });
        out.push({ ...reply.result!.timings, page_ms: performance.now() - t });
      }
      return out;
    },
    async graph(key: string, source: { url?: string; bytes?: ArrayBuffer }, feedSpec: object, runs: number, minRuns: number, capMs: number) {
      const reply = await graphs({ key, ...source, feedSpec, runs, minRuns, capMs }, source.bytes ? [source.bytes] : []);
      return (reply.result as unknown as { times: number[] }).times;
    },
  };
}

type PageBench = {
  load(manifestUrl: string): Promise<number>;
  requests(request: object, runs: number, minRuns: number, capMs: number, firstSeed: number): Promise<Record<string, number>[]>;
  graph(key: string, source: { url?: string; bytes?: ArrayBuffer }, feedSpec: object, runs: number, minRuns: number, capMs: number): Promise<number[]>;
};

async function requestCells(page: Page, native: Native) {
  const rows = [];
  for (const [i, cell] of native.cells.entries()) {
    const request = { text: bench.prompt, generator: cell.generator, seconds: cell.seconds, guidance: cell.guidance,
      ...(cell.iterations ? { steps: cell.iterations } : {}) };
    const runs = await page.evaluate(([req, runs, minRuns, capMs, seed]) => (globalThis as unknown as { bench: PageBench }).bench
      .requests(req, runs, minRuns, capMs, seed), [request, bench.runs, bench.min_runs, bench.browser_cell_seconds * 1000, 1000 * (i + 1)] as const);
    const stat = (k: string) => spread(runs.map((r) => r[k]));
    rows.push({
      key: cell.key, runs: runs.map((r) => Object.fromEntries(Object.entries(r).map(([k, v]) => [k, Math.round(v * 10) / 10]))),
      text_ms: stat('text_ms'), tokens_ms: stat('generate_ms'), decode_ms: stat('decode_ms'), total_ms: stat('total_ms'), page_ms: stat('page_ms'),
    });
  }
  return rows;
}

async function graphCells(page: Page, native: Native) {
  const graphs: Record<string, ReturnType<typeof spread> & { runs: number }> = {};
  for (const [key, graph] of Object.entries(native.graphs)) {
    const url = new URL(`/models/${models}/${graph.file}`, page.url()).href;
    const times = await page.evaluate(([k, u, f, runs, minRuns, capMs]) => (globalThis as unknown as { bench: PageBench }).bench
      .graph(k, { url: u }, f, runs, minRuns, capMs), [graph.file, url, graph.feeds, bench.runs, bench.min_runs, GRAPH_CELL_MS] as const);
    graphs[key] = { ...spread(times), runs: times.length };
  }
  const matmul = [];
  for (const mm of native.matmul) {
    const times = await workGraph(page, mm.file, mm.feeds);
    const { median } = spread(times);
    matmul.push({ name: mm.name, median_ms: median, gflops: mm.flops / median / 1e6, runs: times.length });
  }
  // The study's decoders are compared with each other, so they take turns in rounds: the host's speed drifts
  // within minutes, and one decoder timed after another would carry the drift as a difference between them.
  const study = (native.decoder_study ?? []).filter((d) => d.file && d.feeds);   // untrained ones have no file
  const studyTimes: Record<string, number[]> = {};
  for (let round = 0; round < STUDY_ROUNDS; round++) {
    for (const d of study) {
      const times = await workGraph(page, d.file!, d.feeds!, Math.ceil(bench.runs / STUDY_ROUNDS),
        Math.ceil(bench.min_runs / STUDY_ROUNDS), GRAPH_CELL_MS / STUDY_ROUNDS);
      (studyTimes[d.name] ??= []).push(...times);
    }
  }
  const studyDecoders = Object.fromEntries(Object.entries(studyTimes).map(([name, times]) => [name, { ...spread(times), runs: times.length }]));
  return { graphs, matmul, study_decoders: studyDecoders, study_rounds: STUDY_ROUNDS };
}

/** A graph the native phase wrote into its work folder (served under /__bench/), timed alone. */
function workGraph(page: Page, file: string, feeds: Record<string, FeedSpec>, runs = bench.runs, minRuns = bench.min_runs,
  capMs = GRAPH_CELL_MS): Promise<number[]> {
  return page.evaluate(async ([name, f, n, min, cap]) => {
    const bytes = await (await fetch(`/__bench/${name}`)).arrayBuffer();
    return (globalThis as unknown as { bench: PageBench }).bench.graph(name, { bytes }, f, n, min, cap);
  }, [file, feeds, runs, minRuns, capMs] as const);
}

test('speed benchmark: requests, graphs and the MatMul rate in the browser', async ({ browser }) => {
  test.setTimeout(1_200_000);
  const native = JSON.parse(readFileSync(path.join(WORK, 'native.json'), 'utf8')) as Native;
  if (process.env.BENCH_RUN && native.run !== process.env.BENCH_RUN) {
    throw new Error(`${WORK}/native.json is from run ${native.run}, not this run (${process.env.BENCH_RUN}): run npm run bench:browser`);
  }
  expect(native.bundle).toBe(models);
  const loadBefore = os.loadavg()[0];
  const cdp = await browser.newBrowserCDPSession();
  const ortSource = readFileSync(ORT_MODULE, 'utf8');
  const perThreads = [];
  const probes: number[] = [];
  let browserInfo = {};
  for (const threads of bench.threads) {
    const before = await rendererPids(cdp);
    const context = await browser.newContext();
    await context.route('**/__bench.html', (route) => route.fulfill({ contentType: 'text/html', headers: ISOLATION, body: '<!doctype html><title>bench</title>' }));
    await context.route('**/__bench/*.onnx', (route) => route.fulfill({
      contentType: 'application/octet-stream', headers: ISOLATION, body: readFileSync(path.join(WORK, path.basename(new URL(route.request().url()).pathname))),
    }));
    const page = await context.newPage();
    await page.goto('/__bench.html');
    browserInfo = await page.evaluate(() => ({ isolated: globalThis.crossOriginIsolated, cores: navigator.hardwareConcurrency }));
    expect(browserInfo).toMatchObject({ isolated: true });
    const pids = (await rendererPids(cdp)).filter((p) => !before.includes(p));
    const memory = memorySampler(pids);
    probes.push(await page.evaluate(speedProbe));
    const origin = new URL(page.url()).origin;
    await page.evaluate(installBench, { workerUrl: `${origin}${engineWorkerPath()}`, ortSource, wasmPaths: `${origin}/ort/`, threads });
    const loaded = await page.evaluate((url) => (globalThis as unknown as { bench: PageBench }).bench.load(url), `${origin}/models/${models}/manifest.json`);
    expect(loaded, `the engine runs ${threads} threads`).toBe(threads);
    const memoryLoaded = memory.mark();
    const requests = await requestCells(page, native);
    const memoryRequests = memory.mark();
    memory.stop();
    const { graphs, matmul, study_decoders, study_rounds } = await graphCells(page, native);
    probes.push(await page.evaluate(speedProbe));
    perThreads.push({ threads, memory: { loaded: memoryLoaded, after_requests: memoryRequests }, requests, graphs, matmul, study_decoders, study_rounds });
    await context.close();
  }
  const result = {
    label: process.env.BENCH_LABEL ?? 'this checkout', run: native.run, bundle: models, chromium: browser.version(), browser: browserInfo,
    measured_at: new Date().toISOString(),
    host: { cpus: os.cpus().length, load_1min_before: loadBefore, load_1min_after: os.loadavg()[0], speed_probe_ms: probes,
      speed_probe_ms_before: probes[0], speed_probe_ms_after: probes[probes.length - 1] },
    bench, browser_runs: perThreads, native,
  };
  writeFileSync(process.env.BENCH_OUT ?? 'export/results/browser_speed.json', `${JSON.stringify(result, null, 1)}\n`);
  expect(perThreads.length).toBe(bench.threads.length);
});
