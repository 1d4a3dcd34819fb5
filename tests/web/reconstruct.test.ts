// Reconstruction: the MPJPE math against the Python evaluation's golden, and the engine's reconstruct() on the
// fixture bundle, including a bundle of tokenizers only whose text encoder lives in a sibling folder.
import { cpSync, mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import type { Manifest } from '../../web/contracts/manifest';
import { GenerateRequestError } from '../../web/engine/api';
import { Engine } from '../../web/engine/engine';
import { NO_GENERATOR_MESSAGE } from '../../web/engine/messages';
import { firstMissingJoint, mpjpe, PIXELS_PER_UNIT, trimFrames, unitsToPixels } from '../../web/engine/reconstruct';
import { tokenizerFolder } from '../../web/engine/tokenizerFolder';
import { fileLoader } from './fileLoader';

interface Tensor { shape: number[]; data: number[] }
const ROOT = path.resolve(__dirname, '../..');
const FIXTURES = path.join(ROOT, 'public/models/fixtures');
const readJson = (file: string) => JSON.parse(readFileSync(file, 'utf8'));
const load = (manifest: string) => Engine.load(manifest, { loader: fileLoader(), runtime: { numThreads: 1 } });

describe('MPJPE as export/motionscribe/eval/reconstruction.py computes it', () => {
  const golden: {
    downsample: number; pixels_per_unit: number; original: Tensor; frames_used: number; reconstruction: Tensor;
    mpjpe: number; mpjpe_px: number;
  } = readJson(path.join(ROOT, 'tests/fixtures/golden/mpjpe.json'));

  it('trims to a multiple of the downsample, then matches the Python figure in units and 512-px pixels', () => {
    expect(PIXELS_PER_UNIT).toBe(golden.pixels_per_unit);
    const used = trimFrames(Float32Array.from(golden.original.data), golden.downsample);
    expect(used.length / 36).toBe(golden.frames_used);
    const error = mpjpe(used, Float32Array.from(golden.reconstruction.data));
    expect(error).toBeCloseTo(golden.mpjpe, 6);
    expect(unitsToPixels(error)).toBeCloseTo(golden.mpjpe_px, 4);
  });

  it('is the mean Euclidean joint distance', () => {
    const a = new Float32Array(2 * 36);
    const b = a.map((_, i) => (i < 36 ? (i % 2 === 0 ? 3 : 4) : 0)); // frame 0 off by (3, 4), frame 1 exact
    expect(mpjpe(a, b)).toBe(2.5);
    expect(unitsToPixels(1)).toBeCloseTo(409.6, 10);
  });

  it('refuses motions of different lengths, non-finite joints and too few frames', () => {
    expect(() => mpjpe(new Float32Array(36), new Float32Array(72))).toThrow(/Cannot compare 1 frames with 2/);
    const nan = new Float32Array(36);
    nan[7] = NaN;
    expect(() => mpjpe(nan, new Float32Array(36))).toThrow(/finite/);
    expect(firstMissingJoint(nan)).toEqual([0, 3]);
    expect(firstMissingJoint(new Float32Array(72))).toBeNull();
    expect(() => trimFrames(new Float32Array(3 * 36), 4)).toThrow(/3 frames; the tokenizer needs at least 4/);
    expect(trimFrames(new Float32Array(9 * 36), 4).length).toBe(8 * 36);
  });
});

describe('tokenizerFolder', () => {
  it('resolves a sibling or the bundle folder itself to a root and a plain name', () => {
    expect(tokenizerFolder('http://127.0.0.1:4173/models/bandai/', '../minilm')).toEqual({ root: 'http://127.0.0.1:4173/models/', name: 'minilm' });
    expect(tokenizerFolder('http://127.0.0.1:4173/models/fixtures/', 'text')).toEqual({ root: 'http://127.0.0.1:4173/models/fixtures/', name: 'text' });
    expect(tokenizerFolder('http://h/models/minilm/', '.')).toEqual({ root: 'http://h/models/', name: 'minilm' });
    expect(tokenizerFolder('/srv/my models/b/', '../text dir/')).toEqual({ root: '/srv/my models/', name: 'text dir' });
    expect(() => tokenizerFolder('/srv/b/', '/etc')).toThrow(/relative/);
  });
});

describe('engine.reconstruct on the fixture bundle', () => {
  let engine: Engine;
  const golden: { tokenizers: { id: string; encoder_input: Tensor; encoder_tokens: Tensor }[] } =
    readJson(path.join(ROOT, 'tests/fixtures/golden/fixture_bundle.json'));
  beforeAll(async () => {
    engine = await load(path.join(FIXTURES, 'manifest.json'));
  });

  it.each(golden.tokenizers.map((t) => [t.id, t] as const))('%s: Python ORT tokens, consistent error figures', async (id, t) => {
    const input = Float32Array.from(t.encoder_input.data);
    // two extra frames: they are left out, as the Python evaluation trims
    const frames = new Float32Array(input.length + 72);
    frames.set(input);
    frames.set(input.subarray(input.length - 72), input.length);
    const r = await engine.reconstruct({ frames, fps: 20, tokenizer: id });
    expect(Array.from(r.tokens)).toEqual(t.encoder_tokens.data);
    expect(r.frameCount).toBe(16);
    expect(r.droppedFrames).toBe(2);
    expect(r.original).toEqual(input);
    expect(r.motion.length).toBe(input.length);
    expect(r.mpjpe).toBe(mpjpe(r.original, r.motion));
    expect(r.mpjpePx).toBe(r.mpjpe * PIXELS_PER_UNIT);
    expect(r.mpjpe).toBeGreaterThan(0);
    const again = await engine.reconstruct({ frames, fps: 20, tokenizer: id });
    expect(again.motion).toEqual(r.motion);
  });

  it('refuses another frame rate, missing joints, unknown tokenizers and too-short motions', async () => {
    const frames = new Float32Array(8 * 36);
    await expect(engine.reconstruct({ frames, fps: 30, tokenizer: 'conv2d' })).rejects.toThrow(/30 fps; this bundle's tokenizers work at 20 fps/);
    const holed = frames.slice();
    holed[36 + 2] = NaN;
    await expect(engine.reconstruct({ frames: holed, fps: 20, tokenizer: 'conv2d' })).rejects.toThrow(/Frame 2, joint neck has no position/);
    await expect(engine.reconstruct({ frames, fps: 20, tokenizer: 'nope' })).rejects.toThrow(GenerateRequestError);
    await expect(engine.reconstruct({ frames: frames.subarray(0, 3 * 36), fps: 20, tokenizer: 'conv2d' })).rejects.toThrow(/needs at least 4/);
  });
});

describe('a bundle of tokenizers only, sharing a sibling folder text encoder', () => {
  const scratch = mkdtempSync(path.join(tmpdir(), 'motionscribe-models-'));
  afterAll(() => rmSync(scratch, { recursive: true, force: true }));

  function tokenizersOnlyBundle(): string {
    // models/shared/ holds the text encoder and its tokenizer files at its root ("."-style, like minilm/)
    const shared = path.join(scratch, 'shared');
    mkdirSync(shared);
    cpSync(path.join(FIXTURES, 'text'), shared, { recursive: true });
    cpSync(path.join(FIXTURES, 'text_encoder.onnx'), path.join(shared, 'text_encoder.onnx'));
    const bundle = path.join(scratch, 'tokens');
    mkdirSync(bundle);
    const manifest: Manifest = readJson(path.join(FIXTURES, 'manifest.json'));
    for (const t of manifest.tokenizers) {
      for (const f of [t.encoder.file, t.decoder.file]) cpSync(path.join(FIXTURES, f), path.join(bundle, f));
    }
    manifest.id = 'tokens';
    manifest.generators = [];
    manifest.text_encoder.onnx.file = '../shared/text_encoder.onnx';
    manifest.text_encoder.tokenizer_dir = '../shared';
    writeFileSync(path.join(bundle, 'manifest.json'), JSON.stringify(manifest));
    return path.join(bundle, 'manifest.json');
  }

  it('loads, refuses to generate with a clear message, and reconstructs', async () => {
    const engine = await load(tokenizersOnlyBundle());
    expect(engine.manifest.generators).toEqual([]);
    await expect(engine.generate({ text: 'a person waves', seconds: 2, seed: 1 })).rejects.toThrow(NO_GENERATOR_MESSAGE);
    const tokens = engine.text.tokenize('a person waves');
    expect(tokens.inputIds.length).toBeGreaterThan(2); // the shared tokenizer files were found
    const r = await engine.reconstruct({ frames: new Float32Array(12 * 36).fill(0.1), fps: 20, tokenizer: 'joint2d' });
    expect(r.tokens.length).toBe(3 * r.columns);
    expect(r.frameCount).toBe(12);
  });
});
