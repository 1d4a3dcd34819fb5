// The iframe embed's postMessage rules: an allowlist of exact origins (never '*'), messages acted on only
// from the parent window and an allowed origin, and only well-formed requests.
import { describe, expect, it } from 'vitest';
import { acceptsMessage, parseAllowOrigins, parseRequest } from '../../web/widget/embedProtocol';

describe('parseAllowOrigins', () => {
  it('reads origins separated by spaces or commas, without duplicates, a trailing slash allowed', () => {
    expect(parseAllowOrigins('https://a.example, http://127.0.0.1:4274 https://a.example/')).toEqual({
      origins: ['https://a.example', 'http://127.0.0.1:4274'], problems: [],
    });
  });

  it('refuses "*", paths, other schemes and non-URLs, naming each', () => {
    const { origins, problems } = parseAllowOrigins('* https://a.example/page ftp://b.example nonsense https://ok.example');
    expect(origins).toEqual(['https://ok.example']);
    expect(problems).toHaveLength(4);
    expect(problems[0]).toContain('"*" is not accepted');
    expect(problems[1]).toContain('"https://a.example/page" is not an origin');
    expect(problems[2]).toContain('ftp://b.example');
    expect(problems[3]).toContain('nonsense');
  });

  it('says so when nothing is allowed', () => {
    expect(parseAllowOrigins(null)).toEqual({ origins: [], problems: [expect.stringContaining('allow-origins is empty')] });
    expect(parseAllowOrigins('  ').origins).toEqual([]);
  });
});

describe('acceptsMessage', () => {
  const parent = { name: 'parent window' };
  const allowed = ['https://host.example'];

  it('acts on the parent at an allowed origin', () => {
    expect(acceptsMessage({ origin: 'https://host.example', source: parent }, allowed, parent)).toBe(true);
  });

  it('ignores a disallowed origin, even from the parent', () => {
    expect(acceptsMessage({ origin: 'https://evil.example', source: parent }, allowed, parent)).toBe(false);
    expect(acceptsMessage({ origin: 'https://host.example:8443', source: parent }, allowed, parent)).toBe(false);
    expect(acceptsMessage({ origin: 'null', source: parent }, allowed, parent)).toBe(false);
  });

  it('ignores another window at an allowed origin (a sibling frame, a popup)', () => {
    expect(acceptsMessage({ origin: 'https://host.example', source: { name: 'sibling' } }, allowed, parent)).toBe(false);
  });

  it('ignores everything when the embed has no parent (opened on its own)', () => {
    expect(acceptsMessage({ origin: 'https://host.example', source: null }, allowed, null)).toBe(false);
  });
});

describe('parseRequest', () => {
  it('takes a well-formed request and defaults its arguments', () => {
    expect(parseRequest({ source: 'motion-scribe', id: 3, method: 'play' })).toEqual({ source: 'motion-scribe', id: 3, method: 'play', args: [] });
    expect(parseRequest({ source: 'motion-scribe', id: 'a', method: 'generate', args: [{ prompt: 'x' }] })?.args).toEqual([{ prompt: 'x' }]);
  });

  it('ignores other messages on the channel and unknown methods', () => {
    for (const data of [null, 'play', { id: 1, method: 'play' }, { source: 'motion-scribe', id: 1, method: 'eval' },
      { source: 'motion-scribe', method: 'play' }, { source: 'motion-scribe', id: {}, method: 'play' }]) {
      expect(parseRequest(data)).toBeNull();
    }
  });
});
