// The player's pure parts added for issue #16: the playback clock (speed, loop), onion-skin frames, DPR sizing.
import { describe, expect, it } from 'vitest';
import { onionFrames } from '../../web/app/drawSkeleton';
import { backingSize } from '../../web/app/fit';
import { SPEEDS, advanceFrame } from '../../web/app/usePlayback';

describe('playback clock', () => {
  it('advances at speed x fps', () => {
    expect(advanceFrame(0, 1000, 20, 1, 100, true).frame).toBe(20);
    expect(advanceFrame(0, 1000, 20, 0.25, 100, true).frame).toBe(5);
    expect(advanceFrame(0, 1000, 20, 2, 100, true).frame).toBe(40);
    expect(advanceFrame(10, 500, 20, 1.5, 100, true).frame).toBe(25);
    expect(advanceFrame(3, 0, 20, 1, 100, true)).toEqual({ frame: 3, ended: false });
  });

  it('wraps when looping and stops at the last frame when not', () => {
    expect(advanceFrame(90, 1000, 20, 1, 100, true)).toEqual({ frame: 10, ended: false });
    expect(advanceFrame(90, 1000, 20, 1, 100, false)).toEqual({ frame: 99, ended: true });
    expect(advanceFrame(90, 400, 20, 1, 100, false)).toEqual({ frame: 98, ended: false });
    expect(advanceFrame(90, 450, 20, 1, 100, false)).toEqual({ frame: 99, ended: true });
  });

  it('offers the five speeds, 1x among them', () => {
    expect(SPEEDS).toEqual([0.25, 0.5, 1, 1.5, 2]);
  });

  it('has nothing to play in an empty motion', () => {
    expect(advanceFrame(0, 1000, 20, 1, 0, true)).toEqual({ frame: 0, ended: true });
  });
});

describe('onion-skin frames', () => {
  it('are earlier frames, oldest and faintest first', () => {
    const trail = onionFrames(20, 100, 4, 2);
    expect(trail.map((t) => t.frame)).toEqual([12, 14, 16, 18]);
    const alphas = trail.map((t) => t.alpha);
    expect(alphas).toEqual([...alphas].sort((a, b) => a - b));
    expect(alphas[3]).toBeCloseTo(0.45);
    for (const a of alphas) expect(a).toBeGreaterThan(0);
  });

  it('leave out frames before the first, and never hold the current one', () => {
    expect(onionFrames(3, 100, 4, 2).map((t) => t.frame)).toEqual([1]);
    expect(onionFrames(0, 100)).toEqual([]);
    expect(onionFrames(5, 100, 3, 1).map((t) => t.frame)).toEqual([2, 3, 4]);
  });
});

describe('high-DPI sizing', () => {
  it('is the displayed size x devicePixelRatio, capped at 2x', () => {
    expect(backingSize(400, 1)).toBe(400);
    expect(backingSize(400, 2)).toBe(800);
    expect(backingSize(342, 1.5)).toBe(513);
    expect(backingSize(342, 3)).toBe(684);
  });

  it('falls back to 1x for a missing ratio and never reaches 0', () => {
    expect(backingSize(400, NaN)).toBe(400);
    expect(backingSize(400, 0)).toBe(400);
    expect(backingSize(0, 2)).toBe(1);
  });
});
