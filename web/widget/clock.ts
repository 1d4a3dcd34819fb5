// The element's playback clock in seconds, like a media element's currentTime: pure steps, driven by rAF.

/** Seconds from the start of frame 0 to the end of the last frame. */
export const totalSeconds = (frameCount: number, fps: number) => (frameCount > 0 && fps > 0 ? frameCount / fps : 0);

/** The frame shown at `seconds`. */
export function frameAt(seconds: number, fps: number, frameCount: number): number {
  if (frameCount < 1) return 0;
  return Math.min(frameCount - 1, Math.max(0, Math.floor(seconds * fps + 1e-9)));
}

/**
 * The time `elapsedSeconds` of wall clock after `seconds` at `timeScale`. Looping wraps at the end;
 * otherwise the clock stops on the end and reports `ended`.
 */
export function advance(seconds: number, elapsedSeconds: number, timeScale: number, total: number, loop: boolean): { seconds: number; ended: boolean } {
  if (total <= 0) return { seconds: 0, ended: true };
  const next = seconds + Math.max(0, elapsedSeconds) * timeScale;
  if (next < total) return { seconds: next, ended: false };
  return loop ? { seconds: next % total, ended: false } : { seconds: total, ended: true };
}

/** A settable currentTime, clamped into the motion. */
export function clampTime(seconds: number, total: number): number {
  if (!Number.isFinite(seconds)) throw new Error(`currentTime must be a number of seconds, got ${seconds}`);
  return Math.min(Math.max(0, seconds), total);
}
