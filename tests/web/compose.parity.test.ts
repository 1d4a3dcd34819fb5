// The engine's chains, compositions and AR prefixes against the Python goldens written through the same
// fixture bundle (tests/fixtures/golden/fixture_editing.json, by motionscribe.goldens --bundle): tokens bit
// for bit, seeds, spans and seam windows exactly, decoded frames to 1e-4. And the sampler's prefix loop
// against sampling.json's autoregressive_prefix cases (fake models, no ONNX).
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { beforeAll, describe, expect, it } from 'vitest';
import type { ChainRequest, ChainSegment } from '../../web/engine/api';
import { compositeParts } from '../../web/engine/compose';
import { Engine } from '../../web/engine/engine';
import { chainSplit, composeSplit } from '../../web/engine/promptSplit';
import { mulberry32, sampleAutoregressive } from '../../web/engine/sampling';
import { fileLoader } from './fileLoader';

interface Tensor { shape: number[]; data: number[] }
interface Settings { temperature: number; top_k: number; top_p: number; guidance_scale: number; steps?: number }
interface GoldenSegment {
  base: string; part: string | null; parts: string[]; seconds: number | 'auto'; n_tokens: number; span: [number, number];
  columns: number[]; base_tokens: number[][]; tokens: number[][];
}
interface Golden {
  caption: string;
  chains: {
    name: string; generator: string; seed: number; settings: Settings;
    request: { prompt: string; seconds: number | 'auto' } | { segments: { base: string; part: string | null; parts: string[]; seconds: number | 'auto' }[] };
    segments: GoldenSegment[];
    seams: { boundary: number; window: [number, number]; editable: [number, number]; seed: number }[];
    tokens: number[][]; frame_count: number; frames_head: Tensor; frames_tail: Tensor; decoded_head?: Tensor; decoded_tail?: Tensor;
  }[];
  prefixes: { name: string; generator: string; seed: number; settings: Settings; n_tokens: number | null; prefix: number[]; tokens: number[] }[];
  composites: { name: string; edited: string[]; previous: Tensor; previous_decoded: Tensor; decoded: Tensor; frames: Tensor }[];
}

const ROOT = path.resolve(__dirname, '../..');
const golden: Golden = JSON.parse(readFileSync(path.join(ROOT, 'tests/fixtures/golden/fixture_editing.json'), 'utf8'));
const sampling = JSON.parse(readFileSync(path.join(ROOT, 'tests/fixtures/golden/sampling.json'), 'utf8'));
const VALUES_PER_FRAME = 36;

const settingsOf = (s: Settings) => ({ temperature: s.temperature, topK: s.top_k, topP: s.top_p, guidance: s.guidance_scale, steps: s.steps });

/** The request as the app would send it: a prompt split by the contract's rules, or the segments as given. */
function segmentsOf(request: Golden['chains'][number]['request']): ChainSegment[] {
  const given = 'segments' in request ? request.segments : chainSplit(request.prompt).map((text) => {
    const split = composeSplit(text);
    return { base: split.base, part: split.part, parts: split.parts, seconds: request.seconds };
  });
  return given.map((s) => ({ text: s.base, seconds: s.seconds, ...(s.part !== null && { part: { text: s.part, parts: s.parts } }) }));
}

function expectClose(actual: ArrayLike<number>, expected: Tensor, what: string) {
  expect(actual.length, what).toBe(expected.data.length);
  let worst = 0;
  for (let i = 0; i < actual.length; i++) worst = Math.max(worst, Math.abs(actual[i] - expected.data[i]));
  expect(worst, `${what}: max |diff|`).toBeLessThanOrEqual(1e-4);
}

let engine: Engine;
beforeAll(async () => {
  engine = await Engine.load(path.join(ROOT, 'public/models/fixtures/manifest.json'), { loader: fileLoader(), runtime: { numThreads: 1 } });
});

describe('chains and compositions (fixture_editing.json)', () => {
  it.each(golden.chains.map((c) => [c.name, c] as const))('%s gives the Python tokens', async (_name, c) => {
    const request: ChainRequest = { generator: c.generator, seed: c.seed, ...settingsOf(c.settings), segments: segmentsOf(c.request) };
    const result = await engine.chain(request);
    expect(Array.from(result.tokens)).toEqual(c.tokens.flat());
    const composition = result.composition!;
    expect(composition.segments.map((s) => ({ text: s.text, span: [s.startStep, s.endStep], columns: s.part?.columns ?? [], part: s.part?.text ?? null })))
      .toEqual(c.segments.map((s) => ({ text: s.base, span: s.span, columns: s.columns, part: s.part })));
    expect(composition.segments.map((s) => [...(s.part?.parts ?? [])].sort())).toEqual(c.segments.map((s) => [...s.parts].sort()));
    // The golden lists only seams that regenerate something; a seam with nothing editable draws nothing either way.
    expect(composition.seams.filter((s) => s.endStep > s.startStep).map((s) => ({ boundary: s.boundary, editable: [s.startStep, s.endStep], seed: s.seed })))
      .toEqual(c.seams.filter((s) => s.editable[1] > s.editable[0]).map((s) => ({ boundary: s.boundary, editable: s.editable, seed: s.seed })));
    expect(result.frameCount).toBe(c.frame_count);
    expectClose(result.frames.subarray(0, 8 * VALUES_PER_FRAME), c.frames_head, 'first 8 frames');
    expectClose(result.frames.subarray(result.frames.length - 8 * VALUES_PER_FRAME), c.frames_tail, 'last 8 frames');
    // A composition's frames are a joint composite; the whole decode comes beside them.
    expect(result.decoded !== undefined, 'a whole decode beside a composite').toBe(c.decoded_head !== undefined);
    if (c.decoded_head && c.decoded_tail && result.decoded) {
      expectClose(result.decoded.subarray(0, 8 * VALUES_PER_FRAME), c.decoded_head, 'first 8 decoded frames');
      expectClose(result.decoded.subarray(result.decoded.length - 8 * VALUES_PER_FRAME), c.decoded_tail, 'last 8 decoded frames');
    }
  });
});

describe('joint compositing (fixture_editing.json composites)', () => {
  it.each(golden.composites.map((c) => [c.name, c] as const))('%s gives the Python frames bit for bit', (_name, c) => {
    const f32 = (t: Tensor) => Float32Array.from(t.data);
    const out = compositeParts(f32(c.previous), f32(c.previous_decoded), f32(c.decoded), c.edited);
    expect(Array.from(out)).toEqual(Array.from(f32(c.frames)));
  });
});

describe('AR prefixes (fixture_editing.json)', () => {
  it.each(golden.prefixes.map((p) => [p.name, p] as const))('%s gives the Python tokens', async (_name, p) => {
    const result = await engine.generate({
      text: golden.caption, generator: p.generator, seed: p.seed, seconds: 'auto', tokenCount: p.n_tokens ?? undefined,
      ...settingsOf(p.settings), prefix: Int32Array.from(p.prefix),
    });
    expect(Array.from(result.tokens)).toEqual(p.tokens);
  });
});

describe('sampler prefix loop (sampling.json autoregressive_prefix)', () => {
  type Case = { name: string; special_tokens: { end: number; begin: number; pad: number }; max_tokens: number; n_tokens: number | null;
    min_tokens: number; seed: number; settings: Settings; logits: Tensor; calls: [number, number][]; codes: number[]; prefix: number[] };
  const cases: Case[] = sampling.autoregressive_prefix;
  it.each(cases.map((g) => [g.name, g] as const))('%s', async (_name, g) => {
    const R = g.logits.shape[1];
    const V = g.logits.shape[2];
    const row = (s: number, r: number) => Float32Array.from(g.logits.data.slice((s * R + r) * V, (s * R + r + 1) * V));
    const calls: [number, number][] = [];
    const codes = await sampleAutoregressive(
      { ...g.special_tokens, maxTokens: g.max_tokens, fixedLength: g.n_tokens, minTokens: g.min_tokens, prefix: g.prefix },
      { temperature: g.settings.temperature, topK: g.settings.top_k, topP: g.settings.top_p, guidance: g.settings.guidance_scale },
      mulberry32(g.seed),
      async (token, s) => {
        calls.push([token, s]);
        return { cond: row(s, 0), uncond: R === 2 ? row(s, 1) : null };
      },
    );
    expect(calls).toEqual(g.calls);
    expect(codes).toEqual(g.codes);
  });
});
