// The engine worker's lifetime and the bundle chosen by the page URL.
import { useEffect, useRef, useState } from 'react';
import { measurePhase } from '../engine/phases';
import { EngineClient, type Loaded } from '../worker/client';
import { resolveBundle } from './bundles';
import { registerServiceWorker } from './serviceWorker';
import { parseShareUrl } from './shareUrl';
import { requestedExecutionProvider, requestedThreads } from './runtimeChoice';
import { describeError } from './errors';

export type BundleState =
  | { state: 'loading'; message: string }
  | ({ state: 'ready' } & Loaded)
  | { state: 'failed'; message: string };

export function useEngine(search: string): { client: EngineClient | null; bundle: BundleState } {
  const [client, setClient] = useState<EngineClient | null>(null);
  const [bundle, setBundle] = useState<BundleState>({ state: 'loading', message: 'Finding the model bundle…' });
  const started = useRef(false);

  useEffect(() => {
    if (started.current) return; // React's dev double-invoke must not start two workers
    started.current = true;
    // The service worker registers after the first motion, so its precaching takes nothing from a first visit's downloads.
    measurePhase('page start', 0);
    const engine = new EngineClient({ onGenerated: registerServiceWorker });
    setClient(engine);
    (async () => {
      try {
        const threads = requestedThreads(search);
        const executionProvider = requestedExecutionProvider(search);
        const resolving = performance.now();
        const entry = await resolveBundle(search);
        measurePhase('resolve bundle', resolving);
        const loading = performance.now();
        setBundle({ state: 'loading', message: `Loading ${entry.title}…` });
        // A link's generator loads with the bundle, so its first motion waits for no other.
        const loaded = await engine.load(entry.manifestUrl, (p) => {
          if (p.stage === 'file' && p.file) setBundle({ state: 'loading', message: `Loading ${entry.title}: ${p.file}…` });
        }, { threads, executionProvider, generator: parseShareUrl(search).values.generator });
        measurePhase('engine load', loading);
        setBundle({ state: 'ready', ...loaded });
      } catch (err) {
        setBundle({ state: 'failed', message: describeError(err, 'load') });
      }
    })();
  }, [search]);

  return { client, bundle };
}
