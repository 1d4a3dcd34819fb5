// Reading what a skeleton canvas shows, for e2e assertions.
import type { Locator } from '@playwright/test';

export interface CanvasSnapshot {
  /** Pixels that are not (near) black. */
  lit: number;
  /** Distinct saturated colours among lit pixels, quantised (OpenPose limbs/joints each have their own). */
  colours: number;
  /**
   * Raw RGBA bytes, one UTF-16 code unit per byte, to compare two snapshots: a string crosses from the page
   * to the test in milliseconds, where the same bytes as a number array take seconds at this canvas size.
   */
  data: string;
}


export async function snapshotCanvas(canvas: Locator): Promise<CanvasSnapshot> {
  return canvas.evaluate((el) => {
    const c = el as HTMLCanvasElement;
    const { data } = c.getContext('2d')!.getImageData(0, 0, c.width, c.height);
    let lit = 0;
    const colours = new Set<number>();
    for (let i = 0; i < data.length; i += 4) {
      const r = data[i], g = data[i + 1], b = data[i + 2];
      if (r + g + b <= 60) continue;
      lit += 1;
      if (Math.max(r, g, b) > 200) colours.add(((r >> 5) << 6) | ((g >> 5) << 3) | (b >> 5));
    }
    const parts: string[] = [];   // in chunks, under the argument-count limit
    for (let i = 0; i < data.length; i += 8192) parts.push(String.fromCharCode(...data.subarray(i, i + 8192)));
    return { lit, colours: colours.size, data: parts.join('') };
  });
}

export function differingPixels(a: Pick<CanvasSnapshot, 'data'>, b: Pick<CanvasSnapshot, 'data'>): number {
  let n = 0;
  for (let i = 0; i < a.data.length; i += 4) {
    if (a.data.charCodeAt(i) !== b.data.charCodeAt(i) || a.data.charCodeAt(i + 1) !== b.data.charCodeAt(i + 1)
      || a.data.charCodeAt(i + 2) !== b.data.charCodeAt(i + 2)) n += 1;
  }
  return n;
}

/**
 * The canvas's pixels now and again once its `data-frame` has moved at least `frames` on (or after
 * `timeoutMs`), and how many pixels differ. Both readings are taken inside one page evaluate, so the seconds a
 * snapshot takes to reach the test under load cannot line them up on the same frame of the loop.
 */
export async function pixelsChangedWhilePlaying(canvas: Locator, frames = 5, timeoutMs = 5_000) {
  return canvas.evaluate(async (el, { frames, timeoutMs }) => {
    const c = el as HTMLCanvasElement;
    const read = () => c.getContext('2d')!.getImageData(0, 0, c.width, c.height).data;
    const at = () => Number(c.getAttribute('data-frame'));
    const from = at();
    const before = read();
    const started = performance.now();
    while (Math.abs(at() - from) < frames && performance.now() - started < timeoutMs) {
      await new Promise((resolve) => requestAnimationFrame(resolve));
    }
    await new Promise((resolve) => setTimeout(resolve, 50));   // React draws in an effect after the commit
    const after = read();
    let differing = 0;   // counted here: the raw bytes of two readings would take seconds to reach the test
    for (let i = 0; i < after.length; i += 4) {
      if (before[i] !== after[i] || before[i + 1] !== after[i + 1] || before[i + 2] !== after[i + 2]) differing += 1;
    }
    return { from, to: at(), differing };
  }, { frames, timeoutMs });
}
