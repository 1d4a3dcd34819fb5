// The engine worker's lifetime and the bundle chosen by the page URL. The worker starts, and the bundle starts
// loading, before React first renders (main.tsx calls startEngine): the worker's own start (its modules, ORT's and
// transformers.js's among them) then runs beside the page's render instead of after it.
import { useEffect, useState } from 'react';
import type { Manifest } from '../contracts/manifest';
import { measurePhase } from '../engine/phases';
import { EngineClient } from '../worker/client';
import { resolveBundle } from './bundles';
import { registerServiceWorker } from './serviceWorker';
import { parseShareUrl } from './shareUrl';
import { requestedThreads } from './threads';
import { describeError } from './errors';

export type BundleState =
  | { state: 'loading'; message: string }
  | { state: 'ready'; manifest: Manifest; threads: number }
  | { state: 'failed'; message: string };

interface Started { client: EngineClient; state: BundleState; listeners: Set<(state: BundleState) => void> }

let started: Started | null = null;

/** Creates the engine worker and starts loading the bundle `search` names, once per page (later calls get the first). */
export function startEngine(search: string): Started {
  if (started) return started;
  measurePhase('page start', 0);
  // The service worker registers after the first motion, so its precaching takes nothing from a first visit's downloads.
  const client = new EngineClient({ onGenerated: registerServiceWorker });
  const s: Started = { client, state: { state: 'loading', message: 'Finding the model bundle…' }, listeners: new Set() };
  const set = (state: BundleState) => {
    s.state = state;
    for (const listener of s.listeners) listener(state);
  };
  (async () => {
    try {
      const threads = requestedThreads(search);
      const resolving = performance.now();
      const entry = await resolveBundle(search);
      measurePhase('resolve bundle', resolving);
      set({ state: 'loading', message: `Loading ${entry.title}…` });
      const loading = performance.now();
      // A link's generator loads with the bundle, so its first motion waits for no other.
      const loaded = await client.load(entry.manifestUrl, (p) => {
        if (p.stage === 'file' && p.file) set({ state: 'loading', message: `Loading ${entry.title}: ${p.file}…` });
      }, threads, undefined, parseShareUrl(search).values.generator);
      measurePhase('engine load', loading);
      set({ state: 'ready', manifest: loaded.manifest, threads: loaded.threads });
    } catch (err) {
      set({ state: 'failed', message: describeError(err, 'load') });
    }
  })();
  return (started = s);
}

export function useEngine(search: string): { client: EngineClient; bundle: BundleState } {
  const [engine] = useState(() => startEngine(search));
  const [bundle, setBundle] = useState<BundleState>(engine.state);
  useEffect(() => {
    engine.listeners.add(setBundle);
    setBundle(engine.state); // what changed before this subscribed
    return () => { engine.listeners.delete(setBundle); };
  }, [engine]);
  return { client: engine.client, bundle };
}
