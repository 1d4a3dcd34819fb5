// Playback clock for a motion: current frame, play/pause, seeking, speed, and looping (or stopping) at the end.
import { useCallback, useEffect, useRef, useState } from 'react';

/** The speeds the controls offer, as multiples of the motion's own frame rate. */
export const SPEEDS: readonly number[] = [0.25, 0.5, 1, 1.5, 2];

export interface Playback {
  frame: number;
  playing: boolean;
  setPlaying: (playing: boolean) => void;
  seek: (frame: number) => void;
  speed: number;
  setSpeed: (speed: number) => void;
  loop: boolean;
  setLoop: (loop: boolean) => void;
}

/**
 * The frame shown `elapsedMs` after playing from `startFrame` at `speed` x `fps`. Looping wraps at the end;
 * otherwise the clock holds the last frame and reports `ended`, so the player pauses there.
 */
export function advanceFrame(
  startFrame: number, elapsedMs: number, fps: number, speed: number, frameCount: number, loop: boolean,
): { frame: number; ended: boolean } {
  if (frameCount < 1) return { frame: 0, ended: true };
  const raw = startFrame + Math.floor((Math.max(0, elapsedMs) / 1000) * fps * speed);
  if (loop) return { frame: raw % frameCount, ended: false };
  return raw >= frameCount - 1 ? { frame: frameCount - 1, ended: true } : { frame: raw, ended: false };
}

/** `resetKey` changes when a new motion arrives: playback restarts from its first frame. */
export function usePlayback(frameCount: number, fps: number, autoPlay: boolean, resetKey: unknown): Playback {
  const [frame, setFrame] = useState(0);
  const [playing, setPlayingState] = useState(autoPlay);
  const [speed, setSpeed] = useState(1);
  const [loop, setLoop] = useState(true);
  const frameRef = useRef(0);

  const show = useCallback((f: number) => {
    frameRef.current = f;
    setFrame(f);
  }, []);

  // Declared before the clock effect so that, on a new motion, the clock starts from frame 0.
  useEffect(() => {
    show(0);
    setPlayingState(autoPlay);
  }, [resetKey, autoPlay, show]);

  // A change of speed or loop restarts the clock from the frame on screen, so the picture does not jump.
  useEffect(() => {
    if (!playing || frameCount < 1) return;
    const startFrame = frameRef.current;
    let start: number | null = null;
    let handle = requestAnimationFrame(function tick(time) {
      start ??= time;
      const next = advanceFrame(startFrame, time - start, fps, speed, frameCount, loop);
      show(next.frame);
      if (next.ended) setPlayingState(false);
      else handle = requestAnimationFrame(tick);
    });
    return () => cancelAnimationFrame(handle);
  }, [playing, frameCount, fps, speed, loop, resetKey, show]);

  // Play at the last frame without looping starts over.
  const setPlaying = useCallback((p: boolean) => {
    if (p && !loop && frameRef.current >= frameCount - 1) show(0);
    setPlayingState(p);
  }, [loop, frameCount, show]);

  const seek = useCallback((target: number) => {
    setPlayingState(false);
    show(Math.max(0, Math.min(frameCount - 1, Math.round(target))));
  }, [frameCount, show]);

  return { frame: Math.min(frame, Math.max(0, frameCount - 1)), playing, setPlaying, seek, speed, setSpeed, loop, setLoop };
}
