// The form's values and how they become an engine request.
import type { GeneratorDefaults, GeneratorSpec } from '../contracts/manifest';
import type { GenerateRequest } from '../engine/api';
import { resolveSampling } from '../engine/samplingSettings';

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

/** The sampling fields of the form for a generator's manifest defaults (no defaults: the neutral settings). */
export function samplingFields(defaults: GeneratorDefaults = {}): Pick<FormValues, 'temperature' | 'topK' | 'topP' | 'guidance' | 'steps'> {
  const { temperature, topK, topP, guidance, steps } = resolveSampling(defaults);
  return { temperature, topK, topP, guidance, steps };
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
