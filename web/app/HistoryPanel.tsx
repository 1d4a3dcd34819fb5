// This session's generations, newest first: prompt, model, seed and a small still; a click restores one.
import { useEffect, useRef } from 'react';
import { drawFrame } from './drawSkeleton';
import { fitTransform, motionBounds } from './fit';
import type { Motion } from './motion';
import type { Provenance } from '../export/motionJson';
import type { FormValues } from './settings';
import type { EditSource } from './EditPanel';

export interface HistoryEntry {
  id: number;
  prompt: string;
  generatorTitle: string;
  seed: number;
  motion: Motion;
  /** What restoring it puts back: the form as it was, the caption, provenance and share link. */
  values: FormValues;
  summary: string;
  provenance: Provenance;
  shareUrl: string;
  /** A masked generator's result and request, so a restored motion can still be edited. */
  edit?: EditSource;
}

export const MAX_HISTORY = 24;

/** The list with `entry` first, at most MAX_HISTORY long. */
export function withEntry(list: HistoryEntry[], entry: HistoryEntry): HistoryEntry[] {
  return [entry, ...list].slice(0, MAX_HISTORY);
}

function Thumbnail({ motion, size = 56 }: { motion: Motion; size?: number }) {
  const ref = useRef<HTMLCanvasElement>(null);
  useEffect(() => {
    const ctx = ref.current?.getContext('2d');
    const bounds = motionBounds(motion);
    if (!ctx) return;
    const t = bounds ? fitTransform(bounds, size, size, motion.yAxis === 'up') : null;
    drawFrame(ctx, motion, Math.floor(motion.frameCount / 2), t, { limbWidth: 1.5, jointRadius: 1.5, limbAlpha: 0.8 });
  }, [motion, size]);
  return <canvas ref={ref} width={size} height={size} aria-hidden="true" />;
}

export function HistoryPanel({ entries, current, onRestore }: {
  entries: HistoryEntry[]; current: number | null; onRestore: (entry: HistoryEntry) => void;
}) {
  if (entries.length === 0) return null;
  return (
    <section className="history" aria-labelledby="history-title" data-testid="history">
      <h2 id="history-title">History</h2>
      <ul>
        {entries.map((e) => (
          <li key={e.id}>
            <button type="button" onClick={() => onRestore(e)} aria-current={e.id === current ? 'true' : undefined}
              title={`Restore: ${e.prompt}`}>
              <Thumbnail motion={e.motion} />
              <span className="history-text">
                <span className="history-prompt">{e.prompt}</span>
                <span className="muted small">{e.generatorTitle} · seed {e.seed}</span>
              </span>
            </button>
          </li>
        ))}
      </ul>
    </section>
  );
}
