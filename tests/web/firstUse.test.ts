// First use (issue #20 item 3) through the engine as the worker runs it: loading reads only what the first
// generation needs (no request per file up front), the chosen generator instead of the bundle's first, and with a
// FileCache the next load reads the checked files from there, also with no network, until a file's sha256 changes.
import { cpSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { afterAll, describe, expect, it, vi } from 'vitest';
import { ManifestError, type Manifest } from '../../web/contracts/manifest';
import { Engine } from '../../web/engine/engine';
import { LoadError, memoryFileCache, sha256Hex, type FileCache, type Loader } from '../../web/engine/loader';
import { fileLoader } from './fileLoader';

const FIXTURES = path.resolve(__dirname, '../../public/models/fixtures');
const MANIFEST = path.join(FIXTURES, 'manifest.json');
const manifest: Manifest = JSON.parse(readFileSync(MANIFEST, 'utf8'));
const scratch: string[] = [];
afterAll(() => scratch.forEach((d) => rmSync(d, { recursive: true, force: true })));

/** fileLoader, counting reads and size checks by file name; `offline` makes every read fail as fetch does offline. */
function countingLoader(options: { offline?: boolean } = {}) {
  const inner = fileLoader();
  const reads: string[] = [];
  const sizes: string[] = [];
  const loader: Loader = {
    ...inner,
    async read(location) {
      reads.push(path.relative(FIXTURES, location));
      if (options.offline) throw new LoadError(`Could not fetch ${location}: Failed to fetch`, location);
      return inner.read(location);
    },
    async readText(location) {
      return new TextDecoder().decode(await this.read(location));
    },
    async size(location) {
      sizes.push(path.relative(FIXTURES, location));
      return inner.size(location);
    },
  };
  return { loader, reads, sizes };
}

const load = (loader: Loader, extra: { cache?: FileCache; generator?: string; manifest?: string } = {}) =>
  Engine.load(extra.manifest ?? MANIFEST, { loader, runtime: { numThreads: 1 }, cache: extra.cache, generator: extra.generator });

/** The files the first generation with `id` needs (manifestLoader's rule, written out here from the manifest). */
function needed(id: string): string[] {
  const g = manifest.generators.find((x) => x.id === id)!;
  const decoder = manifest.tokenizers.find((t) => t.id === g.tokenizer)!.decoder.file;
  const dir = manifest.text_encoder.tokenizer_dir;
  return ['manifest.json', manifest.text_encoder.onnx.file, `${dir}/tokenizer.json`, `${dir}/tokenizer_config.json`,
    g.onnx.file, ...[g.text_onnx, g.length_estimator].flatMap((f) => (f ? [f.file] : [])), decoder].sort();
}

describe('loading for the first generation', () => {
  it.each(manifest.generators.map((g) => [g.id]))('with %s chosen, reads only what it needs, each file once, and checks no size', async (id) => {
    const { loader, reads, sizes } = countingLoader();
    const engine = await load(loader, { generator: id });
    expect([...reads].sort()).toEqual(needed(id));
    expect(sizes).toEqual([]);
    const result = await engine.generate({ text: 'a person waves', generator: id, seconds: 1, seed: 1 });
    expect(result.frameCount).toBeGreaterThan(0);
    expect([...reads].sort()).toEqual(needed(id));
  });

  it('loads the bundle\'s first generator when the chosen one is not in it, and the others on first use', async () => {
    const { loader, reads } = countingLoader();
    const engine = await load(loader, { generator: 'no_such_generator' });
    const first = manifest.generators[0].id;
    expect([...reads].sort()).toEqual(needed(first));
    const other = manifest.generators[1];
    await engine.generate({ text: 'a person waves', generator: other.id, seconds: 1, seed: 1 });
    expect(reads).toContain(other.onnx.file);
    expect(reads.some((f) => f.includes('encoder.onnx') && f !== manifest.text_encoder.onnx.file), 'no tokenizer encoder').toBe(false);
  });

  it('names a missing file from the read that failed, asking for its size only then', async () => {
    const dir = mkdtempSync(path.join(tmpdir(), 'motionscribe-firstuse-'));
    scratch.push(dir);
    cpSync(FIXTURES, dir, { recursive: true });
    rmSync(path.join(dir, manifest.text_encoder.onnx.file));
    const err = await load(fileLoader(), { manifest: path.join(dir, 'manifest.json') }).catch((e: Error) => e);
    expect(err).toBeInstanceOf(ManifestError);
    expect((err as Error).message).toContain(`text encoder file "${manifest.text_encoder.onnx.file}" is missing`);
  });
});

describe('the next visit, from the file cache', () => {
  it('keeps every checked file it read, and loads and generates from the cache with no network', async () => {
    const cache = memoryFileCache();
    const first = countingLoader();
    await load(first.loader, { cache });
    await new Promise((r) => setTimeout(r, 50)); // the cache is written in the background
    expect([...cache.entries.keys()].map((l) => path.relative(FIXTURES, l)).sort()).toEqual(needed(manifest.generators[0].id));

    const offline = countingLoader({ offline: true });
    const engine = await load(offline.loader, { cache });
    expect(offline.reads, 'only the manifest is asked of the network').toEqual(['manifest.json']);
    const result = await engine.generate({ text: 'a person waves', seconds: 1, seed: 1 });
    expect(result.frameCount).toBeGreaterThan(0);
  });

  it('neither hashes nor stores again what it read from the cache (the manifest only, which came from the network)', async () => {
    const cache = memoryFileCache();
    await load(fileLoader(), { cache });
    await new Promise((r) => setTimeout(r, 50));
    const stored: string[] = [];
    const watching: FileCache = { get: (l) => cache.get(l), put: (l, f) => { stored.push(path.relative(FIXTURES, l)); return cache.put(l, f); } };
    const digest = vi.spyOn(crypto.subtle, 'digest');
    try {
      await load(fileLoader(), { cache: watching });
      await new Promise((r) => setTimeout(r, 50));
      expect(stored).toEqual(['manifest.json']);
      expect(digest).toHaveBeenCalledTimes(1);
    } finally {
      digest.mockRestore();
    }
  });

  it('reads a file again when its sha256 in the manifest changed, and keeps the new copy in its place', async () => {
    const dir = mkdtempSync(path.join(tmpdir(), 'motionscribe-firstuse-'));
    scratch.push(dir);
    cpSync(FIXTURES, dir, { recursive: true });
    const at = path.join(dir, 'manifest.json');
    const cache = memoryFileCache();
    await load(fileLoader(), { cache, manifest: at });
    await new Promise((r) => setTimeout(r, 50));

    // A new tokenizer.json (same meaning, other bytes) and the manifest that says so.
    const m = JSON.parse(readFileSync(at, 'utf8'));
    const tokenizerFile = path.join(dir, m.text_encoder.tokenizer_dir, 'tokenizer.json');
    const changed = Buffer.from(`${readFileSync(tokenizerFile, 'utf8').trimEnd()}\n\n`);
    writeFileSync(tokenizerFile, changed);
    const sum = m.text_encoder.tokenizer_files.find((f: { file: string }) => f.file === 'tokenizer.json');
    sum.sha256 = await sha256Hex(changed);
    sum.bytes = changed.length;
    writeFileSync(at, JSON.stringify(m));

    const reads: string[] = [];
    const inner = fileLoader();
    const watching: Loader = { ...inner, read: (l) => { reads.push(path.basename(l)); return inner.read(l); } };
    await load(watching, { cache, manifest: at });
    expect(reads.sort()).toEqual(['manifest.json', 'tokenizer.json']);
    await new Promise((r) => setTimeout(r, 50));
    expect(cache.entries.get(tokenizerFile)?.sha256).toBe(sum.sha256);
  });

  it('believes a server that answers: a missing manifest is an error even with a cached copy', async () => {
    const cache = memoryFileCache();
    await load(fileLoader(), { cache });
    const gone: Loader = { ...fileLoader(), read: async (l) => { throw new LoadError(`Could not fetch ${l}: HTTP 404`, l, 404, true); } };
    await expect(load(gone, { cache })).rejects.toThrow(/HTTP 404/);
  });

  it('refuses a damaged file from the network without keeping it, naming it', async () => {
    const dir = mkdtempSync(path.join(tmpdir(), 'motionscribe-firstuse-'));
    scratch.push(dir);
    cpSync(FIXTURES, dir, { recursive: true });
    const file = path.join(dir, manifest.text_encoder.tokenizer_dir, 'tokenizer.json');
    const bytes = readFileSync(file);
    bytes[Math.floor(bytes.length / 2)] ^= 0x01;
    writeFileSync(file, bytes);
    const cache = memoryFileCache();
    const err = await load(fileLoader(), { cache, manifest: path.join(dir, 'manifest.json') }).catch((e: Error) => e);
    expect((err as Error).message).toContain('text tokenizer file "text/tokenizer.json" has sha256');
    await new Promise((r) => setTimeout(r, 50));
    expect(cache.entries.has(file)).toBe(false);
  });
});
