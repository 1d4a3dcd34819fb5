// A generation's settings as URL query parameters, so a link reproduces the same motion: the sampler is seeded
// (contracts/README.md, Sampling), so the same bundle, prompt, generator, duration, seed and settings give the
// same tokens. Parameters this module does not own (models, threads) pass through untouched.
import type { FormValues } from './settings';

/** Query keys, short so links stay readable. */
const KEYS = {
  text: 'text', generator: 'gen', duration: 'dur', seed: 'seed',
  temperature: 'temp', topK: 'topk', topP: 'topp', guidance: 'cfg', steps: 'steps', style: 'style',
} as const;

export const MAX_SHARED_TEXT = 1000;

export type SharedValues = Partial<FormValues>;

export interface ParsedShare {
  values: SharedValues;
  /** One sentence per parameter that was present but unusable (it is ignored; the rest still apply). */
  problems: string[];
}

/** The parameters a link carries for these form values (steps only for masked generators, where it applies). */
export function shareParams(v: FormValues, masked: boolean): URLSearchParams {
  const p = new URLSearchParams();
  p.set(KEYS.text, v.text);
  p.set(KEYS.generator, v.generator);
  p.set(KEYS.duration, v.duration === 'auto' ? 'auto' : String(v.seconds));
  p.set(KEYS.seed, String(v.seed));
  p.set(KEYS.temperature, String(v.temperature));
  p.set(KEYS.topK, String(v.topK));
  p.set(KEYS.topP, String(v.topP));
  p.set(KEYS.guidance, String(v.guidance));
  if (masked) p.set(KEYS.steps, String(v.steps));
  if (v.style) p.set(KEYS.style, v.style);
  return p;
}

/** `base`'s query with our parameters replaced by those for `v` (others kept), as a full URL. */
export function formatShareUrl(base: string, v: FormValues, masked: boolean): string {
  const url = new URL(base);
  for (const key of Object.values(KEYS)) url.searchParams.delete(key);
  for (const [key, value] of shareParams(v, masked)) url.searchParams.set(key, value);
  url.hash = '';
  return url.toString();
}

/** Strict number parsing: the whole string must be a finite number ("", "1e400", "3abc" are refused). */
function number(raw: string): number | null {
  if (raw.trim() === '') return null;
  const n = Number(raw);
  return Number.isFinite(n) ? n : null;
}

type Rule = (n: number) => boolean;
const NUMERIC: { key: keyof typeof KEYS & keyof FormValues; rule: Rule; want: string }[] = [
  { key: 'seed', rule: Number.isSafeInteger, want: 'a whole number' },
  { key: 'temperature', rule: (n) => n >= 0, want: 'a number >= 0' },
  { key: 'topK', rule: (n) => Number.isInteger(n) && n >= 0, want: 'a whole number >= 0' },
  { key: 'topP', rule: (n) => n > 0 && n <= 1, want: 'a number in (0, 1]' },
  { key: 'guidance', rule: (n) => n >= 0, want: 'a number >= 0' },
  { key: 'steps', rule: (n) => Number.isInteger(n) && n >= 1, want: 'a whole number >= 1' },
];

/** Reads a query string (`location.search`); an absent parameter is simply not in `values`. */
export function parseShareUrl(search: string): ParsedShare {
  const p = new URLSearchParams(search);
  const values: SharedValues = {};
  const problems: string[] = [];
  const text = p.get(KEYS.text);
  if (text !== null) {
    if (text.trim() === '') problems.push('The link\'s prompt ("text") is empty');
    else if (text.length > MAX_SHARED_TEXT) problems.push(`The link's prompt is ${text.length} characters; at most ${MAX_SHARED_TEXT} are accepted`);
    else values.text = text;
  }
  const generator = p.get(KEYS.generator);
  if (generator !== null) {
    if (generator === '') problems.push('The link\'s generator ("gen") is empty');
    else values.generator = generator;
  }
  const duration = p.get(KEYS.duration);
  if (duration !== null) {
    const seconds = number(duration);
    if (duration === 'auto') values.duration = 'auto';
    else if (seconds !== null && seconds > 0) Object.assign(values, { duration: 'seconds', seconds });
    else problems.push(`The link's duration ("dur") must be "auto" or seconds > 0, got "${duration}"`);
  }
  const style = p.get(KEYS.style);
  if (style !== null) {
    // Whether the bundle knows it is the engine's to say (it names the styles it has) when the link generates.
    if (/^[a-z][a-z-]{0,39}$/.test(style)) values.style = style;
    else problems.push(`The link's style ("style") must be a style id such as "elderly", got "${style.slice(0, 40)}"`);
  }
  for (const { key, rule, want } of NUMERIC) {
    const raw = p.get(KEYS[key]);
    if (raw === null) continue;
    const n = number(raw);
    if (n !== null && rule(n)) (values as Record<string, number>)[key] = n;
    else problems.push(`The link's ${key} ("${KEYS[key]}") must be ${want}, got "${raw}"`);
  }
  return { values, problems };
}
