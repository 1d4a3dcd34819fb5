// Chained and composed generation with the masked generator (contracts/README.md, "Editing, chaining and
// composing"): each segment from its base prompt, its part columns inpainted under its part prompt, the
// segments' maps joined along time and every seam in-betweened unconditionally. Only the sampler of
// sampling.ts draws, each call from its own seeded PRNG, so a seed gives export/motionscribe/editing_bundle.py's tokens.
import { BODY_PARTS, CHAIN, COMPOSITING } from '../contracts/editing';
import { VALUES_PER_FRAME } from '../contracts/skeleton';
import type { MaskedRequest } from './generators';
import { mulberry32, type SamplingOptions } from './sampling';
import type { TextCondition } from './text';

const seedPlus = (seed: number, offset: number) => Number(BigInt.asUintN(32, BigInt(seed) + BigInt(offset)));

/** Segment i's base seed s+2i and part seed s+2i+1, seam j's s+2n+j (mod 2^32). */
export function chainSeeds(seed: number, segments: number): { base: number[]; part: number[]; seams: number[] } {
  const each = Array.from({ length: segments }, (_, i) => i);
  return {
    base: each.map((i) => seedPlus(seed, 2 * i)),
    part: each.map((i) => seedPlus(seed, 2 * i + 1)),
    seams: each.slice(0, -1).map((j) => seedPlus(seed, 2 * segments + j)),
  };
}

/** A seam's inpainting: steps [startStep, endStep) of every column editable, inside the window [windowStart, windowEnd). */
export interface SeamWindow { boundary: number; startStep: number; endStep: number; windowStart: number; windowEnd: number }

/** The seam windows between consecutive segments of `lengths` tokens each. */
export function seamWindows(lengths: readonly number[], seamTokens = CHAIN.seam_tokens, contextTokens = CHAIN.context_tokens): SeamWindow[] {
  const total = lengths.reduce((a, b) => a + b, 0);
  const out: SeamWindow[] = [];
  let boundary = 0;
  for (let j = 0; j + 1 < lengths.length; j++) {
    boundary += lengths[j];
    const left = Math.min(seamTokens, Math.floor(lengths[j] / 2));
    const right = Math.min(seamTokens, Math.floor(lengths[j + 1] / 2));
    out.push({
      boundary, startStep: boundary - left, endStep: boundary + right,
      windowStart: Math.max(0, boundary - left - contextTokens), windowEnd: Math.min(total, boundary + right + contextTokens),
    });
  }
  return out;
}

/** Flat [timeSteps * columns]: 1 on every step of `selected` columns. */
export function columnMask(timeSteps: number, columns: number, selected: readonly number[]): Uint8Array {
  const mask = new Uint8Array(timeSteps * columns);
  for (let t = 0; t < timeSteps; t++) for (const c of selected) mask[t * columns + c] = 1;
  return mask;
}

/** The uncond row alone: the same text states with an all-zero mask (only the null slot is attended). */
export function unconditional(text: TextCondition): TextCondition {
  return { ...text, mask: text.mask.map(() => 0) };
}

export interface PlannedSegment {
  base: TextCondition;
  /** Token count for the base prompt (auto duration already resolved). */
  length: number;
  part?: { text: TextCondition; columns: readonly number[] };
}

/** The masked generator as the chain uses it (MaskedGenerator.generate). */
export interface MaskedSampler {
  generate(text: TextCondition, request: MaskedRequest, opts: SamplingOptions, rng: ReturnType<typeof mulberry32>): Promise<Int32Array>;
}

export interface ChainTokens {
  /** Flat [sum of lengths, columns] codes: may exceed the generator's max_tokens (decode it whole). */
  tokens: Int32Array;
  /** `tokens` with each composed segment's part columns as its base made them (baseMap); null without a part. */
  baseTokens: Int32Array | null;
  seeds: ReturnType<typeof chainSeeds>;
  seams: SeamWindow[];
}

/** Model calls a chain makes (for progress): steps per segment, per part and per seam. */
export function chainCalls(segments: readonly PlannedSegment[], steps: number): number {
  const parts = segments.filter((s) => s.part).length;
  return steps * (segments.length + parts + Math.max(0, segments.length - 1));
}

export async function generateChain(segments: readonly PlannedSegment[], columns: number, seed: number,
  opts: SamplingOptions & { steps: number }, sampler: MaskedSampler): Promise<ChainTokens> {
  const seeds = chainSeeds(seed, segments.length);
  const maps: Int32Array[] = [];
  const composed: { start: number; base: Int32Array; columns: readonly number[] }[] = [];
  let start = 0;
  for (const [i, segment] of segments.entries()) {
    let map = await sampler.generate(segment.base, { length: segment.length, steps: opts.steps }, opts, mulberry32(seeds.base[i]));
    if (segment.part) {
      composed.push({ start, base: map, columns: segment.part.columns });
      map = await sampler.generate(segment.part.text, {
        length: segment.length, steps: opts.steps, kept: map, editable: columnMask(segment.length, columns, segment.part.columns),
      }, opts, mulberry32(seeds.part[i]));
    }
    maps.push(map);
    start += segment.length;
  }
  const tokens = new Int32Array(maps.reduce((n, m) => n + m.length, 0));
  maps.reduce((at, m) => (tokens.set(m, at), at + m.length), 0);

  const seams = seamWindows(segments.map((s) => s.length));
  const seamOpts = { ...opts, guidance: 1 };
  for (const [j, w] of seams.entries()) {
    const length = w.windowEnd - w.windowStart;
    const editable = new Uint8Array(length * columns);
    editable.fill(1, (w.startStep - w.windowStart) * columns, (w.endStep - w.windowStart) * columns);
    const window = await sampler.generate(unconditional(segments[j + 1].base), {
      length, steps: opts.steps, kept: tokens.slice(w.windowStart * columns, w.windowEnd * columns), editable,
    }, seamOpts, mulberry32(seeds.seams[j]));
    tokens.set(window, w.windowStart * columns);
  }
  const ran = seams.filter((w) => w.endStep > w.startStep);
  return { tokens, baseTokens: composed.length ? baseMap(tokens, columns, composed, ran) : null, seeds, seams };
}

/**
 * The window an inpainting of a map longer than `maxTokens` runs in (the generator reads at most that many
 * steps): every editable step inside, centred where it can be, clipped to the map. Null when the editable
 * steps span more than `maxTokens` (or none is editable: then nothing runs).
 */
export function inpaintWindow(editable: Uint8Array, columns: number, maxTokens: number): { start: number; end: number } | null {
  const steps = editable.length / columns;
  let first = -1;
  let last = -1;
  for (let i = 0; i < editable.length; i++) {
    if (!editable[i]) continue;
    if (first < 0) first = Math.floor(i / columns);
    last = Math.floor(i / columns);
  }
  const width = Math.min(maxTokens, steps);
  if (first < 0 || last - first + 1 > width) return null;
  const start = Math.max(0, Math.min(steps - width, first - Math.floor((width - (last - first + 1)) / 2)));
  return { start, end: start + width };
}

/**
 * Joint compositing (contracts/README.md, "Joint compositing"), flat [T, 18, 2] frames: where `decoded`
 * differs from `previousDecoded` (bit for bit), the kept parts come from `previous` and the edited parts from
 * `decoded`, every non-root part moved so its parent joint sits where the body (the root part, kept or
 * edited) has it; every other frame is `previous` as it was, and frames past its end (a continuation) are
 * `decoded`'s. A name in `edited` that is no body part (a column without one) counts as every part.
 * Float32 arithmetic as export/motionscribe/editing.py's composite_parts, so both give the same bits.
 */
export function compositeParts(previous: Float32Array, previousDecoded: Float32Array, decoded: Float32Array,
  edited: readonly string[]): Float32Array {
  const perFrame = VALUES_PER_FRAME;
  if (previous.length !== previousDecoded.length || decoded.length < previous.length || previous.length % perFrame !== 0) {
    throw new Error(`Compositing needs the previous frames and decode of one length and a new decode at least as long (${previous.length}, ${previousDecoded.length}, ${decoded.length} values)`);
  }
  const names = BODY_PARTS.map((p) => p.name);
  const chosen = new Set(edited.every((e) => names.includes(e)) ? edited : names);
  const out = new Float32Array(decoded.length);
  out.set(previous);
  out.set(decoded.subarray(previous.length), previous.length);
  if (chosen.size === 0) return out;
  const newBits = new Uint32Array(decoded.buffer, decoded.byteOffset, previous.length);
  const oldBits = new Uint32Array(previousDecoded.buffer, previousDecoded.byteOffset, previousDecoded.length);
  const rootEdited = chosen.has(COMPOSITING.root_part);
  const body = rootEdited ? decoded : previous;
  for (let f = 0; f < previous.length / perFrame; f++) {
    const at = f * perFrame;
    let differs = false;
    for (let i = at; i < at + perFrame && !differs; i++) differs = newBits[i] !== oldBits[i];
    if (!differs) continue;
    for (const part of BODY_PARTS) {
      const fromDecode = part.name === COMPOSITING.root_part ? rootEdited : chosen.has(part.name);
      const source = fromDecode ? decoded : previous;
      const copied = part.parent === null || fromDecode === rootEdited;
      for (const j of part.joints) {
        for (let k = 0; k < 2; k++) {
          const v = source[at + 2 * j + k];
          if (copied) out[at + 2 * j + k] = v;
          else {
            const p = at + 2 * part.parent! + k;
            out[at + 2 * j + k] = Math.fround(v + Math.fround(body[p] - source[p]));
          }
        }
      }
    }
  }
  return out;
}

/** The chained map with every composed segment's part columns set back to its base tokens, except on the steps a seam regenerated. */
export function baseMap(tokens: Int32Array, columns: number, segments: readonly { start: number; base: Int32Array; columns: readonly number[] }[],
  seams: readonly SeamWindow[]): Int32Array {
  const out = tokens.slice();
  const inSeam = new Uint8Array(tokens.length / columns);
  for (const w of seams) inSeam.fill(1, w.startStep, w.endStep);
  for (const s of segments) {
    for (let t = 0; t < s.base.length / columns; t++) {
      if (inSeam[s.start + t]) continue;
      for (const c of s.columns) out[(s.start + t) * columns + c] = s.base[t * columns + c];
    }
  }
  return out;
}
