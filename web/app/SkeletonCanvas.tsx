// A canvas showing one frame of a motion, fitted so the whole motion (all frames) stays in view. The canvas
// shrinks with its container (CSS max-width), and its backing store follows the displayed size x
// devicePixelRatio, so it stays crisp on high-DPI screens.
import { useEffect, useMemo, useRef, useState, type RefObject } from 'react';
import { drawFrame, onionFrames, playerStyle } from './drawSkeleton';
import { backingSize, fitTransform, motionBounds, type Bounds } from './fit';
import type { Motion } from './motion';

export interface SkeletonCanvasProps {
  motion: Motion | null;
  frame: number;
  /** CSS pixels (square), at most: the canvas shrinks to fit a narrower container. */
  size: number;
  label: string;
  /** Fit these bounds instead of the motion's own (side-by-side views share one, so offsets show). */
  bounds?: Bounds | null;
  /** Draw a few earlier frames faded behind the current one. */
  trail?: boolean;
  /** Write the joints' names beside them. */
  labels?: boolean;
}

/** The element's displayed width in CSS pixels (`fallback` until it is laid out), kept current. */
export function useDisplayedWidth(ref: RefObject<HTMLElement | null>, fallback: number): number {
  const [width, setWidth] = useState(fallback);
  useEffect(() => {
    const el = ref.current;
    if (!el || typeof ResizeObserver === 'undefined') return;
    const measure = () => { if (el.clientWidth > 0) setWidth(el.clientWidth); };
    measure();
    const observer = new ResizeObserver(measure);
    observer.observe(el);
    return () => observer.disconnect();
  }, [ref]);
  return width;
}

export function SkeletonCanvas({ motion, frame, size, label, bounds: fixedBounds, trail = false, labels = false }: SkeletonCanvasProps) {
  const ref = useRef<HTMLCanvasElement>(null);
  const displayed = Math.min(size, useDisplayedWidth(ref, size));
  const pixels = backingSize(displayed, typeof window === 'undefined' ? 1 : window.devicePixelRatio);
  const transform = useMemo(() => {
    const bounds = fixedBounds ?? (motion && motionBounds(motion));
    return bounds && motion ? fitTransform(bounds, pixels, pixels, motion.yAxis === 'up') : null;
  }, [motion, pixels, fixedBounds]);

  useEffect(() => {
    const ctx = ref.current?.getContext('2d');
    if (!ctx) return;
    // Limb and joint sizes are proportional to the drawn size; label text is 11 CSS px.
    if (motion) {
      drawFrame(ctx, motion, frame, transform, playerStyle(pixels), {
        trail: trail ? onionFrames(frame, motion.frameCount) : undefined,
        labelSize: labels ? (11 * pixels) / displayed : undefined,
      });
    } else {
      ctx.fillStyle = '#000';
      ctx.fillRect(0, 0, pixels, pixels);
    }
  }, [motion, frame, transform, pixels, displayed, trail, labels]);

  return (
    <canvas
      ref={ref}
      className="skeleton-canvas"
      width={pixels}
      height={pixels}
      style={{ width: size }}
      aria-label={label}
      data-frame={frame}
      data-trail={trail || undefined}
      data-labels={labels || undefined}
      role="img"
    />
  );
}
