// A canvas showing one frame of a motion, fitted so the whole motion (all frames) stays in view.
import { useEffect, useMemo, useRef } from 'react';
import { drawFrame } from './drawSkeleton';
import { fitTransform, motionBounds, type Bounds } from './fit';
import type { Motion } from './motion';

export interface SkeletonCanvasProps {
  motion: Motion | null;
  frame: number;
  /** CSS pixels (square). */
  size: number;
  label: string;
  /** Fit these bounds instead of the motion's own (side-by-side views share one, so offsets show). */
  bounds?: Bounds | null;
}

export function SkeletonCanvas({ motion, frame, size, label, bounds: fixedBounds }: SkeletonCanvasProps) {
  const ref = useRef<HTMLCanvasElement>(null);
  const dpr = typeof window === 'undefined' ? 1 : Math.min(2, window.devicePixelRatio || 1);
  const pixels = Math.round(size * dpr);
  const transform = useMemo(() => {
    const bounds = fixedBounds ?? (motion && motionBounds(motion));
    return bounds && motion ? fitTransform(bounds, pixels, pixels, motion.yAxis === 'up') : null;
  }, [motion, pixels, fixedBounds]);

  useEffect(() => {
    const ctx = ref.current?.getContext('2d');
    if (!ctx) return;
    const style = { limbWidth: 4 * dpr * (size / 400), jointRadius: 4 * dpr * (size / 400), limbAlpha: 0.75 };
    if (motion) drawFrame(ctx, motion, frame, transform, style);
    else {
      ctx.fillStyle = '#000';
      ctx.fillRect(0, 0, pixels, pixels);
    }
  }, [motion, frame, transform, pixels, dpr, size]);

  return (
    <canvas
      ref={ref}
      className="skeleton-canvas"
      width={pixels}
      height={pixels}
      style={{ width: size, height: size }}
      aria-label={label}
      data-frame={frame}
      role="img"
    />
  );
}
