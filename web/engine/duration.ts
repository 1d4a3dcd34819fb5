// Seconds <-> motion token counts, for the engine and the form alike. One token covers `downsample` frames.
import type { GeneratorSpec, Manifest } from '../contracts/manifest';
import { GenerateRequestError } from './api';

export interface TokenTiming { fps: number; downsample: number; maxTokens: number }

/** The timing of a generator's tokens: the bundle's frame rate and its tokenizer's downsample. */
export function tokenTiming(manifest: Manifest, spec: GeneratorSpec): TokenTiming {
  const tokenizer = manifest.tokenizers.find((t) => t.id === spec.tokenizer);
  if (!tokenizer) throw new GenerateRequestError(`Generator "${spec.id}" names tokenizer "${spec.tokenizer}", which this bundle lacks`);
  return { fps: manifest.motion.fps, downsample: tokenizer.downsample, maxTokens: spec.max_tokens };
}

/** round(seconds * fps / downsample), clamped to 1..maxTokens. */
export function tokenCountForSeconds(seconds: number, timing: TokenTiming): number {
  if (!Number.isFinite(seconds) || seconds <= 0) throw new GenerateRequestError(`Duration must be a positive number of seconds, got ${seconds}`);
  const n = Math.round((seconds * timing.fps) / timing.downsample);
  return Math.max(1, Math.min(timing.maxTokens, n));
}

export function secondsForTokenCount(tokenCount: number, timing: Pick<TokenTiming, 'fps' | 'downsample'>): number {
  return (tokenCount * timing.downsample) / timing.fps;
}
