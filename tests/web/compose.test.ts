// Chained and composed generation through the engine on the fixture bundle (contracts/README.md, "Editing,
// chaining and composing"): built from plain and inpainting requests with the contract's seeds, seams
// in-betweened only inside their windows, the whole map decoded once; and the requests it refuses.
import path from 'node:path';
import { beforeAll, describe, expect, it } from 'vitest';
import { BODY_PARTS, CHAIN } from '../../web/contracts/editing';
import { GenerateRequestError, TextInputError, type ChainRequest, type GenerateRequest } from '../../web/engine/api';
import { chainSeeds, columnMask, compositeParts, inpaintWindow, seamWindows } from '../../web/engine/compose';
import { Engine } from '../../web/engine/engine';
import { fileLoader } from './fileLoader';

const MANIFEST = path.resolve(__dirname, '../../public/models/fixtures/manifest.json');
const C = 6;
const RIGHT_ARM = 1; // fixture joint2d columns: right leg, right arm, head, torso, left arm, left leg
let engine: Engine;
beforeAll(async () => {
  engine = await Engine.load(MANIFEST, { loader: fileLoader(), runtime: { numThreads: 1 } });
});

const settings = { generator: 'masked_joint2d', steps: 4 };
const plain = (text: string, seconds: number, seed: number, extra: Partial<GenerateRequest> = {}) =>
  engine.generate({ ...settings, text, seconds, seed, ...extra });
const rows = (tokens: Int32Array, from: number, to: number) => Array.from(tokens.slice(from * C, to * C));

describe('chain plan', () => {
  it('seeds segments, parts and seams as the contract says, mod 2^32', () => {
    expect(chainSeeds(10, 3)).toEqual({ base: [10, 12, 14], part: [11, 13, 15], seams: [16, 17] });
    expect(chainSeeds(2 ** 32 - 1, 1)).toEqual({ base: [2 ** 32 - 1], part: [0], seams: [] });
  });
  it('puts seam windows around each boundary, halved for short segments and clipped to the map', () => {
    expect(seamWindows([10, 20, 3], 2, 6)).toEqual([
      { boundary: 10, startStep: 8, endStep: 12, windowStart: 2, windowEnd: 18 },
      { boundary: 30, startStep: 28, endStep: 31, windowStart: 22, windowEnd: 33 },
    ]);
    expect(seamWindows([1, 1], 2, 6)).toEqual([{ boundary: 1, startStep: 1, endStep: 1, windowStart: 0, windowEnd: 2 }]);
  });
  it('an inpainting window past max_tokens holds every editable step, centred and clipped to the map', () => {
    const mask = (steps: number, from: number, to: number) => { const m = new Uint8Array(steps * 2); m.fill(1, from * 2, to * 2); return m; };
    expect(inpaintWindow(mask(100, 40, 50), 2, 20)).toEqual({ start: 35, end: 55 });
    expect(inpaintWindow(mask(100, 2, 5), 2, 20)).toEqual({ start: 0, end: 20 });
    expect(inpaintWindow(mask(100, 95, 100), 2, 20)).toEqual({ start: 80, end: 100 });
    expect(inpaintWindow(mask(100, 10, 31), 2, 20)).toBeNull();
    expect(inpaintWindow(mask(100, 0, 0), 2, 20)).toBeNull();
  });
  it('a column mask covers every step of the chosen columns', () => {
    expect(Array.from(columnMask(2, 3, [0, 2]))).toEqual([1, 0, 1, 1, 0, 1]);
  });
});

describe('engine.chain on the fixture bundle', () => {
  it('one segment without a part is exactly a plain generation with the same seed', async () => {
    const chained = await engine.chain({ ...settings, seed: 5, segments: [{ text: 'a person walks forward', seconds: 2 }] });
    const single = await plain('a person walks forward', 2, 5);
    expect(Array.from(chained.tokens)).toEqual(Array.from(single.tokens));
    expect(Array.from(chained.frames)).toEqual(Array.from(single.frames));
    expect(chained.composition).toEqual({
      segments: [{ text: 'a person walks forward', seconds: 2, startStep: 0, endStep: 10, startFrame: 0, endFrame: 40, seed: 5 }],
      seams: [],
    });
  });

  it('an autoregressive generator takes a chain of one plain segment, as a plain generation', async () => {
    const chained = await engine.chain({ generator: 'ar_conv2d', seed: 6, segments: [{ text: 'a person bows', seconds: 1.6 }] });
    const single = await engine.generate({ generator: 'ar_conv2d', text: 'a person bows', seconds: 1.6, seed: 6 });
    expect(Array.from(chained.tokens)).toEqual(Array.from(single.tokens));
    expect(chained.composition!.segments).toEqual([{ text: 'a person bows', seconds: 1.6, startStep: 0, endStep: 8, startFrame: 0, endFrame: 32, seed: 6 }]);
  });

  it('composition: the base from seed s, then the part columns inpainted under the part prompt with seed s+1', async () => {
    const chained = await engine.chain({
      ...settings, seed: 7, segments: [{ text: 'a person walks forward', seconds: 3, part: { text: 'waving the right hand', parts: ['right arm'] } }],
    });
    const base = await plain('a person walks forward', 3, 7);
    const composed = await plain('waving the right hand', 3, 8, {
      tokenCount: 15, inpaint: { tokens: base.tokens, editable: columnMask(15, C, [RIGHT_ARM]) },
    });
    expect(Array.from(chained.tokens)).toEqual(Array.from(composed.tokens));
    for (let i = 0; i < base.tokens.length; i++) if (i % C !== RIGHT_ARM) expect(chained.tokens[i]).toBe(base.tokens[i]);
    expect(chained.composition!.segments[0].part).toEqual({ text: 'waving the right hand', parts: ['right arm'], columns: [RIGHT_ARM], seed: 8 });
    // Joint compositing (the contract's default): the base's joints outside the right arm bit for bit, the whole decode beside them.
    expect(Array.from(chained.decoded!)).toEqual(Array.from(composed.frames));
    expect(Array.from(chained.frames)).not.toEqual(Array.from(composed.frames));   // the fixture decoder mixes columns too
    expect(Array.from(chained.frames)).toEqual(Array.from(compositeParts(base.frames, base.frames, composed.frames, ['right arm'])));
    const arm = BODY_PARTS.find((p) => p.name === 'right arm')!.joints;
    for (let i = 0; i < base.frames.length; i++) if (!arm.includes(Math.floor((i % 36) / 2))) expect(chained.frames[i]).toBe(base.frames[i]);
    const whole = await engine.chain({
      ...settings, seed: 7, jointCompositing: false,
      segments: [{ text: 'a person walks forward', seconds: 3, part: { text: 'waving the right hand', parts: ['right arm'] } }],
    });
    expect(whole.decoded).toBeUndefined();
    expect(Array.from(whole.frames)).toEqual(Array.from(composed.frames));
  });

  it('a chain past max_tokens: segments as generated alone outside the seams, seams only inside their windows, decoded whole', async () => {
    const request: ChainRequest = {
      ...settings, seed: 20, segments: [
        { text: 'walk forward', seconds: 8 },
        { text: 'wave with the right hand', seconds: 6, part: { text: 'raising the left arm', parts: ['left arm'] } },
        { text: 'bow', seconds: 0.4 },
      ],
    };
    const result = await engine.chain(request);
    const lengths = [40, 30, 2];
    const total = lengths.reduce((a, b) => a + b, 0);
    expect(total).toBeGreaterThan(engine.generatorSpec('masked_joint2d').max_tokens);
    expect(result.tokens.length).toBe(total * C);
    expect(result.frameCount).toBe(4 * total);
    expect(result.frames.every(Number.isFinite)).toBe(true);

    const first = await plain('walk forward', 8, 20);
    const secondBase = await plain('wave with the right hand', 6, 22);
    const second = await plain('raising the left arm', 6, 23, { tokenCount: 30, inpaint: { tokens: secondBase.tokens, editable: columnMask(30, C, [4]) } });
    const third = await plain('bow', 0.4, 24);
    const joined = Int32Array.from([...first.tokens, ...second.tokens, ...third.tokens]);
    const seams = seamWindows(lengths);
    expect(result.composition!.seams).toEqual(seams.map((w, j) => ({
      boundary: w.boundary, startStep: w.startStep, endStep: w.endStep, startFrame: 4 * w.startStep, endFrame: 4 * w.endStep, seed: 26 + j,
    })));
    // Outside the seams' editable steps every token is the segment's own.
    const inSeam = (t: number) => seams.some((w) => t >= w.startStep && t < w.endStep);
    for (let t = 0; t < total; t++) if (!inSeam(t)) expect(rows(result.tokens, t, t + 1), `step ${t}`).toEqual(rows(joined, t, t + 1));
    expect(seams.some((w) => rows(result.tokens, w.startStep, w.endStep).join() !== rows(joined, w.startStep, w.endStep).join())).toBe(true);
    expect(result.composition!.segments.map((s) => [s.startStep, s.endStep, s.startFrame, s.endFrame, s.seed]))
      .toEqual([[0, 40, 0, 160, 20], [40, 70, 160, 280, 22], [70, 72, 280, 288, 24]]);
  });

  it('refuses what it cannot do, naming the limit, before running a model', async () => {
    const seg = { text: 'walk', seconds: 1 as const };
    const refused = (req: ChainRequest) => engine.chain(req).catch((e: Error) => e);
    let err = await refused({ generator: 'ar_conv2d', seed: 1, segments: [seg, seg] });
    expect(err).toBeInstanceOf(GenerateRequestError);
    expect((err as Error).message).toBe('Chaining and composing need a masked generator; "ar_conv2d" is autoregressive (continue its motion with a prefix instead)');
    err = await refused({ generator: 'ar_conv2d', seed: 1, segments: [{ ...seg, part: { text: 'wave', parts: ['right arm'] } }] });
    expect((err as Error).message).toMatch(/^Chaining and composing need a masked generator/);
    err = await refused({ ...settings, seed: 1, segments: Array.from({ length: CHAIN.max_segments + 1 }, () => seg) });
    expect((err as Error).message).toBe(`A chain has at most ${CHAIN.max_segments} segments; this one has ${CHAIN.max_segments + 1}`);
    err = await refused({ ...settings, seed: 1, segments: [] });
    expect((err as Error).message).toBe('A chain needs at least one segment');
    err = await refused({ ...settings, seed: 1, segments: [seg, { text: '  ', seconds: 1 }] });
    expect(err).toBeInstanceOf(TextInputError);
    expect((err as Error).message).toMatch(/^Segment 2: Type a description/);
    err = await refused({ ...settings, seed: 1, segments: [{ ...seg, part: { text: 'wave', parts: ['tail'] } }] });
    expect((err as Error).message).toMatch(/columns are right leg, right arm, head, torso, left arm, left leg; it has no "tail"/);
    err = await refused({ ...settings, seed: 1, segments: [seg, { text: 'bow', seconds: -1 }] });
    expect((err as Error).message).toMatch(/Duration must be a positive number of seconds/);
    err = await refused({ ...settings, seed: 1.5, segments: [seg] });
    expect((err as Error).message).toMatch(/Seed must be a whole number/);
  });
});

describe('inpainting a map past max_tokens', () => {
  it('runs the generator on one window holding the edit and keeps the rest of the map', async () => {
    const chain = await engine.chain({ ...settings, seed: 2, segments: [{ text: 'walk', seconds: 8 }, { text: 'run', seconds: 8 }] });
    const N = chain.tokens.length / C;
    expect(N).toBe(80);
    const editable = new Uint8Array(N * C);
    for (let t = 60; t < 66; t++) editable[t * C + RIGHT_ARM] = 1;
    const edited = await plain('wave', 1, 9, { inpaint: { tokens: chain.tokens, editable } });
    expect(edited.frameCount).toBe(4 * N);
    // The same as inpainting the window (max_tokens = 49 steps around steps 60-65: 39..88 clipped to 31..80) alone.
    const from = 31 * C;
    const windowed = await plain('wave', 1, 9, { inpaint: { tokens: chain.tokens.slice(from), editable: editable.slice(from) } });
    expect(Array.from(edited.tokens.slice(from))).toEqual(Array.from(windowed.tokens));
    expect(Array.from(edited.tokens.slice(0, from))).toEqual(Array.from(chain.tokens.slice(0, from)));
    for (let i = 0; i < edited.tokens.length; i++) if (!editable[i]) expect(edited.tokens[i]).toBe(chain.tokens[i]);
    const wide = new Uint8Array(N * C).fill(1);
    await expect(plain('wave', 1, 9, { inpaint: { tokens: chain.tokens, editable: wide } }))
      .rejects.toThrow('The edit spans more than 49 steps; this generator regenerates at most 49 steps at a time: select fewer');
  });
});

describe('autoregressive prefix through the engine', () => {
  const ar = { text: 'a person walks forward', generator: 'ar_conv2d', seconds: 'auto' as const, seed: 3 };

  it('regenerate from step k keeps the first k tokens; continue keeps them all and extends', async () => {
    const first = await engine.generate({ ...ar, tokenCount: 12 });
    const regenerated = await engine.generate({ ...ar, seed: 4, tokenCount: 12, prefix: first.tokens.slice(0, 5) });
    expect(Array.from(regenerated.tokens.slice(0, 5))).toEqual(Array.from(first.tokens.slice(0, 5)));
    expect(regenerated.tokens).toHaveLength(12);
    const continued = await engine.generate({ ...ar, seed: 4, tokenCount: 20, prefix: first.tokens });
    expect(Array.from(continued.tokens.slice(0, 12))).toEqual(Array.from(first.tokens));
    expect(continued.tokens).toHaveLength(20);
    const auto = await engine.generate({ ...ar, prefix: first.tokens });
    expect(auto.tokens.length).toBeGreaterThan(12);
    expect(Array.from(auto.tokens.slice(0, 12))).toEqual(Array.from(first.tokens));
  });

  it('refuses prefixes it cannot continue', async () => {
    const max = engine.generatorSpec('ar_conv2d').max_tokens;
    const msg = (req: GenerateRequest) => engine.generate(req).then(() => '', (e: Error) => e.message);
    expect(await msg({ ...ar, prefix: new Int32Array(max) }))
      .toBe(`A prefix of ${max} codes is too long: this generator writes at most ${max} tokens, so keep at most ${max - 1}`);
    expect(await msg({ ...ar, tokenCount: 4, prefix: new Int32Array(4) })).toBe('The motion must be longer than its prefix: 4 tokens asked for, 4 kept');
    expect(await msg({ ...ar, prefix: Int32Array.from([0, 99]) })).toBe('Prefix code 1 is 99, outside the codebook 0..31');
    expect(await msg({ ...ar, generator: 'masked_joint2d', seconds: 1, prefix: new Int32Array(6) }))
      .toBe('Prefix continuation needs an autoregressive generator; a masked one continues by inpainting');
  });
});
