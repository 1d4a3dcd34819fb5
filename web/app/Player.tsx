// A reusable motion player: skeleton canvas (or ControlNet pose map) plus playback controls.
import { useState, type KeyboardEvent } from 'react';
import { PlaybackControls } from './PlaybackControls';
import { PoseMapCanvas } from './PoseMapCanvas';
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

type View = 'skeleton' | 'posemap';
const VIEWS: [View, string][] = [['skeleton', 'Skeleton'], ['posemap', 'Pose map']];

export function Player({ motion, title, caption, size = 400, autoPlay = true, testId }: PlayerProps) {
  const frameCount = motion?.frameCount ?? 0;
  const fps = motion?.fps ?? 20;
  const playback = usePlayback(frameCount, fps, autoPlay, motion);
  const [view, setView] = useState<View>('skeleton');
  const [trail, setTrail] = useState(false);
  const [labels, setLabels] = useState(false);
  const skeleton = view === 'skeleton' || !motion;
  const togglePlaying = (e: KeyboardEvent<HTMLElement>) => {
    if (!isPlayPauseKey(e) || frameCount < 1) return;
    e.preventDefault(); // Space would also scroll the page
    playback.setPlaying(!playback.playing);
  };
  return (
    <figure className="player" data-testid={testId} tabIndex={0} aria-label={`${title} player (Space plays or pauses)`}
      onKeyDown={togglePlaying}>
      <figcaption>
        <strong>{title}</strong>
        {caption && <span className="muted"> · {caption}</span>}
      </figcaption>
      {skeleton
        ? <SkeletonCanvas motion={motion} frame={playback.frame} size={size} label={`${title} skeleton`} trail={trail} labels={labels} />
        : <PoseMapCanvas motion={motion} frame={playback.frame} size={size} label={`${title} pose map`} />}
      <PlaybackControls playback={playback} frameCount={frameCount} fps={fps} />
      <div className="inline view-toggle" role="group" aria-label="View">
        {VIEWS.map(([v, name]) => (
          <button key={v} type="button" className="small" aria-pressed={view === v} onClick={() => setView(v)}>{name}</button>
        ))}
        {/* The pose map is ControlNet's picture exactly as exported: the overlays belong to the skeleton view only. */}
        <button type="button" className="small" aria-pressed={trail} disabled={!skeleton} onClick={() => setTrail(!trail)}
          title="Onion skin: earlier frames drawn faded behind the current one">Trail</button>
        <button type="button" className="small" aria-pressed={labels} disabled={!skeleton} onClick={() => setLabels(!labels)}>
          Joint labels
        </button>
      </div>
    </figure>
  );
}

/** Space on the player itself, its canvas or its frame slider; buttons, selects and text fields keep their own Space. */
function isPlayPauseKey(e: KeyboardEvent<HTMLElement>): boolean {
  if (e.key !== ' ' || e.altKey || e.ctrlKey || e.metaKey) return false;
  const target = e.target as HTMLElement;
  if (target === e.currentTarget || target.tagName === 'CANVAS') return true;
  return target instanceof HTMLInputElement && target.type === 'range';
}
