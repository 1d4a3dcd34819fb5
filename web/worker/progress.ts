// Progress from the worker to the page, thinned: the page re-renders on every message, and 49 AR steps in
// ~150 ms would otherwise cost the page (and the cores ORT shares with it) a render every 3 ms.
import type { GenerateProgress, LoadProgress } from '../engine/api';

type Progress = LoadProgress | GenerateProgress;

/**
 * Forwards the first and last message of each stage (and each file) and, between them, at most one message
 * per `intervalMs`.
 */
export function throttleProgress(forward: (p: Progress) => void, intervalMs: number, now: () => number = () => performance.now()) {
  let lastKey = '';
  let lastSent = -Infinity;
  return (p: Progress): void => {
    const key = `${p.stage}:${'file' in p ? (p.file ?? '') : ''}`;
    const t = now();
    if (key !== lastKey || p.done >= p.total || t - lastSent >= intervalMs) {
      lastKey = key;
      lastSent = t;
      forward(p);
    }
  };
}
