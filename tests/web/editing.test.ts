import { describe, expect, it } from 'vitest';
import {
  canRedo, canUndo, changedFrames, changedTokens, current, editableMask, newStack, partNames, push, redo, stepsForSeconds, undo,
} from '../../web/app/editing';

const C6 = [[9, 10], [2, 3, 4], [0, 14, 15, 16, 17], [1, 8, 11], [5, 6, 7], [12, 13]];

describe('partNames', () => {
  it('names the joint2d_c6 columns by body part, in the config order', () => {
    expect(partNames(C6, 6)).toEqual(['right leg', 'right arm', 'head', 'torso', 'left arm', 'left leg']);
  });
  it('falls back to column numbers without joint groups', () => {
    expect(partNames(undefined, 2)).toEqual(['column 1', 'column 2']);
  });
});

describe('editableMask', () => {
  it('marks the span x columns and nothing else', () => {
    const m = editableMask(5, 3, { start: 1, end: 3, columns: [2] });
    expect(Array.from(m)).toEqual([0, 0, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0, 0, 0, 0]);
  });
  it('no columns selected means every column; the span is clamped', () => {
    const m = editableMask(3, 2, { start: -4, end: 1, columns: [] });
    expect(Array.from(m)).toEqual([1, 1, 0, 0, 0, 0]);
    expect(Array.from(editableMask(2, 2, { start: 1, end: 99, columns: [0, 7] }))).toEqual([0, 0, 1, 0]);
  });
  it('an empty span is an empty mask', () => {
    expect(editableMask(4, 6, { start: 2, end: 2, columns: [] }).every((v) => v === 0)).toBe(true);
  });
});

describe('stepsForSeconds', () => {
  it('covers the span with whole token steps', () => {
    // 20 fps, 4 frames a step: 0.2 s a step.
    expect(stepsForSeconds(0.3, 0.9, 20, 4, 10)).toEqual({ start: 1, end: 5 });
    expect(stepsForSeconds(0.4, 0.8, 20, 4, 10)).toEqual({ start: 2, end: 4 });
    expect(stepsForSeconds(0, 99, 20, 4, 10)).toEqual({ start: 0, end: 10 });
  });
});

describe('changedFrames', () => {
  it('finds the first and last differing frame', () => {
    const a = new Float32Array(12).fill(1);
    const b = a.slice();
    b[4] = 2; // frame 2 (2 values a frame)
    b[9] = 3; // frame 4
    expect(changedFrames(a, b, 2)).toEqual({ first: 2, last: 4 });
  });
  it('NaN equals NaN, identical frames give null', () => {
    const a = new Float32Array([NaN, 1, 2, 3]);
    expect(changedFrames(a, a.slice(), 2)).toBeNull();
  });
  it('a tiny float difference counts', () => {
    const a = new Float32Array([1, 1]);
    const b = new Float32Array([1, Math.fround(1 + 2 ** -23)]);
    expect(changedFrames(a, b, 2)).toEqual({ first: 0, last: 0 });
  });
  it('changedTokens lists differing positions', () => {
    expect(changedTokens(new Int32Array([1, 2, 3]), new Int32Array([1, 5, 3]))).toEqual([1]);
  });
});

describe('edit stack', () => {
  it('undo, redo, and a push after undo drops the redo branch', () => {
    let s = newStack('a');
    expect(canUndo(s)).toBe(false);
    s = push(s, 'b');
    s = push(s, 'c');
    expect(current(s)).toBe('c');
    s = undo(undo(s));
    expect(current(s)).toBe('a');
    expect(current(undo(s))).toBe('a');
    s = redo(s);
    expect(current(s)).toBe('b');
    expect(canRedo(s)).toBe(true);
    s = push(s, 'd');
    expect(canRedo(s)).toBe(false);
    expect(s.states).toEqual(['a', 'b', 'd']);
    expect(current(redo(s))).toBe('d');
  });
});
