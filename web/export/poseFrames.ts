// A framed motion's pose maps, one frame at a time, as browser images (ImageData on an OffscreenCanvas).
import { VALUES_PER_FRAME } from '../contracts/skeleton';
import { renderPoseMap, type PoseMapStyle } from '../render/poseMap';
import type { FramedMotion } from './framing';

export function framePoints(framed: FramedMotion, k: number): Float32Array {
  return framed.points.subarray(k * VALUES_PER_FRAME, (k + 1) * VALUES_PER_FRAME);
}

/** A canvas showing pose-map frame `k` of `framed`, redrawn in place on each call (for encoders that read a canvas). */
export function poseCanvas(framed: FramedMotion, style: PoseMapStyle) {
  const canvas = new OffscreenCanvas(framed.width, framed.height);
  const ctx = canvas.getContext('2d');
  if (!ctx) throw new Error('This browser gives no 2D canvas for the export');
  return {
    canvas,
    draw(k: number) {
      const rgba = renderPoseMap(framePoints(framed, k), framed.width, framed.height, style);
      ctx.putImageData(new ImageData(rgba, framed.width, framed.height), 0, 0);
    },
  };
}

/** Lets the page repaint (and a progress line update) between frames of a long export. */
export const nextTask = () => new Promise<void>((resolve) => setTimeout(resolve, 0));
