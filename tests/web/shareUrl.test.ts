// Share links: form values -> URL -> the same form values, other parameters kept, bad values named and ignored.
import { describe, expect, it } from 'vitest';
import { formatShareUrl, parseShareUrl } from '../../web/app/shareUrl';
import type { FormValues } from '../../web/app/settings';

const values: FormValues = {
  text: 'a person jumps & waves, then "bows" — 100%', generator: 'masked_joint2d', duration: 'seconds', seconds: 3.2,
  seed: 4294967295, temperature: 0.85, topK: 7, topP: 0.95, guidance: 2.5, steps: 12, style: 'not-confident',
};

describe('share URL', () => {
  it('round-trips every setting, keeping the bundle parameters', () => {
    const url = formatShareUrl('http://127.0.0.1:4173/?models=fixtures&threads=2', values, true);
    const parsed = new URL(url);
    expect(parsed.searchParams.get('models')).toBe('fixtures');
    expect(parsed.searchParams.get('threads')).toBe('2');
    expect(parseShareUrl(parsed.search)).toEqual({ values, problems: [] });
  });

  it('writes auto duration as "auto", leaves steps out for autoregressive generators, replaces an old share', () => {
    const first = formatShareUrl('http://x/?models=fixtures', { ...values, text: 'old' }, true);
    const url = new URL(formatShareUrl(first, { ...values, duration: 'auto' }, false));
    expect(url.searchParams.getAll('text')).toEqual([values.text]);
    const { values: back, problems } = parseShareUrl(url.search);
    expect(problems).toEqual([]);
    expect(back.duration).toBe('auto');
    expect(back.steps).toBeUndefined();
  });

  it('carries a style menu pick only when one is made, and names a malformed one', () => {
    expect(new URL(formatShareUrl('http://x/', { ...values, style: '' }, true)).searchParams.has('style')).toBe(false);
    const { values: v, problems } = parseShareUrl('?text=walk&style=<b>');
    expect(v).toEqual({ text: 'walk' });
    expect(problems).toEqual(['The link\'s style ("style") must be a style id such as "elderly", got "<b>"']);
  });

  it('gives nothing for a plain app URL', () => {
    expect(parseShareUrl('?models=fixtures')).toEqual({ values: {}, problems: [] });
  });

  it('ignores each bad value with a message naming it, and keeps the good ones', () => {
    const { values: v, problems } = parseShareUrl('?text=walk&seed=1.5&temp=-1&topk=x&topp=0&cfg=1e999&steps=0&dur=soon&gen=');
    expect(v).toEqual({ text: 'walk' });
    expect(problems).toHaveLength(8);
    expect(problems.join('\n')).toMatch(/seed \("seed"\) must be a whole number.*got "1.5"/);
    expect(problems.join('\n')).toMatch(/duration \("dur"\) must be "auto" or seconds > 0, got "soon"/);
    expect(parseShareUrl('?text=%20').problems).toEqual(['The link\'s prompt ("text") is empty']);
    expect(parseShareUrl(`?text=${'a'.repeat(1001)}`).problems[0]).toMatch(/1001 characters/);
    expect(parseShareUrl('?seed=1e20').problems).toHaveLength(1);
    expect(parseShareUrl('?seed=-7').values).toEqual({ seed: -7 });
  });
});
