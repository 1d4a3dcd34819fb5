// Playback clock for a motion: current frame, play/pause, seeking. Loops at the end.
import { useCallback, useEffect, useRef, useState } from 'react';

export interface Playback {
  frame: number;
  playing: boolean;
  setPlaying: (playing: boolean) => void;
  seek: (frame: number) => void;
}

/** `resetKey` changes when a new motion arrives: playback restarts from its first frame. */
export function usePlayback(frameCount: number, fps: number, autoPlay: boolean, resetKey: unknown): Playback {
  const [frame, setFrame] = useState(0);
  const [playing, setPlaying] = useState(autoPlay);
  const frameRef = useRef(0);

  const show = useCallback((f: number) => {
    frameRef.current = f;
    setFrame(f);
  }, []);

  // Declared before the clock effect so that, on a new motion, the clock starts from frame 0.
  useEffect(() => {
    show(0);
    setPlaying(autoPlay);
  }, [resetKey, autoPlay, show]);

  useEffect(() => {
    if (!playing || frameCount < 1) return;
    const startFrame = frameRef.current;
    let start: number | null = null;
    let handle = requestAnimationFrame(function tick(time) {
      start ??= time;
      show((startFrame + Math.floor(((time - start) / 1000) * fps)) % frameCount);
      handle = requestAnimationFrame(tick);
    });
    return () => cancelAnimationFrame(handle);
  }, [playing, frameCount, fps, resetKey, show]);

  const seek = useCallback((target: number) => {
    setPlaying(false);
    show(Math.max(0, Math.min(frameCount - 1, Math.round(target))));
  }, [frameCount, show]);

  return { frame: Math.min(frame, Math.max(0, frameCount - 1)), playing, setPlaying, seek };
}
