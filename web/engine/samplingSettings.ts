// Sampling settings resolved in one place, for the engine and the form alike: what a request sets, else the
// generator's manifest default, else the neutral value (no truncation, no guidance).
import type { GeneratorDefaults } from '../contracts/manifest';
import { GenerateRequestError, type SamplingSettings } from './api';
import type { SamplingOptions } from './sampling';

/** `steps`: masked decoding iterations; `minLengthQuantile`: the autoregressive auto-duration floor. */
export type ResolvedSampling = SamplingOptions & { steps: number; minLengthQuantile: number };

export function resolveSampling(defaults: GeneratorDefaults, request: SamplingSettings = {}): ResolvedSampling {
  return {
    temperature: request.temperature ?? defaults.temperature ?? 1,
    topK: request.topK ?? defaults.top_k ?? 0,
    topP: request.topP ?? defaults.top_p ?? 1,
    guidance: request.guidance ?? defaults.guidance_scale ?? 1,
    steps: request.steps ?? defaults.steps ?? 10,
    minLengthQuantile: defaults.min_length_quantile ?? 0,
  };
}

/** Throws a GenerateRequestError naming the first setting out of range. */
export function checkSampling(opts: ResolvedSampling): ResolvedSampling {
  const bad = (what: string) => { throw new GenerateRequestError(what); };
  if (!(opts.temperature >= 0)) bad(`Temperature must be 0 or more, got ${opts.temperature}`);
  if (!Number.isInteger(opts.topK) || opts.topK < 0) bad(`Top-k must be a whole number, 0 or more, got ${opts.topK}`);
  if (!(opts.topP > 0 && opts.topP <= 1)) bad(`Top-p must be in (0, 1], got ${opts.topP}`);
  if (!(opts.guidance >= 0)) bad(`Guidance must be 0 or more, got ${opts.guidance}`);
  if (!Number.isInteger(opts.steps) || opts.steps < 1) bad(`Steps must be a whole number, 1 or more, got ${opts.steps}`);
  return opts;
}
