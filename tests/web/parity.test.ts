// Each bundle with goldens run by onnxruntime-web in Node (from buffers) against Python onnxruntime goldens
// (tests/fixtures/golden/<bundle>_bundle.json): graph outputs to 1e-4, seeded generations token for token.
// The fixture bundle always; shipped bundles (public/models/<id>/) once their goldens are written.
import { existsSync, readFileSync } from 'node:fs';
import path from 'node:path';
import { beforeAll, describe, expect, it } from 'vitest';
import type { GenerateRequest } from '../../web/engine/api';
import { Engine } from '../../web/engine/engine';
import type { AutoregressiveGenerator, MaskedGenerator } from '../../web/engine/generators';
import { padTokens } from '../../web/engine/text';
import { fileLoader } from './fileLoader';

interface Tensor { dtype: 'float32' | 'int64'; shape: number[]; data: number[] }
interface Settings { temperature: number; top_k: number; top_p: number; guidance_scale: number; steps?: number }
interface BundleGolden {
  text: { caption: string; input_ids: Tensor; attention_mask: Tensor; token_states: Tensor; sentence_embedding: Tensor };
  tokenizers: { id: string; encoder_input: Tensor; encoder_tokens: Tensor; decoder_input: Tensor; decoder_motion: Tensor }[];
  generators: {
    id: string;
    ar_steps?: { tokens: number[]; logits: Tensor[] };
    masked_pass?: { tokens: Tensor; logits: Tensor };
    length?: { length_logits: Tensor; argmax_tokens: number; min_length_quantile: number; min_tokens: number };
  }[];
  generations: {
    generator: string; seed: number; settings: Settings; n_tokens: number | null;
    tokens: number[] | number[][]; kept?: number[][]; editable?: boolean[][];
  }[];
}

const ROOT = path.resolve(__dirname, '../..');
const TOLERANCE = 1e-4;
const BUNDLES = [
  { id: 'fixtures', manifest: 'public/models/fixtures/manifest.json', golden: 'tests/fixtures/golden/fixture_bundle.json' },
  { id: 'bandai', manifest: 'public/models/bandai/manifest.json', golden: 'tests/fixtures/golden/bandai_bundle.json' },
].filter((b) => b.id === 'fixtures' || (existsSync(path.join(ROOT, b.manifest)) && existsSync(path.join(ROOT, b.golden))));

function expectClose(actual: ArrayLike<number>, expected: Tensor, what: string) {
  expect(actual.length, `${what}: length`).toBe(expected.data.length);
  let worst = 0;
  let at = -1;
  for (let i = 0; i < actual.length; i++) {
    const d = Math.abs(actual[i] - expected.data[i]);
    if (!(d <= worst)) { worst = d; at = i; }
  }
  expect(worst, `${what}: max |diff| ${worst} at ${at}`).toBeLessThanOrEqual(TOLERANCE);
}

describe.each(BUNDLES)('bundle $id', (bundle) => {
  const golden: BundleGolden = JSON.parse(readFileSync(path.join(ROOT, bundle.golden), 'utf8'));

  let engine: Engine;
  beforeAll(async () => {
    engine = await Engine.load(path.join(ROOT, bundle.manifest), { loader: fileLoader(), runtime: { numThreads: 1 } });
    // Load every generator up front so the per-test timings are the models', not the loading.
    await Promise.all(engine.manifest.generators.map((g) => engine.generator(g.id)));
  });

  const goldenText = () => ({
    tokenStates: Float32Array.from(golden.text.token_states.data),
    mask: golden.text.attention_mask.data,
    sentenceEmbedding: Float32Array.from(golden.text.sentence_embedding.data),
    length: golden.text.input_ids.shape[1],
    hidden: golden.text.token_states.shape[2],
  });

  describe('text encoder', () => {
    it('tokenizes the caption to the Python ids (transformers.js from the bundle folder)', () => {
      const tokens = engine.text.tokenize(golden.text.caption);
      expect(tokens.inputIds).toEqual(golden.text.input_ids.data);
      expect(tokens.attentionMask).toEqual(golden.text.attention_mask.data);
    });

    it('matches token_states and sentence_embedding', async () => {
      const text = await engine.text.encode(golden.text.caption);
      expectClose(text.tokenStates, golden.text.token_states, 'token_states');
      expectClose(text.sentenceEmbedding, golden.text.sentence_embedding, 'sentence_embedding');
    });

    it('gives the same outputs when the caption is padded to max_tokens (padding is masked)', async () => {
      const tokens = padTokens(engine.text.tokenize(golden.text.caption), engine.manifest.text_encoder.max_tokens);
      const padded = await engine.text.encodeTokens(tokens);
      const L = golden.text.input_ids.shape[1];
      expectClose(padded.tokenStates.subarray(0, L * padded.hidden), golden.text.token_states, 'padded token_states');
      expectClose(padded.sentenceEmbedding, golden.text.sentence_embedding, 'padded sentence_embedding');
    });
  });

  describe('motion tokenizers', () => {
    it.each(golden.tokenizers.map((t) => [t.id, t] as const))('%s encoder and decoder', async (id, t) => {
      const tokenizer = await engine.tokenizer(id);
      expect(Array.from(await tokenizer.encode(Float32Array.from(t.encoder_input.data)))).toEqual(t.encoder_tokens.data);
      expectClose(await tokenizer.decode(Int32Array.from(t.decoder_input.data)), t.decoder_motion, `${id} decoder motion`);
    });
  });

  describe('generator graphs', () => {
    for (const g of golden.generators) {
      if (g.ar_steps) {
        const steps = g.ar_steps;
        it(`${g.id}: guided autoregressive steps with the key/value cache`, async () => {
          const generator = (await engine.generator(g.id)) as AutoregressiveGenerator;
          const step = await generator.stepper(goldenText(), true);
          for (const [s, token] of steps.tokens.entries()) {
            expectClose(await step(token, s), steps.logits[s], `${g.id} step ${s} logits`);
          }
        });
      }
      if (g.masked_pass) {
        const pass = g.masked_pass;
        it(`${g.id}: one masked pass`, async () => {
          const generator = (await engine.generator(g.id)) as MaskedGenerator;
          expectClose(await generator.predict(goldenText(), Int32Array.from(pass.tokens.data), false), pass.logits, `${g.id} logits`);
        });
      }
      if (g.length) {
        const length = g.length;
        it(`${g.id}: length estimator`, async () => {
          const generator = await engine.generator(g.id);
          if (generator.kind === 'masked') {
            expectClose(await generator.lengthLogits(goldenText()), length.length_logits, `${g.id} length_logits`);
            expect(await generator.estimateLength(goldenText())).toBe(length.argmax_tokens);
          } else {
            expect(await generator.minAutoTokens(goldenText(), length.min_length_quantile)).toBe(length.min_tokens);
          }
        });
      }
    }
  });

  describe('seeded generations through the engine', () => {
    it.each(golden.generations.map((g, i) => [`${g.generator} seed ${g.seed}${g.kept ? ' (inpainting)' : ''}`, i] as const))(
      '%s gives the Python tokens',
      async (_name, i) => {
        const g = golden.generations[i];
        const request: GenerateRequest = {
          text: golden.text.caption,
          generator: g.generator,
          seconds: 'auto',
          tokenCount: g.n_tokens ?? undefined,
          seed: g.seed,
          temperature: g.settings.temperature,
          topK: g.settings.top_k,
          topP: g.settings.top_p,
          guidance: g.settings.guidance_scale,
          steps: g.settings.steps,
          inpaint: g.kept && g.editable
            ? { tokens: Int32Array.from(g.kept.flat()), editable: Uint8Array.from(g.editable.flat(), Number) }
            : undefined,
        };
        const result = await engine.generate(request);
        expect(Array.from(result.tokens)).toEqual(g.tokens.flat());
        const timeSteps = result.tokens.length / result.columns;
        expect(result.frameCount).toBe(4 * timeSteps);
        expect(result.frames.every(Number.isFinite)).toBe(true);
      },
    );
  });
});
