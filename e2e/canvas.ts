// Reading what a skeleton canvas shows, for e2e assertions.
import type { Locator } from '@playwright/test';

export interface CanvasSnapshot {
  /** Pixels that are not (near) black. */
  lit: number;
  /** Distinct saturated colours among lit pixels, quantised (OpenPose limbs/joints each have their own). */
  colours: number;
  /** Raw RGBA bytes, to compare two snapshots. */
  data: number[];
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
    return { lit, colours: colours.size, data: Array.from(data) };
  });
}

export function differingPixels(a: Pick<CanvasSnapshot, 'data'>, b: Pick<CanvasSnapshot, 'data'>): number {
  let n = 0;
  for (let i = 0; i < a.data.length; i += 4) {
    if (a.data[i] !== b.data[i] || a.data[i + 1] !== b.data[i + 1] || a.data[i + 2] !== b.data[i + 2]) n += 1;
  }
  return n;
}

/**
 * The canvas's pixels now and again once its `data-frame` has moved at least `frames` on (or after
 * `timeoutMs`), and how many differ. Both readings are taken inside one page evaluate, so the seconds a
 * snapshot takes to reach the test under load cannot line them up on the same frame of the loop.
 */
export async function pixelsChangedWhilePlaying(canvas: Locator, frames = 5, timeoutMs = 5_000) {
  const { from, to, before, after } = await canvas.evaluate(async (el, { frames, timeoutMs }) => {
    const c = el as HTMLCanvasElement;
    const read = () => Array.from(c.getContext('2d')!.getImageData(0, 0, c.width, c.height).data);
    const at = () => Number(c.getAttribute('data-frame'));
    const from = at();
    const before = read();
    const started = performance.now();
    while (Math.abs(at() - from) < frames && performance.now() - started < timeoutMs) {
      await new Promise((resolve) => requestAnimationFrame(resolve));
    }
    await new Promise((resolve) => setTimeout(resolve, 50));   // React draws in an effect after the commit
    return { from, to: at(), before, after: read() };
  }, { frames, timeoutMs });
  return { from, to, differing: differingPixels({ data: before }, { data: after }) };
}
