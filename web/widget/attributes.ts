// The element's attributes: kebab-case names mirroring camelCase properties, as <model-viewer> does. Each is
// parsed from its string one way, whether it came from the HTML, setAttribute, a property or an embed URL.

export type Loading = 'auto' | 'lazy' | 'eager';
export type View = 'skeleton' | 'pose-map';
export type Duration = number | 'auto';

/** An attribute value the element cannot use; shown in the element and sent as an `error` event. */
export class AttributeError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'AttributeError';
  }
}

export interface WidgetOptions {
  prompt: string;
  /** Unset: a new random seed for each generation (reported in the `generated` event). */
  seed: number | null;
  /** A generator id of the bundle, or a kind ("masked", "autoregressive" / "ar"); '' = the bundle's first. */
  generator: string;
  duration: Duration;
  /** A style id of the bundle's style menu (the app's "Style"); '' = the style the prompt names. Not `style`: that is CSS's. */
  motionStyle: string;
  autoplay: boolean;
  loop: boolean;
  controls: boolean;
  view: View;
  loading: Loading;
  poster: string;
  /** A bundle id of the models index beside the widget, or the URL of a bundle's manifest.json; '' = the index's default. */
  models: string;
  /** URL of the folder holding ONNX Runtime's WASM files; '' = the one beside the widget. */
  wasmBase: string;
  timeScale: number;
}

type Kind = 'text' | 'flag' | 'seed' | 'duration' | 'number' | 'choice';
interface Spec { kind: Kind; fallback: unknown; choices?: readonly string[] }

const SPECS: { [K in keyof WidgetOptions]: Spec } = {
  prompt: { kind: 'text', fallback: '' },
  seed: { kind: 'seed', fallback: null },
  generator: { kind: 'text', fallback: '' },
  duration: { kind: 'duration', fallback: 'auto' },
  motionStyle: { kind: 'text', fallback: '' },
  autoplay: { kind: 'flag', fallback: false },
  loop: { kind: 'flag', fallback: false },
  controls: { kind: 'flag', fallback: false },
  view: { kind: 'choice', fallback: 'skeleton', choices: ['skeleton', 'pose-map'] },
  loading: { kind: 'choice', fallback: 'auto', choices: ['auto', 'lazy', 'eager'] },
  poster: { kind: 'text', fallback: '' },
  models: { kind: 'text', fallback: '' },
  wasmBase: { kind: 'text', fallback: '' },
  timeScale: { kind: 'number', fallback: 1 },
};

export const PROPERTIES = Object.keys(SPECS) as (keyof WidgetOptions)[];

/** `timeScale` -> `time-scale`. */
export const attributeName = (property: string) => property.replace(/[A-Z]/g, (c) => `-${c.toLowerCase()}`);

export const ATTRIBUTE_NAMES = PROPERTIES.map(attributeName);

const PROPERTY_BY_ATTRIBUTE = new Map(PROPERTIES.map((p) => [attributeName(p), p]));

export function propertyName(attribute: string): keyof WidgetOptions | undefined {
  return PROPERTY_BY_ATTRIBUTE.get(attribute.toLowerCase());
}

export function defaultOptions(): WidgetOptions {
  return Object.fromEntries(PROPERTIES.map((p) => [p, SPECS[p].fallback])) as unknown as WidgetOptions;
}

/** The value of `property` for attribute text `raw` (null: the attribute is absent). */
export function parseAttribute<K extends keyof WidgetOptions>(property: K, raw: string | null): WidgetOptions[K] {
  const spec = SPECS[property];
  const name = attributeName(property);
  if (spec.kind === 'flag') return (raw !== null && raw.trim().toLowerCase() !== 'false') as WidgetOptions[K];
  if (raw === null) return spec.fallback as WidgetOptions[K];
  const value = raw.trim();
  switch (spec.kind) {
    case 'text':
      return (property === 'prompt' ? raw : value) as WidgetOptions[K];
    case 'seed': {
      if (value === '') return null as WidgetOptions[K];
      const n = Number(value);
      if (!Number.isSafeInteger(n)) throw new AttributeError(`${name} must be a whole number, got "${raw}"`);
      return n as WidgetOptions[K];
    }
    case 'duration': {
      if (value === '' || value.toLowerCase() === 'auto') return 'auto' as WidgetOptions[K];
      const n = Number(value);
      if (!(Number.isFinite(n) && n > 0)) throw new AttributeError(`${name} must be "auto" or a number of seconds above 0, got "${raw}"`);
      return n as WidgetOptions[K];
    }
    case 'number': {
      const n = Number(value);
      if (value === '' || !(Number.isFinite(n) && n > 0)) throw new AttributeError(`${name} must be a number above 0, got "${raw}"`);
      return n as WidgetOptions[K];
    }
    case 'choice': {
      if (value === '') return spec.fallback as WidgetOptions[K];
      const lower = value.toLowerCase();
      if (!spec.choices!.includes(lower)) {
        throw new AttributeError(`${name} must be one of ${spec.choices!.map((c) => `"${c}"`).join(', ')}, got "${raw}"`);
      }
      return lower as WidgetOptions[K];
    }
  }
}

/**
 * The attribute text that reflects a property value (null: remove the attribute). Values are checked by
 * parsing the text back, so a property refuses exactly what the attribute would.
 */
export function formatAttribute<K extends keyof WidgetOptions>(property: K, value: WidgetOptions[K] | null | undefined): string | null {
  const spec = SPECS[property];
  if (spec.kind === 'flag') return value ? '' : null;
  if (value === null || value === undefined) return null;
  const text = String(value);
  parseAttribute(property, text);
  return text;
}
