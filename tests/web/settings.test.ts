// The rules the engine and the form share: sampling settings resolved against a generator's manifest
// defaults, and seconds <-> token counts.
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { describe, expect, it } from 'vitest';
import type { Manifest } from '../../web/contracts/manifest';
import { samplingFields } from '../../web/app/settings';
import { GenerateRequestError } from '../../web/engine/api';
import { secondsForTokenCount, tokenCountForSeconds, tokenTiming } from '../../web/engine/duration';
import { checkSampling, resolveSampling } from '../../web/engine/samplingSettings';

const manifest: Manifest = JSON.parse(readFileSync(path.resolve(__dirname, '../../public/models/fixtures/manifest.json'), 'utf8'));

describe('sampling settings', () => {
  it('takes what the request sets, else the manifest default, else the neutral value', () => {
    const defaults = { temperature: 0.8, top_k: 13, guidance_scale: 2, min_length_quantile: 0.05 };
    expect(resolveSampling(defaults, { topK: 5, steps: 4 })).toEqual({ temperature: 0.8, topK: 5, topP: 1, guidance: 2, steps: 4, minLengthQuantile: 0.05 });
    expect(resolveSampling({})).toEqual({ temperature: 1, topK: 0, topP: 1, guidance: 1, steps: 10, minLengthQuantile: 0 });
    expect(resolveSampling(defaults, { temperature: 0 }).temperature).toBe(0); // 0 is a setting, not "unset"
  });

  it('gives the form the same values the engine would use, for the settings the form shows', () => {
    for (const g of manifest.generators) {
      const { temperature, topK, topP, guidance, steps } = resolveSampling(g.defaults, {});
      expect(samplingFields(g.defaults)).toEqual({ temperature, topK, topP, guidance, steps });
    }
  });

  it('names the first setting out of range', () => {
    const ok = resolveSampling({});
    expect(checkSampling(ok)).toBe(ok);
    expect(() => checkSampling({ ...ok, topK: 1.5 })).toThrow(/Top-k must be a whole number/);
    expect(() => checkSampling({ ...ok, steps: 0 })).toThrow(GenerateRequestError);
  });
});

describe('seconds and token counts', () => {
  const ar = manifest.generators[0];
  const timing = tokenTiming(manifest, ar); // 20 fps, 4 frames a token, at most 49 tokens

  it('reads the frame rate, the downsample and the most tokens from the manifest', () => {
    expect(timing).toEqual({ fps: 20, downsample: 4, maxTokens: ar.max_tokens });
  });

  it('rounds seconds to tokens and clamps them to 1..max_tokens', () => {
    expect(tokenCountForSeconds(2, timing)).toBe(10);
    expect(tokenCountForSeconds(2.1, timing)).toBe(11); // 10.5 rounds up
    expect(tokenCountForSeconds(0.01, timing)).toBe(1);
    expect(tokenCountForSeconds(600, timing)).toBe(ar.max_tokens);
    expect(() => tokenCountForSeconds(0, timing)).toThrow(/positive number of seconds/);
    expect(() => tokenCountForSeconds(Number.NaN, timing)).toThrow(GenerateRequestError);
  });

  it('turns token counts back into seconds', () => {
    expect(secondsForTokenCount(10, timing)).toBe(2);
    expect(secondsForTokenCount(ar.max_tokens, timing)).toBeCloseTo(9.8, 10);
    expect(tokenCountForSeconds(secondsForTokenCount(7, timing), timing)).toBe(7);
  });
});
