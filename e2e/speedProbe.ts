// The host's CPU speed, timed in a page: the same fixed arithmetic loop as e2e/bench-generation.spec.ts, so a
// results file can say how fast the machine was while it was measured (this one's speed drifts between minutes).
import type { Page } from '@playwright/test';

/** Median of 5 runs of a fixed multiply-add loop over 64 Ki floats, in ms (lower is faster). */
export async function speedProbe(page: Page): Promise<number> {
  return page.evaluate(() => {
    const a = new Float32Array(1 << 16).map((_, i) => (i % 7) * 0.1);
    const times: number[] = [];
    let sink = 0;
    for (let r = 0; r < 5; r++) {
      const t = performance.now();
      for (let k = 0; k < 300; k++) for (let i = 0; i < a.length; i++) sink += a[i] * a[(i + k) & 0xffff];
      times.push(performance.now() - t);
    }
    if (!Number.isFinite(sink)) throw new Error('speed probe overflowed');
    return times.sort((x, y) => x - y)[2];
  });
}
