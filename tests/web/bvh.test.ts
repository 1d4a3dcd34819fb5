// The browser's BVH import (web/import/bvh.ts, web/import/rigMap.ts) against the Python pipeline: the same
// rig maps (contracts/rigs), the same 2D motion for the golden's synthetic clips
// (tests/fixtures/golden/bvh_import.json, written by `cd export && uv run python -m motionscribe.data.bvh_golden`),
// and a typed BvhError for any malformed text, never another exception.
import { readFileSync, readdirSync } from 'node:fs';
import path from 'node:path';
import fc from 'fast-check';
import { describe, expect, it } from 'vitest';
import { MotionFileError, readMotionFiles } from '../../web/app/motionFile';
import { VALUES_PER_FRAME } from '../../web/contracts/skeleton';
import {
  BvhError, MAX_FRAME_TIME, MAX_MAGNITUDE, MAX_SOURCE_FRAMES, MIN_FRAME_TIME, bvhToMotion, nearestRotation, parseBvh,
} from '../../web/import/bvh';
import { BUILTIN_RIG_MAPS, RigMapError, rigMapFromJson } from '../../web/import/rigMap';

interface GoldenCase { name: string; rig: string; source_fps: number; fps: number; bvh: string; frames: number[][][] }
const GOLDEN: { cases: GoldenCase[] } = JSON.parse(readFileSync(path.resolve(__dirname, '../fixtures/golden/bvh_import.json'), 'utf8'));
const RIG_DIR = path.resolve(__dirname, '../../contracts/rigs');
const TOLERANCE = 1e-6; // float64 on both sides, float32 out (measured worst: 5e-10, the golden's 9 digits)

describe('BVH import parity with the Python pipeline', () => {
  for (const c of GOLDEN.cases) {
    it(`reproduces ${c.name}`, () => {
      const m = bvhToMotion(c.bvh, { fps: c.fps });
      expect(m.rig).toBe(c.rig);
      expect(m.sourceFps).toBeCloseTo(c.source_fps, 9);
      expect(m.frameCount).toBe(c.frames.length);
      let worst = 0;
      c.frames.forEach((joints, t) => joints.forEach(([x, y], j) => {
        worst = Math.max(worst, Math.abs(m.frames[t * VALUES_PER_FRAME + j * 2] - x), Math.abs(m.frames[t * VALUES_PER_FRAME + j * 2 + 1] - y));
      }));
      expect(worst).toBeLessThan(TOLERANCE);
    });
  }
});

describe('rig maps', () => {
  it('are the contract files, less index-based ones', () => {
    const files = readdirSync(RIG_DIR).filter((f) => f.endsWith('.json')).sort();
    const byName = files.map((f) => JSON.parse(readFileSync(path.join(RIG_DIR, f), 'utf8')))
      .filter((spec) => Object.values(spec.joints).every((v) => typeof v === 'string'));
    expect(BUILTIN_RIG_MAPS.map((r) => r.name)).toEqual(byName.map((s) => s.name));
    expect(BUILTIN_RIG_MAPS.map((r) => r.name)).toEqual(['bandai', 'cmu', 'mixamo']);
  });

  it('are validated against the schema', () => {
    expect(() => rigMapFromJson({ joints: { neck: 'Neck' } }, 'mine')).toThrow(RigMapError);
    expect(() => rigMapFromJson({ ...BUILTIN_RIG_MAPS[1], up: 'sideways' }, 'mine')).toThrow(/Rig map mine/);
  });

  it('a skeleton no map covers names the missing joints, not its End Sites', () => {
    const text = GOLDEN.cases[0].bvh.replace(/JOINT LeftArm\b/, 'JOINT arm_upper_l').replace(/JOINT Head\b/, 'JOINT skull');
    let message = '';
    try {
      bvhToMotion(text, { fps: 20 });
    } catch (err) {
      expect(err).toBeInstanceOf(BvhError);
      message = (err as Error).message;
    }
    expect(message).toMatch(/cmu lacks Head, LeftArm/);
    expect(message).toMatch(/arm_upper_l/);
    expect(message).not.toMatch(/_End/);
  });

  it('picks a user map passed in', () => {
    const text = GOLDEN.cases[0].bvh.replace(/\bLeftArm\b/g, 'arm_upper_l');
    const cmu = BUILTIN_RIG_MAPS.find((r) => r.name === 'cmu')!;
    const mine = { ...cmu, name: 'mine', joints: { ...cmu.joints, left_shoulder: 'arm_upper_l' } };
    const m = bvhToMotion(text, { fps: 20, rigMaps: [mine] });
    expect(m.rig).toBe('mine');
    const ref = bvhToMotion(GOLDEN.cases[0].bvh, { fps: 20 });
    expect(Array.from(m.frames)).toEqual(Array.from(ref.frames));
  });
});

describe('nearest rotation', () => {
  it('is the identity for a scaled identity and orthonormal for a skewed matrix', () => {
    const r = nearestRotation(Float64Array.from([2, 0, 0, 0, 2, 0, 0, 0, 2]));
    r.forEach((v, i) => expect(v).toBeCloseTo([1, 0, 0, 0, 1, 0, 0, 0, 1][i], 12));
    const s = nearestRotation(Float64Array.from([0.9, 0.3, 0, -0.2, 1.1, 0.1, 0.05, 0, -0.8]));
    for (let a = 0; a < 3; a++) for (let b = 0; b < 3; b++) {
      const d = s[a] * s[b] + s[3 + a] * s[3 + b] + s[6 + a] * s[6 + b];
      expect(d).toBeCloseTo(a === b ? 1 : 0, 10);
    }
    const det = s[0] * (s[4] * s[8] - s[5] * s[7]) - s[1] * (s[3] * s[8] - s[5] * s[6]) + s[2] * (s[3] * s[7] - s[4] * s[6]);
    expect(det).toBeCloseTo(1, 10);
  });
});

describe('malformed BVH', () => {
  const valid = GOLDEN.cases[0].bvh;
  const tokens = valid.split(/(\s+)/);
  const junk = ['{', '}', 'nan', 'NaN', 'Infinity', '-inf', '1e999', '1e-999', '-', 'ROOT', 'JOINT', 'End', 'Site', 'OFFSET',
    'CHANNELS', '7', '-3', 'MOTION', 'Frames:', 'Frame', 'Time:', '0', '0.0', '99999999', 'Qrotation', 'Xposition', '', '\u0000', '😀'];

  function check(text: string): void {
    try {
      const m = bvhToMotion(text, { fps: 20, maxFrames: 2000 });
      expect(m.frames.length).toBe(m.frameCount * VALUES_PER_FRAME);
      expect(m.frames.every(Number.isFinite)).toBe(true);
    } catch (err) {
      if (!(err instanceof BvhError)) throw err;
      expect(err.message.length).toBeGreaterThan(0);
      expect(err.message.length).toBeLessThan(1500);
    }
  }

  it('gives a BvhError or a finite motion for arbitrary text', () => {
    fc.assert(fc.property(fc.string({ maxLength: 400 }), (s) => check(s)), { seed: 2112, numRuns: 300 });
    fc.assert(fc.property(fc.string({ maxLength: 200 }), (s) => check(`HIERARCHY\nROOT Hips\n{\n${s}\nMOTION\n${s}`)), { seed: 2113, numRuns: 300 });
  });

  it('gives a BvhError or a finite motion for truncated and mutated clips', () => {
    fc.assert(fc.property(fc.nat(valid.length), (n) => check(valid.slice(0, n))), { seed: 2114, numRuns: 300 });
    const mutation = fc.array(fc.tuple(fc.nat(tokens.length - 1), fc.constantFrom(...junk)), { minLength: 1, maxLength: 4 });
    fc.assert(fc.property(mutation, (edits) => {
      const t = [...tokens];
      for (const [i, w] of edits) t[i] = /\s/.test(t[i]) ? t[i] : w;
      check(t.join(''));
    }), { seed: 2115, numRuns: 400 });
  });

  it("keeps the Python reader's limits", () => {
    const py = readFileSync(path.resolve(__dirname, '../../export/motionscribe/data/bvh.py'), 'utf8');
    expect(Number(/^MAX_MAGNITUDE = (\S+)$/m.exec(py)?.[1])).toBe(MAX_MAGNITUDE);
    const [, lo, hi] = /^MIN_FRAME_TIME, MAX_FRAME_TIME = (\S+), (\S+)$/m.exec(py) ?? [];
    expect([Number(lo), Number(hi)]).toEqual([MIN_FRAME_TIME, MAX_FRAME_TIME]);
    expect(() => parseBvh(valid.replace(/OFFSET 0\.0000 0\.0000 0\.0000/, 'OFFSET 2e9 0 0'))).toThrow(/beyond ±1e\+9/);
    expect(() => parseBvh(valid.replace('Frame Time: 0.0333333', 'Frame Time: 61'))).toThrow(/0.0001 to 60/);
  });

  it('names what is wrong', () => {
    expect(() => parseBvh('')).toThrow(/No MOTION section/);
    expect(() => parseBvh('HIERARCHY\nROOT a\n{\nOFFSET 0 0 x\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n')).toThrow(/OFFSET of a: "x" is not a number/);
    expect(() => parseBvh(valid.replace('Frame Time: 0.0333333', 'Frame Time: 0'))).toThrow(/Bad Frame Time/);
    expect(() => parseBvh(valid.replace(/Frames: \d+/, 'Frames: 999'))).toThrow(/MOTION has \d+ values, expected 999 frames/);
    expect(() => bvhToMotion(valid, { fps: 20, maxFrames: 5 })).toThrow(/24 at 20 fps: more than the 5 accepted/);
    expect(() => parseBvh(valid.replace(/Frames: \d+/, 'Frames: 999999999'))).toThrow(`at most ${MAX_SOURCE_FRAMES} are read`);
  });
});

describe('opening a .bvh file in the app', () => {
  it('becomes a motion at the bundle rate', async () => {
    const c = GOLDEN.cases[1];
    const file = Object.assign(new Blob([c.bvh]), { name: 'Greeting.BVH' });
    const opened = await readMotionFiles([file], 20);
    expect(opened.motion.frameCount).toBe(c.frames.length);
    expect(opened.motion.fps).toBe(20);
    expect(opened.format).toMatch(/BVH \(mixamo rig/);
    expect(opened.units).toMatch(/dataset pipeline/);
  });

  it('reports a broken BVH as a MotionFileError', async () => {
    const file = Object.assign(new Blob(['HIERARCHY\nROOT\n']), { name: 'broken.bvh' });
    await expect(readMotionFiles([file], 20)).rejects.toThrow(MotionFileError);
    const two = [file, Object.assign(new Blob(['x']), { name: 'b.bvh' })];
    await expect(readMotionFiles(two, 20)).rejects.toThrow(/one BVH file at a time/);
  });
});
