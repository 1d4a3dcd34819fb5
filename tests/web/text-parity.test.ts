// Browser text encoder parity: transformers.js tokenizer + int8 ONNX in onnxruntime-web (WASM, in Node)
// against Python's token ids and fp32 sentence embeddings (tests/fixtures/text, written by
// `uv run python -m motionscribe.text.goldens`).
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { describe, expect, it, beforeAll } from 'vitest';
import * as ort from 'onnxruntime-web';
import { AutoTokenizer, env } from '@huggingface/transformers';

const root = fileURLToPath(new URL('../../', import.meta.url));
const modelDir = `${root}public/models/minilm/`;
const goldenDir = `${root}tests/fixtures/text/`;
const MIN_COSINE = 0.995;
const BATCH = 64;

interface Golden {
  count: number;
  hidden_size: number;
  embeddings_file: string;
  embeddings_dtype: 'float32' | 'float16';
  captions: { text: string; ids: number[] }[];
}

function readGoldens(): { meta: Golden; embeddings: Float32Array } {
  const meta = JSON.parse(readFileSync(`${goldenDir}golden.json`, 'utf8')) as Golden;
  const bytes = readFileSync(`${goldenDir}${meta.embeddings_file}`);
  const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  let embeddings: Float32Array;
  if (meta.embeddings_dtype === 'float32') {
    embeddings = new Float32Array(buffer);
  } else {
    const halves = new Uint16Array(buffer);
    embeddings = Float32Array.from(halves, halfToFloat);
  }
  expect(embeddings.length).toBe(meta.count * meta.hidden_size);
  return { meta, embeddings };
}

function halfToFloat(h: number): number {
  const sign = h & 0x8000 ? -1 : 1;
  const exponent = (h >> 10) & 0x1f;
  const fraction = h & 0x3ff;
  if (exponent === 0) return sign * 2 ** -14 * (fraction / 1024);
  if (exponent === 31) return fraction ? NaN : sign * Infinity;
  return sign * 2 ** (exponent - 15) * (1 + fraction / 1024);
}

function cosine(a: Float32Array, b: Float32Array): number {
  let dot = 0, na = 0, nb = 0;
  for (let i = 0; i < a.length; i++) { dot += a[i] * b[i]; na += a[i] * a[i]; nb += b[i] * b[i]; }
  return dot / Math.sqrt(na * nb);
}

describe('text encoder parity (transformers.js + onnxruntime-web vs Python fp32)', () => {
  const { meta, embeddings } = readGoldens();
  let tokenizer: Awaited<ReturnType<typeof AutoTokenizer.from_pretrained>>;

  beforeAll(async () => {
    env.allowRemoteModels = false;
    env.allowLocalModels = true;
    env.localModelPath = `${root}public/models/`;
    tokenizer = await AutoTokenizer.from_pretrained('minilm');
  });

  it('tokenizes every caption to the ids Python uses', () => {
    const mismatches: string[] = [];
    for (const caption of meta.captions) {
      const ids = Array.from(tokenizer(caption.text).input_ids.data as BigInt64Array, Number);
      if (JSON.stringify(ids) !== JSON.stringify(caption.ids)) mismatches.push(caption.text);
    }
    expect(mismatches).toEqual([]);
  });

  it(`int8 ONNX sentence embedding has cosine >= ${MIN_COSINE} with Python fp32 on every caption`, async () => {
    ort.env.wasm.numThreads = 1; // the test machine is shared
    const session = await ort.InferenceSession.create(readFileSync(`${modelDir}text_encoder.int8.onnx`));
    expect(session.inputNames).toEqual(['input_ids', 'attention_mask']);
    expect(session.outputNames).toEqual(['token_states', 'sentence_embedding']);
    const H = meta.hidden_size;
    // Captions sorted by token count and run in padded batches: little padding, few session calls.
    const order = meta.captions.map((_, i) => i).sort((a, b) => meta.captions[a].ids.length - meta.captions[b].ids.length);
    const cosines = new Array<number>(meta.count).fill(NaN);
    for (let start = 0; start < meta.count; start += BATCH) {
      const rows = order.slice(start, start + BATCH);
      const texts = rows.map((i) => meta.captions[i].text);
      // A padded batch: the attention mask keeps each row equal to encoding the caption alone.
      const enc = tokenizer(texts, { padding: true, truncation: true });
      const [B, L] = enc.input_ids.dims as number[];
      const feeds = {
        input_ids: new ort.Tensor('int64', enc.input_ids.data as BigInt64Array, [B, L]),
        attention_mask: new ort.Tensor('int64', enc.attention_mask.data as BigInt64Array, [B, L]),
      };
      const out = await session.run(feeds);
      expect(out.token_states.dims).toEqual([B, L, H]);
      const sentence = out.sentence_embedding.data as Float32Array;
      rows.forEach((row, b) => {
        cosines[row] = cosine(sentence.subarray(b * H, (b + 1) * H), embeddings.subarray(row * H, (row + 1) * H));
      });
    }
    const min = Math.min(...cosines);
    const mean = cosines.reduce((s, c) => s + c, 0) / cosines.length;
    const worst = meta.captions[cosines.indexOf(min)].text;
    console.log(`text parity: ${cosines.length} captions, min cosine ${min.toFixed(5)} ("${worst}"), mean ${mean.toFixed(5)}`);
    const failing = meta.captions.filter((_, i) => !(cosines[i] >= MIN_COSINE)).map((c) => c.text);
    expect(failing).toEqual([]);
  }, 300_000);
});
