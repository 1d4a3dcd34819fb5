// Uploaded motion files: the clips.json-entry format, a bare frames array, and the errors people see.
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { describe, expect, it } from 'vitest';
import { makeMotion } from '../../web/app/motion';
import { MAX_FILE_BYTES, MAX_FILE_FRAMES, MotionFileError, motionFileText, parseMotionFile, readMotionFile } from '../../web/app/motionFile';

const frame = (x = 0.1, y = -0.2) => Array.from({ length: 18 }, (_, j) => [x + j / 100, y]);
const parse = (value: unknown, fps = 20) => parseMotionFile(typeof value === 'string' ? value : JSON.stringify(value), fps);
const failure = (value: unknown) => {
  try {
    parse(value);
  } catch (err) {
    expect(err).toBeInstanceOf(MotionFileError);
    return (err as Error).message;
  }
  throw new Error('the file was accepted');
};

describe('parseMotionFile', () => {
  it('reads a clips.json entry: frames, fps and caption', () => {
    const file = parse({ id: 'walk', caption: 'a person walks', fps: 30, frames: [frame(), frame(0.2)] });
    expect(file.motion.frameCount).toBe(2);
    expect(file.motion.fps).toBe(30);
    expect(file.caption).toBe('a person walks');
    expect(file.id).toBe('walk');
    expect(file.motion.frames[36 + 2]).toBeCloseTo(0.21, 6); // frame 1, joint 1, x
    expect(file.motion.yAxis).toBe('down');
  });

  it('reads a bare frames array at the bundle frame rate', () => {
    const file = parse([frame(), frame(), frame()], 20);
    expect(file.motion.frameCount).toBe(3);
    expect(file.motion.fps).toBe(20);
  });

  it('reads the shipped dataset clips', () => {
    const clips = JSON.parse(readFileSync(path.resolve(__dirname, '../../public/data/clips.json'), 'utf8'));
    const file = parse(clips[0]);
    expect(file.motion.frameCount).toBe(clips[0].frames.length);
  });

  it('names what is wrong, and where', () => {
    expect(failure('{"frames": [')).toMatch(/not valid JSON/);
    expect(failure({ motion: [] })).toMatch(/Expected \{"fps": number, "frames"/);
    expect(failure('42')).toMatch(/Expected/);
    expect(failure({ frames: [] })).toMatch(/non-empty array/);
    expect(failure({ frames: [frame(), frame().slice(0, 17)] })).toMatch(/frames\[1\] has 17 joints; each frame must be 18 \[x, y\] pairs/);
    expect(failure({ frames: [[1, 2]] })).toMatch(/frames\[0\] has 2 joints/);
    const holed = frame();
    holed[5] = null as unknown as number[];
    expect(failure({ frames: [holed] })).toMatch(/frames\[0\]\[5\] \(left_shoulder\) must be \[x, y\] with two finite numbers, got null/);
    const text = frame();
    text[0] = ['0.1', 0.2] as unknown as number[];
    expect(failure({ frames: [text] })).toMatch(/frames\[0\]\[0\] \(nose\)/);
    expect(failure({ fps: -1, frames: [frame()] })).toMatch(/"fps" must be a positive number, got -1/);
    expect(failure({ fps: 'fast', frames: [frame()] })).toMatch(/"fps" must be a positive number/);
    expect(failure({ frames: new Array(MAX_FILE_FRAMES + 1).fill(0) })).toMatch(/at most 12000 are accepted/);
  });

  it('refuses a file over the size limit before parsing it', async () => {
    const big = { size: MAX_FILE_BYTES + 1, text: async () => { throw new Error('should not be read'); } } as unknown as Blob;
    await expect(readMotionFile(big, 20)).rejects.toThrow(/at most 32 MB/);
    await expect(readMotionFile(new Blob([JSON.stringify({ frames: [frame()] })]), 20)).resolves.toMatchObject({ motion: { frameCount: 1 } });
  });

  it('round-trips what the app downloads', () => {
    const motion = makeMotion(Float32Array.from({ length: 72 }, (_, i) => i / 7), 20);
    const back = parse(motionFileText(motion, 'x'));
    expect(back.caption).toBe('x');
    expect(back.motion.fps).toBe(20);
    back.motion.frames.forEach((v, i) => expect(v).toBeCloseTo(motion.frames[i], 5));
  });
});
