// What the element asks the engine for: its options (or generate()'s) turned into one GenerateRequest.
import type { GeneratorSpec } from '../contracts/manifest';
import { GenerateRequestError, type GenerateRequest, type SamplingSettings } from '../engine/api';
import { randomSeed } from '../app/settings';
import type { Duration } from './attributes';

/** generate()'s argument: every field optional, each missing one taken from the element's attributes. */
export interface GenerateOptions extends SamplingSettings {
  prompt?: string;
  /** Seconds, or 'auto' (the bundle's length estimator). */
  seconds?: Duration;
  seed?: number | null;
  generator?: string;
  /** A style id of the bundle's style menu; '' = the style the prompt names. */
  style?: string;
}

const KIND_ALIASES: Record<string, GeneratorSpec['kind']> = { masked: 'masked', autoregressive: 'autoregressive', ar: 'autoregressive' };

/** The bundle's generator for `wanted`: an exact id, else the first of that kind; '' = the first generator. */
export function chooseGenerator(generators: readonly GeneratorSpec[], wanted: string): GeneratorSpec {
  if (generators.length === 0) throw new GenerateRequestError('This model bundle has no generator');
  if (wanted === '') return generators[0];
  const byId = generators.find((g) => g.id === wanted);
  if (byId) return byId;
  const kind = KIND_ALIASES[wanted.toLowerCase()];
  const byKind = kind && generators.find((g) => g.kind === kind);
  if (byKind) return byKind;
  const known = generators.map((g) => `"${g.id}" (${g.kind})`).join(', ');
  throw new GenerateRequestError(`This model bundle has no generator "${wanted}"; it has ${known}, or say "masked" or "autoregressive"`);
}

export function buildRequest(
  options: GenerateOptions, fallback: { prompt: string; seed: number | null; generator: string; duration: Duration; motionStyle: string },
  generators: readonly GeneratorSpec[],
): GenerateRequest {
  const { prompt, seconds, seed, generator, style, ...sampling } = options;
  const chosen = chooseGenerator(generators, generator ?? fallback.generator);
  const motionStyle = style ?? fallback.motionStyle;
  return {
    ...(motionStyle !== '' && { style: motionStyle }),
    ...sampling,
    text: prompt ?? fallback.prompt,
    generator: chosen.id,
    seconds: seconds ?? fallback.duration,
    // No seed named: a random one (the app's Random seed), so each differs, but reported with the motion.
    seed: seed ?? fallback.seed ?? randomSeed(),
  };
}
