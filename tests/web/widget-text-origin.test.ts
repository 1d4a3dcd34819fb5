// transformers.js's fetches for the text tokenizer go to the bundle's own origin (web/engine/text.ts), so the
// widget's worker, a blob: module on another site, reads a bundle hosted beside the widget.
import { afterEach, describe, expect, it, vi } from 'vitest';
import { fetchOnOrigin, localModelPath } from '../../web/engine/text';

afterEach(() => vi.unstubAllGlobals());

describe('text tokenizer location', () => {
  it('gives transformers.js the bundle folder as a root-relative path, whichever site it is on', () => {
    expect(localModelPath('https://models.example/models/fixtures/')).toBe('/models/fixtures/');
    expect(localModelPath('/abs/path/models/')).toBe('/abs/path/models/');
  });

  it('resolves root-relative fetches on the bundle\'s origin and passes full URLs through', async () => {
    const seen: string[] = [];
    vi.stubGlobal('fetch', async (input: string | URL) => {
      seen.push(String(input));
      return new Response('{}');
    });
    const get = fetchOnOrigin('https://models.example');
    await get('/models/fixtures/text/tokenizer.json');
    await get('https://other.example/x.json');
    expect(seen).toEqual(['https://models.example/models/fixtures/text/tokenizer.json', 'https://other.example/x.json']);
  });
});
