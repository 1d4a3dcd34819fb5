// One frame of a motion as ControlNet's pose map (web/render/poseMap.ts), framed as the ControlNet 512 export is.
import { useEffect, useMemo, useRef } from 'react';
import { PRESETS, frameMotion } from '../export/framing';
import { framePoints } from '../export/poseFrames';
import { renderPoseMap } from '../render/poseMap';
import type { Motion } from './motion';

const SIZE = 512;

export interface PoseMapCanvasProps {
  motion: Motion;
  frame: number;
  /** CSS pixels (square); the bitmap is always 512 x 512, as ControlNet draws it. */
  size: number;
  label: string;
}

export function PoseMapCanvas({ motion, frame, size, label }: PoseMapCanvasProps) {
  const ref = useRef<HTMLCanvasElement>(null);
  // At the motion's own rate, so player frame k is pose map k.
  const framed = useMemo(() => frameMotion(motion, { ...PRESETS['controlnet-512'].framing, fps: motion.fps, frames: motion.frameCount }), [motion]);

  const k = Math.min(Math.max(frame, 0), framed.frameCount - 1);
  const points = framePoints(framed, k);

  useEffect(() => {
    const ctx = ref.current?.getContext('2d');
    if (ctx) ctx.putImageData(new ImageData(renderPoseMap(points, SIZE, SIZE), SIZE, SIZE), 0, 0);
  }, [points]);

  return (
    <canvas ref={ref} className="skeleton-canvas" width={SIZE} height={SIZE} style={{ width: size, height: size }}
      aria-label={label} data-frame={frame} data-view="posemap" role="img"
      // The drawn frame's keypoints (pixels, null = absent), so a test or script can redraw them elsewhere.
      data-keypoints={JSON.stringify(Array.from(points, (v) => (Number.isFinite(v) ? v : null)))} />
  );
}
