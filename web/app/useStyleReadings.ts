// What the generator reads for each chain prompt with a style-menu style, asked of the engine (Engine.reads, by
// the rule generate and chain condition on), once per prompt and style, a pause after typing as UnderstoodAs has.
import { useEffect, useRef, useState } from 'react';
import type { EngineClient } from '../worker/client';
import { DEBOUNCE_MS } from './UnderstoodAs';

const keyOf = (style: string, text: string) => `${style}\n${text}`;

/**
 * The engine's reading of a prompt in `texts` with `style`: undefined until it answers (or with no style picked),
 * null when it has none (no understanding file, an unknown style, a prompt the encoder refuses).
 */
export function useStyleReadings(client: EngineClient | null, texts: readonly string[], style: string): (text: string) => string | null | undefined {
  const asked = useRef(new Set<string>());
  const [readings, setReadings] = useState<ReadonlyMap<string, string | null>>(new Map());
  const wanted = texts.join('\n');
  useEffect(() => {
    if (!client || style === '') return;
    const missing = texts.filter((text) => !asked.current.has(keyOf(style, text)));
    if (missing.length === 0) return;
    const timer = setTimeout(() => {
      for (const text of missing) {
        const key = keyOf(style, text);
        asked.current.add(key);
        client.reads(text, style).catch(() => null).then((reading) => setReadings((m) => new Map(m).set(key, reading)));
      }
    }, DEBOUNCE_MS);
    return () => clearTimeout(timer);
  }, [client, style, wanted]);
  return (text) => (style === '' ? undefined : readings.get(keyOf(style, text)));
}
