// Export framing: canvas size, placement, travel and frame-rate resampling.
import fc from 'fast-check';
import { describe, expect, it } from 'vitest';
import { makeMotion } from '../../web/app/motion';
import { PRESETS, frameMotion, resample, type Framing } from '../../web/export/framing';

const BASE: Framing = { width: 512, height: 512, fps: 20, margin: 0.1, anchor: 'center', keepTravel: true, scale: 1 };

/** A body-like motion: 18 joints spread over a unit box, travelling `travel` units right over the clip. */
function walker(frameCount: number, travel = 2, yAxis: 'up' | 'down' = 'down') {
  const frames = new Float32Array(frameCount * 36);
  for (let t = 0; t < frameCount; t++) for (let j = 0; j < 18; j++) {
    frames[t * 36 + j * 2] = (travel * t) / Math.max(1, frameCount - 1) + (j % 3) * 0.2;
    frames[t * 36 + j * 2 + 1] = (j / 17) * 1.7 + 0.05 * Math.sin(t);
  }
  return makeMotion(frames, 20, yAxis);
}

const motionArb = fc.record({
  frameCount: fc.integer({ min: 1, max: 60 }),
  travel: fc.double({ min: -5, max: 5, noNaN: true }),
  yAxis: fc.constantFrom<'up' | 'down'>('up', 'down'),
});
const framingArb = fc.record({
  width: fc.integer({ min: 64, max: 1280 }),
  height: fc.integer({ min: 64, max: 1280 }),
  fps: fc.constantFrom(8, 15, 16, 20, 24, 30),
  margin: fc.double({ min: 0.01, max: 0.3, noNaN: true }), // at margin 0 the box edge is x = width, one past the last pixel
  anchor: fc.constantFrom<'center' | 'ground'>('center', 'ground'),
  keepTravel: fc.boolean(),
  scale: fc.constant(1),
});

describe('frameMotion', () => {
  it('puts every joint inside the margins at scale 1, for any canvas, rate, anchor and travel setting', () => {
    fc.assert(fc.property(motionArb, framingArb, (m, framing) => {
      const out = frameMotion(walker(m.frameCount, m.travel, m.yAxis), framing);
      const mpx = framing.margin * Math.min(framing.width, framing.height);
      for (let i = 0; i < out.points.length; i += 2) {
        expect(out.points[i]).toBeGreaterThanOrEqual(mpx - 1e-3);
        expect(out.points[i]).toBeLessThanOrEqual(framing.width - mpx + 1e-3);
        expect(out.points[i + 1]).toBeGreaterThanOrEqual(mpx - 1e-3);
        expect(out.points[i + 1]).toBeLessThanOrEqual(framing.height - mpx + 1e-3);
      }
      expect(out.visible.every((v) => v === 1)).toBe(true);
    }));
  });

  it('ground anchor: the lowest point sits on the bottom margin line; centre: the box is centred', () => {
    const motion = walker(40);
    const ground = frameMotion(motion, { ...BASE, width: 576, height: 1024, anchor: 'ground', scale: 0.5 });
    const ys = ground.points.filter((_, i) => i % 2 === 1);
    expect(Math.max(...ys)).toBeCloseTo(1024 - 0.1 * 576, 3);
    const centre = frameMotion(motion, { ...BASE, scale: 0.5 });
    const xs = centre.points.filter((_, i) => i % 2 === 0);
    const cys = centre.points.filter((_, i) => i % 2 === 1);
    expect((Math.min(...xs) + Math.max(...xs)) / 2).toBeCloseTo(256, 3);
    expect((Math.min(...cys) + Math.max(...cys)) / 2).toBeCloseTo(256, 3);
  });

  it('keepTravel false holds the hips in place; true lets them cross the canvas', () => {
    const motion = walker(30, 4);
    const hipX = (f: ReturnType<typeof frameMotion>, t: number) => (f.points[t * 36 + 16] + f.points[t * 36 + 22]) / 2;
    const still = frameMotion(motion, { ...BASE, keepTravel: false });
    const moving = frameMotion(motion, { ...BASE, keepTravel: true });
    expect(hipX(still, 29)).toBeCloseTo(hipX(still, 0), 3);
    expect(hipX(moving, 29) - hipX(moving, 0)).toBeGreaterThan(200);
  });

  it('flips a y-up motion so its head is above its feet', () => {
    const up = walker(5, 0, 'up');
    const out = frameMotion(up, BASE);
    // joint 0 has the lowest y in motion units; with y up it is the lowest on the canvas (largest pixel y)
    expect(out.points[1]).toBeGreaterThan(out.points[17 * 2 + 1]);
  });

  it('scale above 1 pushes joints off the canvas and marks them invisible', () => {
    const out = frameMotion(walker(10), { ...BASE, scale: 3 });
    expect(out.visible.some((v) => v === 0)).toBe(true);
    for (let i = 0; i < out.visible.length; i++) {
      const x = out.points[i * 2], y = out.points[i * 2 + 1];
      expect(out.visible[i]).toBe(x >= 0 && x < 512 && y >= 0 && y < 512 ? 1 : 0);
    }
  });

  it('missing joints stay missing and invisible', () => {
    const motion = walker(4);
    motion.frames[2 * 36 + 0] = NaN;
    motion.frames[2 * 36 + 1] = NaN;
    const out = frameMotion(motion, BASE);
    expect(Number.isNaN(out.points[2 * 36])).toBe(true);
    expect(out.visible[2 * 18]).toBe(0);
    expect(out.visible[2 * 18 + 1]).toBe(1);
  });
});

describe('resample', () => {
  it('keeps both endpoints, interpolates between frames and never drops to the nearest one', () => {
    fc.assert(fc.property(fc.integer({ min: 2, max: 80 }), fc.constantFrom(8, 15, 16, 24, 30, 40), (n, fps) => {
      const frames = new Float32Array(n * 36).map((_, i) => Math.floor(i / 36)); // value = frame index
      const out = resample(frames, n, 20, fps);
      const count = out.length / 36;
      expect(count).toBe(Math.floor(((n - 1) / 20) * fps + 1e-9) + 1);
      expect(out[0]).toBe(0);
      for (let k = 0; k < count; k++) expect(out[k * 36 + 5]).toBeCloseTo((k / fps) * 20, 4);
      // the last output frame is within one output step of the last input frame
      expect((n - 1) / 20 - (count - 1) / fps).toBeLessThan(1 / fps + 1e-9);
    }));
    const out = resample(new Float32Array(3 * 36).map((_, i) => Math.floor(i / 36)), 3, 20, 40);
    expect(Array.from({ length: 5 }, (_, k) => out[k * 36])).toEqual([0, 0.5, 1, 1.5, 2]);
  });

  it('a joint missing on one side takes the nearer sample', () => {
    const frames = new Float32Array(2 * 36);
    frames[0] = 1;
    frames[36] = NaN;
    const out = resample(frames, 2, 20, 80); // samples at 0, 0.25, 0.5, 0.75, 1 frames
    expect(Array.from({ length: 5 }, (_, k) => out[k * 36])).toEqual([1, 1, NaN, NaN, NaN]);
  });
});

describe('PRESETS', () => {
  it('Wan/VACE presets give exactly 81 frames (4n+1) at 16 fps, for short and long motions', () => {
    for (const id of ['wan-480', 'wan-720']) {
      const p = PRESETS[id];
      expect(p.frames).toBe(81);
      expect((81 - 1) % 4).toBe(0);
      for (const n of [10, 100, 300]) {
        const out = frameMotion(walker(n), p.framing);
        expect(out.frameCount).toBe(81);
        expect(out.fps).toBe(16);
      }
    }
    expect(PRESETS['wan-480'].framing).toMatchObject({ width: 480, height: 832 });
    expect(PRESETS['wan-720'].framing).toMatchObject({ width: 720, height: 1280 });
  });

  it('names the tools with their sizes and rates', () => {
    const sizes = Object.fromEntries(Object.entries(PRESETS).map(([id, p]) => [id, [p.framing.width, p.framing.height, p.framing.fps]]));
    expect(sizes).toMatchObject({
      'controlnet-512': [512, 512, 20], 'controlnet-768x512': [768, 512, 20], animatediff: [512, 512, 8],
      mimicmotion: [576, 1024, 15], 'animate-anyone': [512, 784, 20], unianimate: [512, 768, 20],
    });
    expect(PRESETS.unianimate.style).toEqual({ channels: 'bgr' });
    expect(Object.entries(PRESETS).filter(([, p]) => p.style).map(([id]) => id)).toEqual(['unianimate', 'wan-480', 'wan-720']);
    // A motion of 2 s at 20 fps (41 frames) becomes 2 s at 15 fps: 31 frames.
    expect(frameMotion(walker(41), PRESETS.mimicmotion.framing).frameCount).toBe(31);
  });
});
