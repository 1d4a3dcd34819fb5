// The player's pure parts: fitting all frames into the canvas, and reading dataset clips.
import { describe, expect, it } from 'vitest';
import { fitTransform, motionBounds, toCanvas } from '../../web/app/fit';
import { makeMotion, motionFromNested } from '../../web/app/motion';
import { chooseBundle, parseBundleIndex } from '../../web/app/bundles';

function walking(frames: number): Float32Array {
  const data = new Float32Array(frames * 36);
  for (let t = 0; t < frames; t++) for (let j = 0; j < 18; j++) {
    data[t * 36 + j * 2] = t * 0.1 + (j % 3) * 0.05; // travels right
    data[t * 36 + j * 2 + 1] = j * 0.05;
  }
  return data;
}

describe('fitting a motion into the canvas', () => {
  it('covers every frame, keeps the aspect ratio and the travel', () => {
    const motion = makeMotion(walking(20), 20);
    const bounds = motionBounds(motion)!;
    expect(bounds.minX).toBeCloseTo(0);
    expect(bounds.maxX).toBeCloseTo(1.9 + 0.1);
    const t = fitTransform(bounds, 400, 400, false, 0.1);
    const [x0] = toCanvas(t, bounds.minX, bounds.minY);
    const [x1] = toCanvas(t, bounds.maxX, bounds.maxY);
    expect(x0).toBeCloseTo(40);
    expect(x1).toBeCloseTo(360);
    // uniform scale: y extent (0.85) is drawn at the same scale as x
    const [, yTop] = toCanvas(t, 0, bounds.minY);
    const [, yBottom] = toCanvas(t, 0, bounds.maxY);
    expect(yBottom - yTop).toBeCloseTo(0.85 * t.scale);
    expect(yBottom).toBeGreaterThan(yTop); // y down stays down
  });

  it('flips y for y-up data and ignores missing joints', () => {
    const data = walking(2);
    data[0] = NaN;
    data[1] = 1e9; // with a NaN partner this joint is missing, so must not stretch the box
    const motion = makeMotion(data, 20, 'up');
    const bounds = motionBounds(motion)!;
    expect(bounds.maxY).toBeCloseTo(0.85);
    const t = fitTransform(bounds, 100, 100, true);
    expect(toCanvas(t, 0, bounds.maxY)[1]).toBeLessThan(toCanvas(t, 0, bounds.minY)[1]);
  });

  it('has no box for an all-missing motion', () => {
    expect(motionBounds(makeMotion(new Float32Array(36).fill(NaN), 20))).toBeNull();
  });
});

describe('dataset clips', () => {
  it('reads nested frames, with null joints as missing', () => {
    const frame = Array.from({ length: 18 }, (_, j) => (j === 3 ? null : [j, -j]));
    const motion = motionFromNested([frame, frame], 30);
    expect(motion.frameCount).toBe(2);
    expect(motion.fps).toBe(30);
    expect(motion.frames[2 * 2]).toBe(2);
    expect(Number.isNaN(motion.frames[3 * 2])).toBe(true);
  });

  it('refuses frames without 18 joints', () => {
    expect(() => motionFromNested([[[0, 0]]], 20)).toThrow(/expected 18/);
  });
});

describe('bundle choice', () => {
  const index = parseBundleIndex({ default: 'b', bundles: [{ id: 'a', path: 'a/manifest.json', title: 'A' }, { id: 'b', path: 'b/manifest.json', title: 'B' }] }, 'index.json');
  it('uses ?models=<id>, else the default', () => {
    expect(chooseBundle(index, 'a', 'http://x/models/').manifestUrl).toBe('http://x/models/a/manifest.json');
    expect(chooseBundle(index, null, 'http://x/models/').id).toBe('b');
  });
  it('names the unknown id and the known ones', () => {
    expect(() => chooseBundle(index, 'zzz', 'http://x/models/')).toThrow('There is no model bundle "zzz" in models/index.json (available: "a", "b").');
  });
  it('refuses a malformed index', () => {
    expect(() => parseBundleIndex({ bundles: [] }, 'index.json')).toThrow(/index.json must hold/);
  });
});
