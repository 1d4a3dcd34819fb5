// Joint compositing (contracts/README.md, "Joint compositing"; web/engine/compose.ts compositeParts and the
// edit panel's editedFrames): kept joints keep their values bit for bit, an edited part keeps its decoded shape
// and hangs from the kept body's parent joint, and frames the new decode did not change stay as they were.
// The Python twin is held to the same bits by compose.parity.test.ts.
import fc from 'fast-check';
import { describe, expect, it } from 'vitest';
import { BODY_PARTS, COMPOSITING } from '../../web/contracts/editing';
import { editedFrames } from '../../web/app/editing';
import { baseMap, compositeParts } from '../../web/engine/compose';

const PER_FRAME = 36;
const NAMES = BODY_PARTS.map((p) => p.name);
const NON_ROOT = BODY_PARTS.filter((p) => p.parent !== null);
const ROOT = BODY_PARTS.find((p) => p.name === COMPOSITING.root_part)!;

const frames = (count: number) => fc.float32Array({ minLength: count * PER_FRAME, maxLength: count * PER_FRAME, noNaN: true, min: -4, max: 4 });
/** A previous motion, its decode, and a new decode that differs from it on `changed` frames. */
const edit = fc.integer({ min: 2, max: 6 }).chain((T) => fc.record({
  T: fc.constant(T), previous: frames(T), fresh: frames(T), changed: fc.uniqueArray(fc.integer({ min: 0, max: T - 1 }), { minLength: 1, maxLength: T }),
}));
const newDecode = (previous: Float32Array, fresh: Float32Array, changed: number[]) => {
  const out = previous.slice();
  for (const f of changed) out.set(fresh.subarray(f * PER_FRAME, (f + 1) * PER_FRAME), f * PER_FRAME);
  return out;
};
const joint = (a: Float32Array, f: number, j: number) => [a[f * PER_FRAME + 2 * j], a[f * PER_FRAME + 2 * j + 1]];
/** Joint j of `out` sits off `body`'s parent joint as it sits off its parent in `shape` (the part hangs from the body). */
function expectHangs(out: Float32Array, body: Float32Array, shape: Float32Array, f: number, j: number, parent: number) {
  const [ox, oy] = joint(out, f, j);
  const [bx, by] = joint(body, f, parent);
  const [sx, sy] = joint(shape, f, j);
  const [px, py] = joint(shape, f, parent);
  expect(ox - bx).toBeCloseTo(sx - px, 4);
  expect(oy - by).toBeCloseTo(sy - py, 4);
}

describe('compositeParts', () => {
  it('a part edit keeps every other joint bit for bit and the part hangs from the kept parent joint', () => {
    fc.assert(fc.property(edit, fc.constantFrom(...NON_ROOT), ({ T, previous, fresh, changed }, part) => {
      const decoded = newDecode(previous, fresh, changed);
      const out = compositeParts(previous, previous, decoded, [part.name]);
      for (let f = 0; f < T; f++) {
        for (let j = 0; j < 18; j++) {
          const edited = part.joints.includes(j) && changed.includes(f);
          if (!edited) {
            expect(Object.is(out[f * PER_FRAME + 2 * j], previous[f * PER_FRAME + 2 * j])).toBe(true);
            continue;
          }
          // the part's shape relative to its parent is the new decode's
          expectHangs(out, previous, decoded, f, j, part.parent!);
        }
      }
    }));
  });

  it('a torso edit brings the new torso and carries the kept parts along to it', () => {
    fc.assert(fc.property(edit, ({ T, previous, fresh }) => {
      const every = Array.from({ length: T }, (_, f) => f);
      const decoded = newDecode(previous, fresh, every);
      const out = compositeParts(previous, previous, decoded, [COMPOSITING.root_part]);
      for (let f = 0; f < T; f++) {
        for (const j of ROOT.joints) expect(joint(out, f, j)).toEqual(joint(decoded, f, j));
        for (const part of NON_ROOT) {
          for (const j of part.joints) expectHangs(out, decoded, previous, f, j, part.parent!);
        }
      }
    }));
  });

  it('every part edited: the new decode where it changed, the previous motion elsewhere; a column without a part counts as every part', () => {
    fc.assert(fc.property(edit, ({ T, previous, fresh, changed }) => {
      const previousDecoded = previous.map((v) => v + 1);
      const decoded = newDecode(previousDecoded, fresh, changed);
      const out = compositeParts(previous, previousDecoded, decoded, NAMES);
      for (let f = 0; f < T; f++) {
        const want = changed.includes(f) ? decoded : previous;
        expect(Array.from(out.subarray(f * PER_FRAME, (f + 1) * PER_FRAME))).toEqual(Array.from(want.subarray(f * PER_FRAME, (f + 1) * PER_FRAME)));
      }
      expect(Array.from(compositeParts(previous, previousDecoded, decoded, ['column 7']))).toEqual(Array.from(out));
    }));
  });

  it('a continuation takes its new frames as decoded; a shorter decode is refused', () => {
    const previous = Float32Array.from({ length: 2 * PER_FRAME }, (_, i) => i / 10);
    const decoded = Float32Array.from({ length: 3 * PER_FRAME }, (_, i) => (i < 2 * PER_FRAME ? i / 10 : -i));
    expect(Array.from(compositeParts(previous, previous, decoded, ['right arm']))).toEqual(Array.from(decoded));
    expect(() => compositeParts(decoded, decoded, previous, ['right arm'])).toThrow(/at least as long/);
  });
});

describe('editedFrames (the edit panel)', () => {
  const previous = Float32Array.from({ length: 2 * PER_FRAME }, (_, i) => i / 7);
  const decoded = previous.map((v, i) => (i < PER_FRAME ? v : v + 0.5 + i / 100));   // a new pose, not only a shift
  it('composites a part edit and keeps the whole decode beside it', () => {
    const shown = editedFrames({ frames: previous }, decoded, ['left leg'], true);
    expect(shown.decoded).toBe(decoded);
    const legs = BODY_PARTS.find((p) => p.name === 'left leg')!.joints;
    for (let j = 0; j < 18; j++) {
      const same = joint(shown.frames, 1, j).every((v, k) => v === joint(previous, 1, j)[k]);
      expect(same).toBe(!legs.includes(j));
    }
  });
  it('turned off, or a shorter rewrite, shows the new decode as it is', () => {
    expect(editedFrames({ frames: previous }, decoded, ['left leg'], false)).toEqual({ frames: decoded });
    expect(editedFrames({ frames: previous }, decoded.subarray(0, PER_FRAME), NAMES, true)).toEqual({ frames: decoded.subarray(0, PER_FRAME) });
  });
});

describe('baseMap', () => {
  it('sets a composed segment part columns back to its base tokens, except on seam steps', () => {
    const tokens = Int32Array.from({ length: 6 * 2 }, (_, i) => 100 + i);
    const base = Int32Array.from({ length: 4 * 2 }, (_, i) => i);
    const out = baseMap(tokens, 2, [{ start: 2, base, columns: [1] }], [{ boundary: 2, startStep: 1, endStep: 3, windowStart: 0, windowEnd: 6 }]);
    // steps 2..5 are the segment; step 2 is in the seam, so steps 3, 4, 5 of column 1 come from base steps 1, 2, 3
    expect(Array.from(out)).toEqual([100, 101, 102, 103, 104, 105, 106, 3, 108, 5, 110, 7]);
  });
});
