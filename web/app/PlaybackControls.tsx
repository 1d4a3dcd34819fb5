// Play/pause, a scrubber and a frame counter for a Playback; speed and loop on a second row.
import { SPEEDS, type Playback } from './usePlayback';

export function PlaybackControls({ playback, frameCount, fps }: { playback: Playback; frameCount: number; fps: number }) {
  const { frame, playing, setPlaying, seek, speed, setSpeed, loop, setLoop } = playback;
  const disabled = frameCount < 1;
  return (
    <div className="playback-controls">
      <div className="playback">
        <button type="button" onClick={() => setPlaying(!playing)} disabled={disabled} aria-label={playing ? 'Pause' : 'Play'}>
          {playing ? '❚❚' : '▶'}
        </button>
        <input
          type="range"
          aria-label="Frame"
          min={0}
          max={Math.max(0, frameCount - 1)}
          value={frame}
          disabled={disabled}
          onChange={(e) => seek(Number(e.target.value))}
        />
        <span className="frame-counter" data-testid="frame-counter">
          {disabled ? '–' : `${frame + 1} / ${frameCount}`}
          <span className="muted"> · {disabled ? '0.0' : (frame / fps).toFixed(1)} s</span>
        </span>
      </div>
      <div className="inline playback-options">
        <label className="inline-choice small">
          Speed
          <select aria-label="Speed" value={speed} onChange={(e) => setSpeed(Number(e.target.value))}>
            {SPEEDS.map((s) => <option key={s} value={s}>{s}×</option>)}
          </select>
        </label>
        <button type="button" className="small" aria-pressed={loop} onClick={() => setLoop(!loop)}>Loop</button>
      </div>
    </div>
  );
}
