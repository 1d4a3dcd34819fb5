// <motion-scribe>'s attributes: kebab-case names for camelCase properties, one parse for every source, and
// property writes that reflect to exactly the attribute text that parses back to the same value.
import fc from 'fast-check';
import { describe, expect, it } from 'vitest';
import {
  ATTRIBUTE_NAMES, AttributeError, PROPERTIES, attributeName, defaultOptions, formatAttribute, parseAttribute, propertyName,
} from '../../web/widget/attributes';

describe('attribute names', () => {
  it('mirror the properties in kebab-case, both ways', () => {
    expect(attributeName('timeScale')).toBe('time-scale');
    expect(attributeName('wasmBase')).toBe('wasm-base');
    expect(ATTRIBUTE_NAMES).toEqual(expect.arrayContaining(['prompt', 'seed', 'generator', 'duration', 'autoplay', 'loop',
      'controls', 'view', 'loading', 'poster', 'models', 'wasm-base', 'time-scale']));
    for (const p of PROPERTIES) expect(propertyName(attributeName(p))).toBe(p);
    expect(propertyName('TIME-SCALE')).toBe('timeScale');
    expect(propertyName('style')).toBeUndefined();
  });
});

describe('parseAttribute', () => {
  it('reads the issue\'s example element', () => {
    expect(parseAttribute('prompt', 'a person bows')).toBe('a person bows');
    expect(parseAttribute('seed', '7')).toBe(7);
    expect(parseAttribute('generator', 'masked')).toBe('masked');
    expect(parseAttribute('duration', '4')).toBe(4);
    expect(parseAttribute('autoplay', '')).toBe(true);
    expect(parseAttribute('view', 'pose-map')).toBe('pose-map');
  });

  it('gives the defaults for absent attributes', () => {
    const d = defaultOptions();
    for (const p of PROPERTIES) expect(parseAttribute(p, null)).toEqual(d[p]);
    expect(d).toMatchObject({ seed: null, duration: 'auto', loading: 'auto', view: 'skeleton', timeScale: 1, autoplay: false });
  });

  it('treats a boolean attribute as present unless it says "false"', () => {
    expect(parseAttribute('loop', 'loop')).toBe(true);
    expect(parseAttribute('loop', 'false')).toBe(false);
    expect(parseAttribute('loop', null)).toBe(false);
  });

  it('accepts "auto" and case-insensitive choices', () => {
    expect(parseAttribute('duration', 'AUTO')).toBe('auto');
    expect(parseAttribute('loading', 'Lazy')).toBe('lazy');
    expect(parseAttribute('view', '')).toBe('skeleton');
    expect(parseAttribute('seed', ' ')).toBeNull();
  });

  it.each([
    ['seed', '1.5', 'seed must be a whole number, got "1.5"'],
    ['seed', 'seven', 'seed must be a whole number'],
    ['duration', '0', 'duration must be "auto" or a number of seconds above 0'],
    ['duration', '-2', 'duration must be "auto"'],
    ['timeScale', 'fast', 'time-scale must be a number above 0, got "fast"'],
    ['timeScale', '0', 'time-scale must be a number above 0'],
    ['view', '3d', 'view must be one of "skeleton", "pose-map", got "3d"'],
    ['loading', 'soon', 'loading must be one of "auto", "lazy", "eager"'],
  ] as const)('refuses %s="%s" with a message naming the attribute', (property, raw, message) => {
    expect(() => parseAttribute(property, raw)).toThrow(AttributeError);
    expect(() => parseAttribute(property, raw)).toThrow(message);
  });
});

describe('formatAttribute (property -> attribute reflection)', () => {
  it('removes a boolean attribute for false and writes an empty one for true', () => {
    expect(formatAttribute('controls', true)).toBe('');
    expect(formatAttribute('controls', false)).toBeNull();
    expect(formatAttribute('seed', null)).toBeNull();
  });

  it('refuses what the attribute would refuse', () => {
    expect(() => formatAttribute('seed', 2.5)).toThrow('seed must be a whole number');
    expect(() => formatAttribute('view', 'wireframe' as never)).toThrow('view must be one of');
  });

  it('round-trips every valid value through its attribute text', () => {
    const values = fc.oneof(
      fc.record({ p: fc.constant('seed' as const), v: fc.integer({ min: -(2 ** 31), max: 2 ** 31 }) }),
      fc.record({ p: fc.constant('duration' as const), v: fc.oneof(fc.constant('auto' as const), fc.double({ min: 0.01, max: 60, noNaN: true })) }),
      fc.record({ p: fc.constant('timeScale' as const), v: fc.double({ min: 0.01, max: 16, noNaN: true }) }),
      fc.record({ p: fc.constant('view' as const), v: fc.constantFrom('skeleton' as const, 'pose-map' as const) }),
      fc.record({ p: fc.constant('loop' as const), v: fc.boolean() }),
      fc.record({ p: fc.constant('prompt' as const), v: fc.string() }),
    );
    fc.assert(fc.property(values, ({ p, v }) => {
      const text = formatAttribute(p, v as never);
      expect(parseAttribute(p, text)).toEqual(v);
    }));
  });
});
