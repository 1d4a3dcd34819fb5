// A reusable motion player: skeleton canvas plus playback controls.
import { PlaybackControls } from './PlaybackControls';
import { SkeletonCanvas } from './SkeletonCanvas';
import type { Motion } from './motion';
import { usePlayback } from './usePlayback';

export interface PlayerProps {
  motion: Motion | null;
  title: string;
  caption?: string;
  size?: number;
  autoPlay?: boolean;
  testId?: string;
}

export function Player({ motion, title, caption, size = 400, autoPlay = true, testId }: PlayerProps) {
  const frameCount = motion?.frameCount ?? 0;
  const fps = motion?.fps ?? 20;
  const playback = usePlayback(frameCount, fps, autoPlay, motion);
  return (
    <figure className="player" data-testid={testId}>
      <figcaption>
        <strong>{title}</strong>
        {caption && <span className="muted"> · {caption}</span>}
      </figcaption>
      <SkeletonCanvas motion={motion} frame={playback.frame} size={size} label={`${title} skeleton`} />
      <PlaybackControls playback={playback} frameCount={frameCount} fps={fps} />
    </figure>
  );
}
