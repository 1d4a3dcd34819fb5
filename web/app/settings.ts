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
  /** A style menu style id; '' reads the style from the prompt. */
  style: string;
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
    ...(v.style && { style: v.style }),
  };
}

export function randomSeed(): number {
  return Math.floor(Math.random() * 2 ** 31);
}

const DRAFT_KEY = 'motionscribe.form';

/**
 * The form as it stands, kept in this tab's sessionStorage so a reload (mid-generation included) keeps the
 * prompt and settings; the address bar only changes after a generation finishes. Storage may be unavailable
 * (private modes, quota): the form then simply is not kept.
 */
export function saveDraft(values: FormValues, storage: Storage | undefined = globalThis.sessionStorage): void {
  if (!values.generator) return; // the form before the bundle loaded: keep the draft from before the reload
  try {
    storage?.setItem(DRAFT_KEY, JSON.stringify(values));
  } catch {
    // not kept
  }
}

const NUMBER_FIELDS = ['seconds', 'seed', 'temperature', 'topK', 'topP', 'guidance', 'steps'] as const;

/** The kept form, or null when there is none or it is not a whole, well-typed form (another version wrote it). */
export function readDraft(storage: Storage | undefined = globalThis.sessionStorage): FormValues | null {
  let json: unknown;
  try {
    json = JSON.parse(storage?.getItem(DRAFT_KEY) ?? 'null');
  } catch {
    return null;
  }
  const v = json as Partial<FormValues> | null;
  if (typeof v !== 'object' || v === null || typeof v.text !== 'string' || typeof v.generator !== 'string' || !v.generator) return null;
  if (v.duration !== 'auto' && v.duration !== 'seconds') return null;
  // NaN (an emptied number field) is written as null: it reads back as NaN, which the engine then names.
  const numbers = NUMBER_FIELDS.map((k) => (v[k] === null ? Number.NaN : v[k]));
  if (numbers.some((n) => typeof n !== 'number')) return null;
  const [seconds, seed, temperature, topK, topP, guidance, steps] = numbers as number[];
  const style = typeof v.style === 'string' ? v.style : '';
  return { text: v.text, generator: v.generator, duration: v.duration, seconds, seed, temperature, topK, topP, guidance, steps, style };
}

/** Whether this page load is a reload (or back/forward) of the same tab, where the kept form applies. */
export function isReload(): boolean {
  const entry = globalThis.performance?.getEntriesByType?.('navigation')[0] as PerformanceNavigationTiming | undefined;
  return entry?.type === 'reload' || entry?.type === 'back_forward';
}

/** The same form field for field (NaN equal to NaN: both are an emptied field). */
export function sameForm(a: FormValues, b: FormValues): boolean {
  return (Object.keys(a) as (keyof FormValues)[]).every((k) => Object.is(a[k], b[k]));
}
