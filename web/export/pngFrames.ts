// Pose-map frames as PNG files in one zip (the folder-of-images input AnimateDiff, ControlNet batch and
// UniAnimate read). fflate is in the page already (keypoint zips, imports), so it is imported plainly.
import { zipSync } from 'fflate';
import type { PoseMapStyle } from '../render/poseMap';
import type { FramedMotion } from './framing';
import { nextTask, poseCanvas } from './poseFrames';

/** `<stem>_00000.png`, ...: zero-padded so every tool's name sort is the frame order. */
export const frameFileName = (stem: string, k: number) => `${stem}_${String(k).padStart(5, '0')}.png`;

export async function pngFramesZip(framed: FramedMotion, style: PoseMapStyle, stem: string, onProgress?: (done: number, total: number) => void): Promise<Uint8Array<ArrayBuffer>> {
  const { canvas, draw } = poseCanvas(framed, style);
  const entries: Record<string, Uint8Array> = {};
  for (let k = 0; k < framed.frameCount; k++) {
    draw(k);
    entries[frameFileName(stem, k)] = new Uint8Array(await (await canvas.convertToBlob({ type: 'image/png' })).arrayBuffer());
    onProgress?.(k + 1, framed.frameCount);
    if (k % 8 === 7) await nextTask();
  }
  // PNG is already deflated: store the entries.
  return zipSync(entries, { level: 0 }) as Uint8Array<ArrayBuffer>;
}
