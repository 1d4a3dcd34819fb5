// The player's pure parts added for issue #16: the playback clock (speed, loop), onion-skin frames, DPR sizing.
import { describe, expect, it } from 'vitest';
import { JOINT_NAMES } from '../../web/contracts/skeleton';
import { drawFrame, onionFrames } from '../../web/app/drawSkeleton';
import { makeMotion } from '../../web/app/motion';
import { backingSize } from '../../web/app/fit';
import { fitTransform } from '../../web/app/fit';
import { SPEEDS, advanceFrame } from '../../web/app/usePlayback';

/** A 2D context that records what is drawn: strokes with their alpha, and text. */
function recordingContext() {
  const strokes: number[] = [];
  const texts: string[] = [];
  const ctx = {
    canvas: { width: 100, height: 100 }, globalAlpha: 1, fillStyle: '', strokeStyle: '', lineWidth: 1, lineCap: '', lineJoin: '',
    font: '', textAlign: '', textBaseline: '',
    fillRect() {}, beginPath() {}, moveTo() {}, lineTo() {}, arc() {}, fill() {}, strokeText() {},
    stroke() { strokes.push(ctx.globalAlpha); },
    fillText(text: string) { texts.push(text); },
  };
  return { ctx: ctx as unknown as CanvasRenderingContext2D, strokes, texts, raw: ctx };
}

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

describe('drawing the trail and the labels', () => {
  const data = new Float32Array(10 * 36);
  for (let t = 0; t < 10; t++) for (let j = 0; j < 18; j++) { data[t * 36 + j * 2] = t + j * 0.1; data[t * 36 + j * 2 + 1] = j * 0.1; }
  const motion = makeMotion(data, 20);
  const t = fitTransform({ minX: 0, minY: 0, maxX: 11, maxY: 2 }, 100, 100, false);
  const style = { limbWidth: 1, jointRadius: 1, limbAlpha: 1 };

  it('draws the trail frames faded before the current frame at full strength', () => {
    const plain = recordingContext();
    drawFrame(plain.ctx, motion, 8, t, style);
    const limbs = plain.strokes.length;
    expect(plain.strokes.every((a) => a === 1)).toBe(true);
    const trailed = recordingContext();
    drawFrame(trailed.ctx, motion, 8, t, style, { trail: onionFrames(8, 10, 2, 2) });
    expect(trailed.strokes.length).toBe(3 * limbs);
    expect(trailed.strokes.slice(0, 2 * limbs).every((a) => a > 0 && a < 1)).toBe(true);
    expect(trailed.strokes.slice(2 * limbs).every((a) => a === 1)).toBe(true);
    expect(trailed.raw.globalAlpha).toBe(1);
  });

  it('names every joint only when asked', () => {
    const plain = recordingContext();
    drawFrame(plain.ctx, motion, 3, t, style);
    expect(plain.texts).toEqual([]);
    const labelled = recordingContext();
    drawFrame(labelled.ctx, motion, 3, t, style, { labelSize: 11 });
    expect(labelled.texts).toEqual([...JOINT_NAMES]);
  });
});
