// Span and part editing of a masked generator's motion (issue #17 item 1): the pure parts. A selection
// (a token-step span and a set of token-map columns) becomes the inpainting mask over [timeSteps x columns],
// decoded frames before and after an edit give the changed frame range, and an undo/redo stack keeps edits.
import { columnPartNames } from '../contracts/editing';
import { compositeParts } from '../engine/compose';

/** A body-part name for each column, from the tokenizer's joint groups (contracts/editing.json body_parts). */
export const partNames = columnPartNames;

export interface Selection {
  /** First selected token step. */
  start: number;
  /** One past the last selected token step. */
  end: number;
  /** Selected columns; empty = every column. */
  columns: readonly number[];
}

/** The inpainting mask, flat [timeSteps * columns]: 1 where the selection is (editable), 0 where tokens are kept. */
export function editableMask(timeSteps: number, columns: number, sel: Selection): Uint8Array {
  const start = Math.max(0, Math.min(timeSteps, Math.floor(sel.start)));
  const end = Math.max(start, Math.min(timeSteps, Math.floor(sel.end)));
  const cols = sel.columns.length ? sel.columns.filter((c) => c >= 0 && c < columns) : Array.from({ length: columns }, (_, c) => c);
  const mask = new Uint8Array(timeSteps * columns);
  for (let t = start; t < end; t++) for (const c of cols) mask[t * columns + c] = 1;
  return mask;
}

/** Token steps covering a span in seconds (`downsample` frames a step): [floor(start), ceil(end)). */
export function stepsForSeconds(startS: number, endS: number, fps: number, downsample: number, timeSteps: number): { start: number; end: number } {
  const perStep = downsample / fps;
  const start = Math.max(0, Math.min(timeSteps, Math.floor(startS / perStep + 1e-9)));
  const end = Math.max(start, Math.min(timeSteps, Math.ceil(endS / perStep - 1e-9)));
  return { start, end };
}

/** First and last frame (inclusive) whose values differ bit-for-bit (NaN equal to NaN), or null when none do. */
export function changedFrames(before: Float32Array, after: Float32Array, valuesPerFrame: number): { first: number; last: number } | null {
  const a = new Uint32Array(before.buffer, before.byteOffset, before.length);
  const b = new Uint32Array(after.buffer, after.byteOffset, after.length);
  const frames = Math.max(a.length, b.length) / valuesPerFrame;
  let first = -1;
  let last = -1;
  for (let f = 0; f < frames; f++) {
    let differs = false;
    for (let i = f * valuesPerFrame; i < (f + 1) * valuesPerFrame && !differs; i++) differs = i >= a.length || i >= b.length || a[i] !== b[i];
    if (differs) {
      if (first < 0) first = f;
      last = f;
    }
  }
  return first < 0 ? null : { first, last };
}

/** Positions (flat) where two token maps differ. */
export function changedTokens(before: Int32Array, after: Int32Array): number[] {
  const out: number[] = [];
  for (let i = 0; i < Math.max(before.length, after.length); i++) if (before[i] !== after[i]) out.push(i);
  return out;
}

/** An undo/redo stack: `states[index]` is the current one; pushing drops what was undone. */
export interface EditStack<T> { states: readonly T[]; index: number }

export function newStack<T>(initial: T): EditStack<T> {
  return { states: [initial], index: 0 };
}
export function current<T>(s: EditStack<T>): T {
  return s.states[s.index];
}
export function push<T>(s: EditStack<T>, state: T): EditStack<T> {
  return { states: [...s.states.slice(0, s.index + 1), state], index: s.index + 1 };
}
export function canUndo<T>(s: EditStack<T>): boolean {
  return s.index > 0;
}
export function canRedo<T>(s: EditStack<T>): boolean {
  return s.index < s.states.length - 1;
}
export function undo<T>(s: EditStack<T>): EditStack<T> {
  return canUndo(s) ? { states: s.states, index: s.index - 1 } : s;
}
export function redo<T>(s: EditStack<T>): EditStack<T> {
  return canRedo(s) ? { states: s.states, index: s.index + 1 } : s;
}

/** A masked map extended by `extra` steps at the end: the old tokens kept, the new steps editable (continuation by inpainting). */
export function extendedMap(tokens: Int32Array, columns: number, extra: number): { tokens: Int32Array; editable: Uint8Array } {
  const out = new Int32Array(tokens.length + extra * columns);
  out.set(tokens);
  const editable = new Uint8Array(out.length);
  editable.fill(1, tokens.length);
  return { tokens: out, editable };
}

/** Token steps for `seconds` more motion (at least one). */
export function stepsFor(seconds: number, fps: number, downsample: number): number {
  return Math.max(1, Math.round((seconds * fps) / downsample));
}

/**
 * The frames an edit shows (contracts/README.md, "Joint compositing"): with `composite`, the joints outside
 * the `edited` parts from the motion shown before and the edited parts re-attached to it, on the frames the
 * new decode changed; without it (or when the edit made a shorter motion, an autoregressive rewrite), the
 * new decode as it is. `decoded` is kept beside a composite, so the next edit compares decodes with decodes.
 */
export function editedFrames(previous: { frames: Float32Array; decoded?: Float32Array }, decoded: Float32Array,
  edited: readonly string[], composite: boolean): { frames: Float32Array; decoded?: Float32Array } {
  if (!composite || decoded.length < previous.frames.length) return { frames: decoded };
  return { frames: compositeParts(previous.frames, previous.decoded ?? previous.frames, decoded, edited), decoded };
}
