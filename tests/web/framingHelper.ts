// Frames a motion into a canvas for the keypoint tests: the whole motion's bounds fitted with an 8% margin
// (the player's rule, web/app/fit.ts), visible where a joint is present and inside the canvas.
import { fitTransform, motionBounds, toCanvas } from '../../web/app/fit';
import type { Motion } from '../../web/app/motion';
import { JOINT_COUNT } from '../../web/contracts/skeleton';
import type { FramedPoints } from '../../web/export/keypoints';

export function frameFor(motion: Motion, width: number, height: number): FramedPoints {
  const bounds = motionBounds(motion);
  if (!bounds) throw new Error('empty motion');
  const t = fitTransform(bounds, width, height, motion.yAxis === 'up');
  const points = new Float32Array(motion.frames.length);
  const visible = new Uint8Array(motion.frameCount * JOINT_COUNT);
  for (let i = 0; i < visible.length; i++) {
    const x = motion.frames[i * 2], y = motion.frames[i * 2 + 1];
    if (!Number.isFinite(x) || !Number.isFinite(y)) continue;
    const [px, py] = toCanvas(t, x, y);
    points[i * 2] = px;
    points[i * 2 + 1] = py;
    visible[i] = px >= 0 && px <= width && py >= 0 && py <= height ? 1 : 0;
  }
  return { width, height, fps: motion.fps, frameCount: motion.frameCount, points, visible };
}
