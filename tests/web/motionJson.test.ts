// Our motion file (contracts/motion.schema.json): written with its provenance, read back exactly, and bad
// files refused with a message.
import { describe, expect, it } from 'vitest';
import { makeMotion } from '../../web/app/motion';
import { MotionFileError, parseMotionFile } from '../../web/app/motionFile';
import { motionDocument, type Provenance } from '../../web/export/motionJson';

const frames = new Float32Array(3 * 36).map((_, i) => Math.sin(i * 1.37) * 0.7 + 1e-7 * i);
frames[36 + 5] = NaN; // one missing joint (y of joint 2, frame 1): the whole joint is written as null
const motion = makeMotion(frames, 20, 'down');
const provenance: Provenance = {
  source: 'generated', created: '2026-12-16T15:00:00.000Z', app: 'MotionScribe 0.1.0', prompt: 'a person waves',
  generator: { id: 'masked_joint2d', title: 'Masked', kind: 'masked' }, seed: 42, duration: 'auto', token_count: 3,
  sampling: { temperature: 1, top_k: 0, top_p: 0.9, guidance_scale: 2, steps: 10 },
  bundle: { id: 'fixtures', title: 'Fixture bundle (random weights)' },
};

describe('motion JSON', () => {
  it('reads back the exact float32 frames and every provenance field', () => {
    const text = JSON.stringify(motionDocument(motion, { units: 'origin: mid-hip', caption: 'waves', provenance }));
    const back = parseMotionFile(text, 30);
    expect(back.format).toBe('MotionScribe motion');
    expect(back.provenance).toEqual(provenance);
    expect(back.caption).toBe('waves');
    expect(back.units).toBe('origin: mid-hip');
    expect(back.motion.fps).toBe(20);
    for (let i = 0; i < frames.length; i++) {
      if (i === 36 + 4 || i === 36 + 5) expect(back.motion.frames[i]).toBeNaN();
      else expect(back.motion.frames[i]).toBe(frames[i]);
    }
  });

  it('writes the fields in a stable order, frames as [x, y] or null', () => {
    const doc = JSON.parse(JSON.stringify(motionDocument(motion, { provenance })));
    expect(Object.keys(doc)).toEqual(['format', 'format_version', 'fps', 'y_axis', 'frames', 'provenance']);
    expect(doc.frames[1][2]).toBeNull();
    expect(doc.frames[0]).toHaveLength(18);
  });

  const bad: [string, (doc: Record<string, unknown>) => void, RegExp][] = [
    ['an unknown format', (d) => { d.format = 'other'; }, /Unknown "format" "other"/],
    ['a missing fps', (d) => { delete d.fps; }, /missing "fps"/],
    ['a frame of 17 joints', (d) => { (d.frames as unknown[][])[0].pop(); }, /field \/frames\/0 must NOT have fewer than 18 items/],
    ['a string coordinate', (d) => { (d.frames as unknown[][][])[0][0] = ['1', 2]; }, /\/frames\/0\/0/],
    ['an unknown provenance field', (d) => { (d.provenance as Record<string, unknown>).colour = 'red'; }, /unknown field "colour"/],
  ];
  for (const [what, spoil, message] of bad) {
    it(`refuses ${what}`, () => {
      const doc = JSON.parse(JSON.stringify(motionDocument(motion, { provenance })));
      spoil(doc);
      let error: unknown;
      try {
        parseMotionFile(JSON.stringify(doc), 20);
      } catch (err) {
        error = err;
      }
      expect(error).toBeInstanceOf(MotionFileError);
      expect((error as Error).message).toMatch(message);
    });
  }
});
