// The form's values and how they become an engine request.
import type { GeneratorSpec } from '../contracts/manifest';
import type { GenerateRequest } from '../engine/engine';

export interface FormValues {
  text: string;
  generator: string;
  duration: 'auto' | 'seconds';
  seconds: number;
  seed: number;
  temperature: number;
  topK: number;
  topP: number;
  guidance: number;
  steps: number;
}

export function defaultsFor(spec: GeneratorSpec): Pick<FormValues, 'temperature' | 'topK' | 'topP' | 'guidance' | 'steps'> {
  const d = spec.defaults;
  return { temperature: d.temperature ?? 1, topK: d.top_k ?? 0, topP: d.top_p ?? 1, guidance: d.guidance_scale ?? 1, steps: d.steps ?? 10 };
}

/** Auto duration needs a length estimator on masked generators. */
export function supportsAuto(spec: GeneratorSpec): boolean {
  return spec.kind === 'autoregressive' || spec.length_estimator !== undefined;
}

export function toRequest(v: FormValues, spec: GeneratorSpec): GenerateRequest {
  return {
    text: v.text,
    generator: v.generator,
    seconds: v.duration === 'auto' && supportsAuto(spec) ? 'auto' : v.seconds,
    seed: v.seed,
    temperature: v.temperature,
    topK: v.topK,
    topP: v.topP,
    guidance: v.guidance,
    steps: spec.kind === 'masked' ? v.steps : undefined,
  };
}

export function randomSeed(): number {
  return Math.floor(Math.random() * 2 ** 31);
}
