// Two motions of the same length side by side on one clock (original and reconstruction), fitted to their
// common bounds so that an offset between them shows.
import { useMemo } from 'react';
import { motionBounds, type Bounds } from './fit';
import type { Motion } from './motion';
import { PlaybackControls } from './PlaybackControls';
import { SkeletonCanvas } from './SkeletonCanvas';
import { usePlayback } from './usePlayback';

export interface CompareView { motion: Motion; title: string; caption?: string; testId: string }

function union(a: Bounds | null, b: Bounds | null): Bounds | null {
  if (!a || !b) return a ?? b;
  return { minX: Math.min(a.minX, b.minX), minY: Math.min(a.minY, b.minY), maxX: Math.max(a.maxX, b.maxX), maxY: Math.max(a.maxY, b.maxY) };
}

export function ComparePlayer({ left, right, size = 360 }: { left: CompareView; right: CompareView; size?: number }) {
  const frameCount = Math.min(left.motion.frameCount, right.motion.frameCount);
  const fps = left.motion.fps;
  const playback = usePlayback(frameCount, fps, true, right.motion);
  const bounds = useMemo(() => union(motionBounds(left.motion), motionBounds(right.motion)), [left.motion, right.motion]);
  return (
    <div className="compare">
      <div className="players">
        {[left, right].map((view) => (
          <figure className="player" data-testid={view.testId} key={view.testId}>
            <figcaption>
              <strong>{view.title}</strong>
              {view.caption && <span className="muted"> · {view.caption}</span>}
            </figcaption>
            <SkeletonCanvas motion={view.motion} frame={playback.frame} size={size} label={`${view.title} skeleton`} bounds={bounds} />
          </figure>
        ))}
      </div>
      <PlaybackControls playback={playback} frameCount={frameCount} fps={fps} />
    </div>
  );
}
