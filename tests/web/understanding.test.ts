// "Understood as" (web/engine/understanding.ts): the same results as motionscribe.understanding on the Python
// golden, and the engine's wiring (loaded with the bundle, answered by understand() and with each generation).
import { createHash } from 'node:crypto';
import { cpSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';
import { Engine } from '../../web/engine/engine';
import { Understanding, letters, understoodLine, type UnderstandingFile } from '../../web/engine/understanding';
import { fileLoader } from './fileLoader';

const ROOT = path.resolve(__dirname, '../..');
const FILE = path.join(ROOT, 'public/models/bandai/understanding.json');
const GOLDEN = path.join(ROOT, 'tests/fixtures/golden/understanding.json');
const FIXTURES = path.join(ROOT, 'public/models/fixtures');

interface GoldenCase {
  text: string; content: string; style: string | null; score: number; english: boolean; in_domain: boolean;
  weak: boolean; nearest: string; suggestions: string[]; line: string; menu_style: string; conditioning: string;
}
const readJson = <T>(file: string): T => JSON.parse(readFileSync(file, 'utf8')) as T;
const understanding = new Understanding(readJson<UnderstandingFile>(FILE));

function goldenEmbeddings(block: { shape: [number, number]; data: string }): Float32Array[] {
  const bytes = Buffer.from(block.data, 'base64');
  const all = new Float32Array(bytes.buffer, bytes.byteOffset, bytes.length / 4);
  return Array.from({ length: block.shape[0] }, (_, i) => all.slice(i * block.shape[1], (i + 1) * block.shape[1]));
}

describe('the rule, against the Python golden', () => {
  const golden = readJson<{ embeddings: { shape: [number, number]; data: string }; cases: GoldenCase[] }>(GOLDEN);
  const embeddings = goldenEmbeddings(golden.embeddings);

  it('has in- and out-of-domain, English and non-English cases', () => {
    expect(golden.cases.length).toBeGreaterThanOrEqual(20);
    expect(new Set(golden.cases.map((c) => c.in_domain))).toEqual(new Set([true, false]));
    expect(golden.cases.some((c) => !c.english)).toBe(true);
  });

  it.each(golden.cases.map((c, i) => [c.text, i] as const))('%s', (_text, i) => {
    const want = golden.cases[i];
    const got = understanding.understand(want.text, embeddings[i]);
    expect({
      content: got.content, style: got.style, english: got.english, in_domain: got.inDomain, weak: got.weak,
      nearest: got.nearest, suggestions: got.suggestions, line: understoodLine(got),
    }).toEqual({
      content: want.content, style: want.style, english: want.english, in_domain: want.in_domain, weak: want.weak,
      nearest: want.nearest, suggestions: want.suggestions, line: want.line,
    });
    expect(got.score).toBeCloseTo(want.score, 9);
    expect(understanding.conditioning(want.text, got, want.menu_style)).toBe(want.conditioning);
    expect(understanding.conditioning(want.text, got, undefined)).toBe(want.text);
  });
});

describe('the style menu', () => {
  it('offers every style of the file and refuses one it does not know', () => {
    expect(understanding.styles.map((s) => s.id)).toContain('elderly');
    expect(understanding.styles).toHaveLength(19);
    expect(understanding.styleCaption('walk-back', 'tired')).toMatch(/^A person .+ wearily\.$/);
    expect(() => understanding.styleCaption('walk-back', 'sleepy')).toThrow(/Unknown style "sleepy"; this bundle knows: .*tired/);
  });
  it('refuses a file without the style caption words', () => {
    const file = readJson<UnderstandingFile>(FILE);
    delete (file.styles[0] as { adverb?: string }).adverb;
    expect(() => new Understanding(file)).toThrow(new RegExp(`no style-menu phrase or adverb for ${file.styles[0].id}`));
  });
});

describe('the language check and the words', () => {
  it('splits runs of letters as Python does', () => {
    expect(letters('Une personne, marche-t-elle? 3x')).toEqual(['une', 'personne', 'marche', 't', 'elle', 'x']);
  });
  it.each([
    ['a person walks forward', true], ["I'm going for a jog", true], ['walk to the left, por favor', true],
    ['una persona camina hacia adelante', false], ['une femme marche avec le chien', false], ['человек идет вперед', false],
  ] as const)('%s -> english %s', (text, english) => {
    expect(understanding.isEnglish(text)).toBe(english);
  });
  it('refuses an embedding of the wrong size and a file of another format', () => {
    expect(() => understanding.similarities(new Float32Array(3))).toThrow(/3 values/);
    expect(() => new Understanding({ format: 'other' } as UnderstandingFile)).toThrow(/Not an understanding file/);
  });
});

describe('the engine', () => {
  const scratch: string[] = [];
  afterAll(() => scratch.forEach((d) => rmSync(d, { recursive: true, force: true })));

  /** The fixture bundle with the bandai understanding file (same hidden size; its results mean nothing there). */
  function bundleWithUnderstanding(edit: (bytes: Buffer) => Buffer = (b) => b): string {
    const dir = mkdtempSync(path.join(tmpdir(), 'motionscribe-understanding-'));
    scratch.push(dir);
    cpSync(FIXTURES, dir, { recursive: true });
    const bytes = readFileSync(FILE);
    writeFileSync(path.join(dir, 'understanding.json'), edit(bytes));
    const manifest = readJson<Record<string, unknown>>(path.join(dir, 'manifest.json'));
    manifest.understanding = { file: 'understanding.json', sha256: createHash('sha256').update(bytes).digest('hex'), bytes: bytes.length };
    writeFileSync(path.join(dir, 'manifest.json'), JSON.stringify(manifest));
    return path.join(dir, 'manifest.json');
  }
  const load = (manifest: string) => Engine.load(manifest, { loader: fileLoader(), runtime: { numThreads: 1 } });

  it('understands a prompt, and every generation carries the same understanding', async () => {
    const engine = await load(bundleWithUnderstanding());
    const understood = await engine.understand('a person walks forward');
    expect(understood).not.toBeNull();
    expect(understood!.known).toHaveLength(24);
    expect(understood!.suggestions).toHaveLength(3);
    const result = await engine.generate({ text: 'a person walks forward', seconds: 1, seed: 3 });
    expect(result.understood).toEqual(understood);
  });

  it('generates a picked style from the style caption, and refuses an unknown style before any model runs', async () => {
    const engine = await load(bundleWithUnderstanding());
    const understood = (await engine.understand('a person walks forward'))!;
    const styled = await engine.generate({ text: 'a person walks forward', seconds: 1, seed: 3, style: 'elderly' });
    const caption = understanding.styleCaption(understood.content, 'elderly');
    expect(styled.style).toEqual({ id: 'elderly', conditioning: caption });
    expect(styled.understood).toEqual(understood);
    const direct = await engine.generate({ text: caption, seconds: 1, seed: 3 });
    expect(Array.from(styled.tokens)).toEqual(Array.from(direct.tokens));
    expect((await engine.generate({ text: 'a person walks forward', seconds: 1, seed: 3 })).style).toBeUndefined();
    await expect(engine.generate({ text: 'a person walks forward', seconds: 1, seed: 3, style: 'sleepy' }))
      .rejects.toThrow(/Unknown style "sleepy"/);
  });

  it('reads every segment of a chain with a picked style as its style caption', async () => {
    const engine = await load(bundleWithUnderstanding());
    const caption = async (text: string) => understanding.styleCaption((await engine.understand(text))!.content, 'tired');
    const segments = [{ text: 'walk forward', seconds: 1 }, { text: 'bow', seconds: 1 }];
    const generator = 'masked_joint2d';
    const styled = await engine.chain({ segments, generator, seed: 3, style: 'tired' });
    const direct = await engine.chain({ segments: [{ text: await caption('walk forward'), seconds: 1 }, { text: await caption('bow'), seconds: 1 }], generator, seed: 3 });
    expect(Array.from(styled.tokens)).toEqual(Array.from(direct.tokens));
    expect(styled.style).toEqual({ id: 'tired' });
    expect(styled.composition!.segments.map((s) => s.text)).toEqual(['walk forward', 'bow']);
    await expect(engine.chain({ segments, generator, seed: 3, style: 'sleepy' })).rejects.toThrow(/Unknown style "sleepy"/);
  });

  it('reads a prompt with a picked style as the chain does (the chain panel shows it), and refuses an unknown style', async () => {
    const engine = await load(bundleWithUnderstanding());
    const reads = (await Promise.all(['walk forward', 'bow'].map((text) => engine.reads(text, 'tired')))) as string[];
    expect(reads[0]).toBe(understanding.styleCaption((await engine.understand('walk forward'))!.content, 'tired'));
    const generator = 'masked_joint2d';
    const styled = await engine.chain({ segments: [{ text: 'walk forward', seconds: 1 }, { text: 'bow', seconds: 1 }], generator, seed: 3, style: 'tired' });
    const direct = await engine.chain({ segments: reads.map((text) => ({ text, seconds: 1 })), generator, seed: 3 });
    expect(Array.from(styled.tokens)).toEqual(Array.from(direct.tokens));
    await expect(engine.reads('walk forward', 'sleepy')).rejects.toThrow(/Unknown style "sleepy"/);
  });

  it('says nothing for a bundle without an understanding file', async () => {
    const engine = await load(path.join(FIXTURES, 'manifest.json'));
    expect(await engine.understand('a person walks forward')).toBeNull();
    expect(await engine.reads('a person walks forward', 'elderly')).toBeNull();
    expect((await engine.generate({ text: 'a person walks forward', seconds: 1, seed: 3 })).understood).toBeUndefined();
    await expect(engine.generate({ text: 'a person walks forward', seconds: 1, seed: 3, style: 'elderly' }))
      .rejects.toThrow(/no understanding file/);
  });

  it('refuses a damaged understanding file, naming it', async () => {
    const manifest = bundleWithUnderstanding((b) => Buffer.from(b.toString('utf8').replace('"threshold":0.', '"threshold":1.')));
    await expect(load(manifest)).rejects.toThrow(/understanding/);
  });
});
