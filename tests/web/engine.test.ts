// The engine's failure modes, each with a message that says what and where, and its determinism.
import { cpSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { afterAll, beforeAll, describe, expect, it, vi } from 'vitest';
import { ManifestError } from '../../web/contracts/manifest';
import { GenerateRequestError, TextInputError } from '../../web/engine/api';
import { Engine } from '../../web/engine/engine';
import { ModelLoadError } from '../../web/engine/session';
import { fileLoader } from './fileLoader';

const FIXTURES = path.resolve(__dirname, '../../public/models/fixtures');
const load = (manifest: string) => Engine.load(manifest, { loader: fileLoader(), runtime: { numThreads: 1 } });

/** A scratch copy of the fixture bundle to break. */
function copyBundle(): string {
  const dir = mkdtempSync(path.join(tmpdir(), 'motionscribe-bundle-'));
  cpSync(FIXTURES, dir, { recursive: true });
  scratch.push(dir);
  return dir;
}
const scratch: string[] = [];
afterAll(() => scratch.forEach((d) => rmSync(d, { recursive: true, force: true })));

describe('loading a broken bundle', () => {
  it('names a missing file', async () => {
    const dir = copyBundle();
    const manifest = JSON.parse(readFileSync(path.join(dir, 'manifest.json'), 'utf8'));
    rmSync(path.join(dir, manifest.generators[0].onnx.file));
    const err = await load(path.join(dir, 'manifest.json')).catch((e: Error) => e);
    expect(err).toBeInstanceOf(ManifestError);
    expect((err as Error).message).toContain(`generator "${manifest.generators[0].id}" file "${manifest.generators[0].onnx.file}" is missing`);
  });

  it('refuses a model whose bytes do not match the manifest sha256', async () => {
    const dir = copyBundle();
    const manifest = JSON.parse(readFileSync(path.join(dir, 'manifest.json'), 'utf8'));
    const file = path.join(dir, manifest.text_encoder.onnx.file);
    const bytes = readFileSync(file);
    bytes[bytes.length - 1] ^= 0xff;
    writeFileSync(file, bytes);
    const err = await load(path.join(dir, 'manifest.json')).catch((e: Error) => e);
    expect(err).toBeInstanceOf(ModelLoadError);
    expect((err as Error).message).toMatch(/text encoder "text_encoder.onnx" has sha256 [0-9a-f]{64}, the manifest says/);
  });

  it('reports a manifest that is not JSON', async () => {
    const dir = copyBundle();
    writeFileSync(path.join(dir, 'manifest.json'), '{"schema_version": 1,');
    const err = await load(path.join(dir, 'manifest.json')).catch((e: Error) => e);
    expect(err).toBeInstanceOf(ManifestError);
    expect((err as Error).message).toContain('is not valid JSON');
  });
});

describe('loading order', () => {
  it('builds the text tokenizer while the text encoder graph is still being read', async () => {
    const manifestPath = path.join(FIXTURES, 'manifest.json');
    const graph = path.basename(JSON.parse(readFileSync(manifestPath, 'utf8')).text_encoder.onnx.file);
    const files = fileLoader();
    let release!: () => void;
    const held = new Promise<void>((resolve) => { release = resolve; });
    const loader = { ...files, read: async (location: string) => {
      if (path.basename(location) === graph) await held;
      return files.read(location);
    } };
    performance.clearMeasures('motionscribe:text tokenizer');
    const loading = Engine.load(manifestPath, { loader, runtime: { numThreads: 1 } });
    await vi.waitFor(() => expect(performance.getEntriesByName('motionscribe:text tokenizer')).toHaveLength(1),
      { timeout: 30_000, interval: 20 });
    release();
    expect((await loading).manifest.id).toBe('fixtures');
  });
});

describe('generating', () => {
  let engine: Engine;
  beforeAll(async () => {
    engine = await load(path.join(FIXTURES, 'manifest.json'));
  });
  const base = { text: 'a person jumps twice', seconds: 2 as const, seed: 3 };

  it('refuses empty and too-long text with a message for people', async () => {
    await expect(engine.generate({ ...base, text: '  \n' })).rejects.toThrow(TextInputError);
    const long = 'walk forward and then turn around slowly '.repeat(10);
    await expect(engine.generate({ ...base, text: long })).rejects.toThrow(/tokens long; this model reads at most 64/);
  });

  it('refuses unknown generators and out-of-range settings', async () => {
    await expect(engine.generate({ ...base, generator: 'nope' })).rejects.toThrow(/no generator "nope" \(it has ar_conv2d, masked_joint2d\)/);
    await expect(engine.generate({ ...base, temperature: -1 })).rejects.toThrow(GenerateRequestError);
    await expect(engine.generate({ ...base, topP: 0 })).rejects.toThrow(/Top-p/);
    await expect(engine.generate({ ...base, seed: 1.5 })).rejects.toThrow(/Seed/);
    await expect(engine.generate({ ...base, seconds: 0 })).rejects.toThrow(/positive number of seconds/);
  });

  it.each(['ar_conv2d', 'masked_joint2d'])('%s: same seed, same motion; another seed, another motion', async (generator) => {
    const a = await engine.generate({ ...base, generator });
    const b = await engine.generate({ ...base, generator });
    const c = await engine.generate({ ...base, generator, seed: 4 });
    expect(Array.from(b.tokens)).toEqual(Array.from(a.tokens));
    expect(b.frames).toEqual(a.frames);
    expect(Array.from(c.tokens)).not.toEqual(Array.from(a.tokens));
    expect(a.frameCount).toBe(40); // 2 s at 20 fps = 10 tokens of 4 frames
    expect(a.fps).toBe(20);
    expect(a.timings.total_ms).toBeGreaterThan(0);
  });

  it('auto duration uses the length estimator (masked) or the end token (autoregressive)', async () => {
    const masked = await engine.generate({ ...base, generator: 'masked_joint2d', seconds: 'auto' });
    const text = await engine.text.encode(base.text);
    const generator = await engine.generator('masked_joint2d');
    expect(masked.tokens.length / masked.columns).toBe(await (generator as { estimateLength: (t: typeof text) => Promise<number> }).estimateLength(text));
    const ar = await engine.generate({ ...base, generator: 'ar_conv2d', seconds: 'auto' });
    expect(ar.tokens.length).toBeGreaterThan(0);
    expect(ar.tokens.length).toBeLessThanOrEqual(49);
  });
});
