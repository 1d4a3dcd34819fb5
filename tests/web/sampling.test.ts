// The seeded sampler against the Python goldens (tests/fixtures/golden/sampling.json): ids must match exactly.
import { readFileSync } from 'node:fs';
import fc from 'fast-check';
import { describe, expect, it } from 'vitest';
import {
  autoLength, draw, maskedCount, minAutoTokens, mulberry32, probabilityOf, sampleAutoregressive, sampleMasked, softmax,
  topIds, type SamplingOptions,
} from '../../web/engine/sampling';

interface Settings { temperature: number; top_k: number; top_p: number; guidance_scale: number; steps?: number }
interface Tensor { dtype: string; shape: number[]; data: number[] }
interface Golden {
  prng: { seed: number; uint32: number[]; float: number[] }[];
  draws: { name: string; seed: number; cond: number[]; uncond: number[] | null; settings: Settings; banned: number[]; ids: number[] }[];
  masked_schedules: { editable: number; steps: number; masked: number[] }[];
  autoregressive: {
    name: string; codebook_size: number; special_tokens: { end: number; begin: number; pad: number };
    max_tokens: number; n_tokens: number | null; min_tokens: number; seed: number;
    settings: Settings; logits: Tensor; calls: [number, number][]; codes: number[];
  }[];
  length_floors: { length_logits: number[]; quantile: number; max_tokens: number; min_tokens: number; auto_length: number }[];
  masked: {
    name: string; n_tokens: number; columns: number; codebook_size: number; special_tokens: { mask: number; pad: number };
    seed: number; settings: Settings;
    kept: number[][] | null; editable: boolean[][] | null; logits: Tensor; model_inputs: number[][][];
    trace: { masked: number[]; drawn: number[] }[]; tokens: number[][];
  }[];
}

const golden: Golden = JSON.parse(readFileSync(new URL('../fixtures/golden/sampling.json', import.meta.url), 'utf8'));

const options = (s: Settings): SamplingOptions => ({
  temperature: s.temperature, topK: s.top_k, topP: s.top_p, guidance: s.guidance_scale,
});

/** Row r of a [calls, rows, ...] logits tensor at call c, as the float32 a model would return. */
function slice(t: Tensor, call: number, row: number): Float32Array {
  const perRow = t.shape.slice(2).reduce((a, b) => a * b, 1);
  const start = (call * t.shape[1] + row) * perRow;
  return Float32Array.from(t.data.slice(start, start + perRow));
}

describe('mulberry32', () => {
  it.each(golden.prng.map((p) => [p.seed, p] as const))('seed %i matches the Python stream', (seed, p) => {
    const rng = mulberry32(seed);
    const floats = p.float.map(() => rng.next());
    expect(floats).toEqual(p.float);
    expect(floats.map((f) => f * 2 ** 32)).toEqual(p.uint32);
  });
});

describe('categorical draw', () => {
  it.each(golden.draws.map((d) => [d.name, d] as const))('%s', (_name, d) => {
    const rng = mulberry32(d.seed);
    const cond = Float32Array.from(d.cond);
    const uncond = d.uncond ? Float32Array.from(d.uncond) : null;
    const ids = d.ids.map(() => draw(cond, uncond, options(d.settings), rng, d.banned));
    expect(ids).toEqual(d.ids);
  });
});

describe('masked schedule', () => {
  it.each(golden.masked_schedules.map((m) => [m.editable, m.steps, m] as const))('M=%i S=%i', (M, S, m) => {
    expect(Array.from({ length: S }, (_, s) => maskedCount(M, s, S))).toEqual(m.masked);
  });
});

describe('auto duration from the length estimator', () => {
  it.each(golden.length_floors.map((f, i) => [i, f] as const))('case %i', (_i, f) => {
    expect(minAutoTokens(f.length_logits, f.quantile, f.max_tokens)).toBe(f.min_tokens);
    expect(autoLength(f.length_logits, f.max_tokens)).toBe(f.auto_length);
  });
  it('has no floor without a length estimator', () => {
    expect(minAutoTokens(null, 0.5, 49)).toBe(1);
  });
});

describe('autoregressive loop', () => {
  it.each(golden.autoregressive.map((g) => [g.name, g] as const))('%s', async (_name, g) => {
    const guided = g.logits.shape[1] === 2;
    const calls: [number, number][] = [];
    const codes = await sampleAutoregressive(
      { ...g.special_tokens, maxTokens: g.max_tokens, fixedLength: g.n_tokens, minTokens: g.min_tokens },
      options(g.settings),
      mulberry32(g.seed),
      async (token, s) => {
        calls.push([token, s]);
        return { cond: slice(g.logits, s, 0), uncond: guided ? slice(g.logits, s, 1) : null };
      },
    );
    expect(calls).toEqual(g.calls);
    expect(codes).toEqual(g.codes);
  });
});

describe('masked iterative decoding', () => {
  it.each(golden.masked.map((g) => [g.name, g] as const))('%s', async (_name, g) => {
    const guided = g.logits.shape[1] === 2;
    const inputs: number[][][] = [];
    const tokens = await sampleMasked(
      {
        length: g.n_tokens, columns: g.columns, codebookSize: g.codebook_size, maskId: g.special_tokens.mask,
        steps: g.settings.steps!, kept: g.kept ? Int32Array.from(g.kept.flat()) : null,
        editable: g.editable ? Uint8Array.from(g.editable.flat(), Number) : null,
      },
      options(g.settings),
      mulberry32(g.seed),
      async (ids) => {
        const call = inputs.length;
        inputs.push(Array.from({ length: g.n_tokens }, (_, t) => Array.from(ids.subarray(t * g.columns, (t + 1) * g.columns))));
        return { cond: slice(g.logits, call, 0), uncond: guided ? slice(g.logits, call, 1) : null };
      },
    );
    expect(inputs).toEqual(g.model_inputs);
    expect(Array.from({ length: g.n_tokens }, (_, t) => Array.from(tokens.subarray(t * g.columns, (t + 1) * g.columns)))).toEqual(g.tokens);
  });
});

describe('sampler guards', () => {
  it('refuses a non-integer seed', () => expect(() => mulberry32(1.5)).toThrow(/integer/));
  it('takes seeds modulo 2^32 like the Python side', () => {
    expect(mulberry32(2 ** 32 + 5).next()).toBe(mulberry32(5).next());
    expect(mulberry32(-1).next()).toBe(mulberry32(2 ** 32 - 1).next());
  });
  it('refuses inpainting without kept tokens', async () => {
    const spec = { length: 2, columns: 1, codebookSize: 4, maskId: 4, steps: 2, kept: null, editable: Uint8Array.from([1, 0]) };
    await expect(sampleMasked(spec, options({ temperature: 1, top_k: 0, top_p: 1, guidance_scale: 1 }), mulberry32(0),
      async () => ({ cond: new Float32Array(8), uncond: null }))).rejects.toThrow(/kept tokens/);
  });
});

// The shortcuts the masked sampler takes per position, against the contract's letter on rows full of ties.
describe('sampler shortcuts', () => {
  const tiedRow = fc.array(fc.constantFrom(-Infinity, -2.5, 0, 0.5, 1, 3), { minLength: 1, maxLength: 40 });
  it('topIds is the first k ids ranked by value descending, ties by lower id', () => {
    fc.assert(fc.property(tiedRow, fc.nat(45), (row, k) => {
      const take = Math.min(Math.max(k, 1), row.length);
      const ranked = row.map((_, i) => i).sort((a, b) => (row[b] - row[a]) || (a - b));
      expect(Array.from(topIds(row, take))).toEqual(ranked.slice(0, take));
    }), { seed: 2201, numRuns: 500 });
  });
  it('probabilityOf is softmax at one id, to the bit', () => {
    const finiteSomewhere = tiedRow.filter((row) => row.some((v) => v !== -Infinity));
    fc.assert(fc.property(finiteSomewhere, fc.nat(39), (row, at) => {
      const token = at % row.length;
      expect(probabilityOf(row, token)).toBe(softmax(row)[token]);
    }), { seed: 2202, numRuns: 500 });
  });
});
