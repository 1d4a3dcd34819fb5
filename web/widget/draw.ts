// One frame of a motion on the element's canvas, with the app's pure renderers: the OpenPose-style
// skeleton (drawSkeleton.ts, fitted to the canvas) or ControlNet's pose map (poseMap.ts, framed as the
// player's pose-map view frames it, at the canvas's aspect).
import { drawFrame, playerStyle } from '../app/drawSkeleton';
import { fitTransform, motionBounds, type Transform } from '../app/fit';
import type { Motion } from '../app/motion';
import { PRESETS, frameMotion, type FramedMotion } from '../export/framing';
import { framePoints } from '../export/poseFrames';
import { renderPoseMap } from '../render/poseMap';
import type { View } from './attributes';

/** The pose map is drawn at most this many pixels on its long side (ControlNet draws at 512). */
const POSE_MAP_LONG_SIDE = 512;

/** Draws frames of one motion at one canvas size and view; built again when any of them changes. */
export class FramePainter {
  private readonly transform: Transform | null = null;
  private readonly framed: FramedMotion | null = null;

  constructor(private readonly canvas: HTMLCanvasElement, private readonly motion: Motion, readonly view: View, width: number, height: number) {
    if (view === 'pose-map') {
      const k = POSE_MAP_LONG_SIDE / Math.max(width, height);
      canvas.width = Math.max(16, Math.round(width * k));
      canvas.height = Math.max(16, Math.round(height * k));
      this.framed = frameMotion(motion, { ...PRESETS['controlnet-512'].framing, width: canvas.width, height: canvas.height, fps: motion.fps, frames: motion.frameCount });
    } else {
      canvas.width = width;
      canvas.height = height;
      const bounds = motionBounds(motion);
      this.transform = bounds && fitTransform(bounds, width, height, motion.yAxis === 'up');
    }
  }

  draw(frame: number): void {
    const ctx = this.canvas.getContext('2d');
    if (!ctx) return;
    const { width, height } = this.canvas;
    if (this.framed) {
      const k = Math.min(Math.max(frame, 0), this.framed.frameCount - 1);
      ctx.putImageData(new ImageData(renderPoseMap(framePoints(this.framed, k), width, height), width, height), 0, 0);
    } else {
      // Limbs and joints in proportion to the drawn size, as the app's player.
      drawFrame(ctx, this.motion, frame, this.transform, playerStyle(Math.min(width, height)));
    }
    this.canvas.dataset.frame = String(frame);
  }
}
