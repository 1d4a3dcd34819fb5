// One engine per model bundle for the whole page: every <motion-scribe> naming the same manifest shares one
// worker, one loaded engine and so one download of each model file. The worker script lives beside the
// widget (often another site than the page), so it is started from a same-origin blob: module that imports it.
import type { Manifest } from '../contracts/manifest';
import type { LoadProgress } from '../engine/api';
import { EngineClient } from '../worker/client';
import workerUrl from '../worker/engine.worker.ts?worker&url';

export interface LoadedEngine { client: EngineClient; manifest: Manifest; threads: number }

interface Shared { loaded: Promise<LoadedEngine>; listeners: Set<(p: LoadProgress) => void> }

const engines = new Map<string, Shared>();
let toldSingleThread = false;

/** A module worker running `url`, also when `url` is on another origin (which `new Worker(url)` refuses). */
export function startWorker(url: string, name: string): Worker {
  if (new URL(url).origin === globalThis.location.origin) return new Worker(url, { type: 'module', name });
  const code = `import ${JSON.stringify(url)};\nURL.revokeObjectURL(import.meta.url);\n`;
  const blobUrl = URL.createObjectURL(new Blob([code], { type: 'text/javascript' }));
  return new Worker(blobUrl, { type: 'module', name });
}

/** The page's engine for `manifestUrl`, loading it on first use; `onProgress` hears the load if it is still running. */
export function sharedEngine(manifestUrl: string, wasmPaths: string, onProgress: (p: LoadProgress) => void): Promise<LoadedEngine> {
  let shared = engines.get(manifestUrl);
  if (!shared) {
    if (!globalThis.crossOriginIsolated && !toldSingleThread) {
      toldSingleThread = true;
      console.info('motion-scribe: this page is not cross-origin isolated (no COOP/COEP headers), so the models run on one WebAssembly thread.');
    }
    const listeners = new Set<(p: LoadProgress) => void>();
    const client = new EngineClient({ createWorker: () => startWorker(new URL(workerUrl, import.meta.url).href, 'motion-scribe-engine') });
    const loaded = client.load(manifestUrl, (p) => listeners.forEach((l) => l(p)), { wasmPaths })
      .then(({ manifest, threads }) => ({ client, manifest, threads }));
    shared = { loaded, listeners };
    engines.set(manifestUrl, shared);
    // A bundle that failed to load is tried afresh by the next element that asks.
    loaded.catch(() => {
      if (engines.get(manifestUrl) === shared) engines.delete(manifestUrl);
      client.terminate();
    });
    loaded.finally(() => listeners.clear()).catch(() => {});
  }
  shared.listeners.add(onProgress);
  return shared.loaded;
}
