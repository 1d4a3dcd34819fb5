// The autoregressive prefix (contracts/README.md, "Autoregressive prefix"): steps < k run the model but write
// the prefix without a PRNG draw, drawing resumes at step k, and `end` is banned before max(n_min, k + 1).
import { describe, expect, it } from 'vitest';
import { mulberry32, sampleAutoregressive, type Rng, type SamplingOptions } from '../../web/engine/sampling';

const K = 4;
const special = { end: K, begin: K + 1, pad: K + 2 };
const opts: SamplingOptions = { temperature: 1, topK: 0, topP: 1, guidance: 1 };

/** A fake step model: `end` is by far the most likely id, then code 2; records what it was fed. */
function model() {
  const calls: [number, number][] = [];
  const step = async (token: number, s: number) => {
    calls.push([token, s]);
    return { cond: Float32Array.from([0, 0, 3, 0, 12, 0, 0]), uncond: null };
  };
  return { calls, step };
}

function counting(seed: number): Rng & { draws: number } {
  const rng = mulberry32(seed);
  const out = { draws: 0, next: () => (out.draws++, rng.next()) };
  return out;
}

describe('sampleAutoregressive with a prefix', () => {
  it('writes the prefix at steps 0..k-1, feeding each code to the next step, without drawing', async () => {
    const { calls, step } = model();
    const rng = counting(3);
    const codes = await sampleAutoregressive({ ...special, maxTokens: 10, fixedLength: 5, prefix: [1, 3, 0] }, opts, rng, step);
    expect(codes.slice(0, 3)).toEqual([1, 3, 0]);
    expect(codes).toHaveLength(5);
    expect(calls).toEqual([[special.begin, 0], [1, 1], [3, 2], [0, 3], [codes[3], 4]]);
    expect(rng.draws).toBe(2);
  });

  it('draws after the prefix as the same PRNG would from its first draw', async () => {
    const withPrefix = await sampleAutoregressive({ ...special, maxTokens: 10, fixedLength: 4, prefix: [1, 1] }, opts, mulberry32(9), model().step);
    const plain = await sampleAutoregressive({ ...special, maxTokens: 10, fixedLength: 2 }, opts, mulberry32(9), model().step);
    expect(withPrefix.slice(2)).toEqual(plain);
  });

  it('bans end before max(n_min, k + 1) under auto duration, so at least one code is new', async () => {
    // `end` dominates the fake logits, so generation stops at the first step where it is allowed.
    const short = await sampleAutoregressive({ ...special, maxTokens: 10, fixedLength: null, minTokens: 1, prefix: [0, 1, 2] }, opts, mulberry32(1), model().step);
    expect(short).toHaveLength(4);
    const floor = await sampleAutoregressive({ ...special, maxTokens: 10, fixedLength: null, minTokens: 6, prefix: [0, 1, 2] }, opts, mulberry32(1), model().step);
    expect(floor).toHaveLength(6);
  });

  it('refuses a prefix that leaves nothing to generate', async () => {
    await expect(sampleAutoregressive({ ...special, maxTokens: 10, fixedLength: 3, prefix: [0, 1, 2] }, opts, mulberry32(1), model().step))
      .rejects.toThrow(/prefix of 3 codes leaves nothing to generate within 3 tokens/);
  });
});
