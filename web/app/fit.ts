// Fitting a whole motion into a canvas: one transform for all frames, so travel across the floor shows.
import type { Motion } from './motion';

export interface Bounds { minX: number; minY: number; maxX: number; maxY: number }
export interface Transform { scale: number; offsetX: number; offsetY: number; flipY: boolean }

/** Bounding box of every finite joint in every frame, or null when there is none. */
export function motionBounds(motion: Motion): Bounds | null {
  let minX = Infinity, minY = Infinity, maxX = -Infinity, maxY = -Infinity;
  const f = motion.frames;
  for (let i = 0; i + 1 < f.length; i += 2) {
    const x = f[i], y = f[i + 1];
    if (!Number.isFinite(x) || !Number.isFinite(y)) continue;
    if (x < minX) minX = x;
    if (x > maxX) maxX = x;
    if (y < minY) minY = y;
    if (y > maxY) maxY = y;
  }
  return minX === Infinity ? null : { minX, minY, maxX, maxY };
}

/** Maps motion units to canvas pixels: keeps the aspect ratio, centres, leaves `margin` (fraction) free. */
export function fitTransform(bounds: Bounds, width: number, height: number, flipY: boolean, margin = 0.08): Transform {
  // A motionless point still needs a scale: give a degenerate box a nominal size.
  const w = Math.max(bounds.maxX - bounds.minX, 1e-6);
  const h = Math.max(bounds.maxY - bounds.minY, 1e-6);
  const scale = Math.min((width * (1 - 2 * margin)) / w, (height * (1 - 2 * margin)) / h);
  const cx = (bounds.minX + bounds.maxX) / 2;
  const cy = (bounds.minY + bounds.maxY) / 2;
  return { scale, offsetX: width / 2 - cx * scale, offsetY: flipY ? height / 2 + cy * scale : height / 2 - cy * scale, flipY };
}

export function toCanvas(t: Transform, x: number, y: number): [number, number] {
  return [t.offsetX + x * t.scale, t.flipY ? t.offsetY - y * t.scale : t.offsetY + y * t.scale];
}

/**
 * A canvas's backing-store size for a square displayed at `cssSize` CSS pixels: CSS size x devicePixelRatio
 * (capped at `maxDpr`, so a 3x phone does not draw 9x the pixels), at least 1.
 */
export function backingSize(cssSize: number, devicePixelRatio: number, maxDpr = 2): number {
  const dpr = Number.isFinite(devicePixelRatio) && devicePixelRatio > 0 ? Math.min(maxDpr, devicePixelRatio) : 1;
  return Math.max(1, Math.round(cssSize * dpr));
}
