/// <reference lib="webworker" />
// The engine in a module worker, so model loading and inference never block the page.
import { ManifestError } from '../contracts/manifest';
import { GenerateRequestError, TextInputError } from '../engine/api';
import { Engine } from '../engine/engine';
import { cacheStorageFileCache, LoadError } from '../engine/loader';
import { measurePhase, timed } from '../engine/phases';
import { ModelLoadError, availableExecutionProvider, maxThreadCount } from '../engine/session';
import { throttleProgress } from './progress';
import type { ErrorKind, WorkerRequest, WorkerResponse } from './protocol';

declare const self: DedicatedWorkerGlobalScope;
// From the worker's creation until its modules (ORT's and transformers.js's JavaScript among them) have run.
measurePhase('worker start', 0);

const wasmPaths = new URL(`${import.meta.env.BASE_URL}ort/`, self.location.origin).href;
const PROGRESS_INTERVAL_MS = 50;
let engine: Engine | null = null;

function post(message: WorkerResponse, transfer: Transferable[] = []): void {
  self.postMessage(message, transfer);
}

function kindOf(err: unknown): ErrorKind {
  if (err instanceof ManifestError) return 'manifest';
  if (err instanceof LoadError) return 'file';
  if (err instanceof ModelLoadError) return 'model';
  if (err instanceof TextInputError) return 'text';
  if (err instanceof GenerateRequestError) return 'request';
  return 'runtime';
}

async function handle(msg: WorkerRequest): Promise<void> {
  const progress = throttleProgress((p) => post({ type: 'progress', id: msg.id, progress: p }), PROGRESS_INTERVAL_MS);
  if (msg.type === 'load') {
    const most = maxThreadCount();
    const threads = Math.min(msg.threads ?? most, most);
    // Bundle files are kept for the next visit on the bundle's own site only, not in the storage of a page embedding the widget.
    const cache = new URL(msg.manifestUrl).origin === self.location.origin ? cacheStorageFileCache() : null;
    const { provider, note } = await availableExecutionProvider(msg.executionProvider ?? 'wasm');
    const loaded = await Engine.load(msg.manifestUrl, {
      runtime: { wasmPaths: msg.wasmPaths ?? wasmPaths, numThreads: threads, executionProvider: provider },
      onProgress: progress, cache, generator: msg.generator,
    });
    engine = loaded;
    post({ type: 'loaded', id: msg.id, manifest: loaded.manifest, threads, executionProvider: provider, ...(note ? { note } : {}) });
    return;
  }
  if (!engine) throw new GenerateRequestError('No model bundle is loaded');
  if (msg.type === 'understand') {
    post({ type: 'understood', id: msg.id, result: await engine.understand(msg.text) });
    return;
  }
  if (msg.type === 'reads') {
    post({ type: 'reading', id: msg.id, result: await engine.reads(msg.text, msg.style) });
    return;
  }
  if (msg.type === 'reconstruct') {
    const result = await engine.reconstruct(msg.request);
    // `original` may share the request's buffer (no trimming needed): transfer each buffer once.
    const buffers = new Set([result.original.buffer, result.motion.buffer, result.tokens.buffer] as ArrayBuffer[]);
    post({ type: 'reconstructed', id: msg.id, result }, [...buffers]);
    return;
  }
  const result = msg.type === 'chain' ? await engine.chain(msg.request, progress) : await engine.generate(msg.request, progress);
  post({ type: 'generated', id: msg.id, result }, [result.frames.buffer as ArrayBuffer, result.tokens.buffer as ArrayBuffer]);
}

// Requests run one at a time: ORT sessions are not re-entrant.
let queue: Promise<void> = Promise.resolve();
self.onmessage = (event: MessageEvent<WorkerRequest>) => {
  const msg = event.data;
  queue = queue.then(() => timed(`request ${msg.type}`, () => handle(msg)).catch((err: unknown) => {
    const message = err instanceof Error ? err.message : String(err);
    post({ type: 'error', id: msg.id, error: { kind: kindOf(err), message } });
  }));
};
