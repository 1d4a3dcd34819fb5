// The two generator kinds: ONNX plumbing around the seeded loops of sampling.ts.
import type { GeneratorSpec, TokenizerSpec } from '../contracts/manifest';
import { finiteFloats, float32Tensor, int64Tensor, type ort } from './session';
import { autoLength, minAutoTokens, sampleAutoregressive, sampleMasked, type Logits, type Rng, type SamplingOptions } from './sampling';
import type { TextCondition } from './text';

export const AUTOREGRESSIVE_IO = {
  inputs: ['token', 'step', 'cross_k', 'cross_v', 'memory_bias', 'cache_k', 'cache_v'],
  outputs: ['logits', 'new_k', 'new_v'],
} as const;
export const AUTOREGRESSIVE_TEXT_IO = { inputs: ['text_states', 'text_mask'], outputs: ['cross_k', 'cross_v', 'memory_bias'] } as const;
export const MASKED_IO = { inputs: ['tokens', 'text_states', 'text_mask'], outputs: ['logits'] } as const;
export const LENGTH_ESTIMATOR_IO = { inputs: ['sentence_embedding'], outputs: ['length_logits'] } as const;

/** Text inputs for a batch of 1 (cond) or 2 (cond, then uncond with an all-zero mask). */
export function textBatch(text: TextCondition, guided: boolean): { text_states: ort.Tensor; text_mask: ort.Tensor } {
  const { length: L, hidden: H } = text;
  if (!guided) {
    return { text_states: float32Tensor(text.tokenStates, [1, L, H]), text_mask: int64Tensor(text.mask, [1, L]) };
  }
  const states = new Float32Array(2 * L * H);
  states.set(text.tokenStates, 0);
  states.set(text.tokenStates, L * H);
  return {
    text_states: float32Tensor(states, [2, L, H]),
    text_mask: int64Tensor([...text.mask, ...new Array<number>(L).fill(0)], [2, L]),
  };
}

function splitRows(data: Float32Array, guided: boolean): Logits {
  if (!guided) return { cond: data, uncond: null };
  const half = data.length / 2;
  return { cond: data.subarray(0, half), uncond: data.subarray(half) };
}

export interface StepTrace {
  onProgress?: (done: number, total: number) => void;
}

/**
 * Writes a step's key or value [layers, B, heads, 1, head_dim] into slot `s` of the cache
 * [layers, B, heads, length, head_dim] (both flat, row-major), in place.
 */
export function writeSlot(cache: Float32Array, slot: Float32Array, s: number, length: number, headDim: number): void {
  const rows = slot.length / headDim;
  for (let r = 0; r < rows; r++) cache.set(slot.subarray(r * headDim, (r + 1) * headDim), (r * length + s) * headDim);
}

/** A generator's length estimator: length_logits [max_tokens] for a sentence (index i means i+1 tokens). */
export class LengthEstimator {
  constructor(private readonly session: ort.InferenceSession, private readonly generatorId: string) {}

  async logits(text: TextCondition): Promise<Float32Array> {
    const out = await this.session.run({ sentence_embedding: float32Tensor(text.sentenceEmbedding, [1, text.hidden]) });
    return finiteFloats(out.length_logits, `generator "${this.generatorId}" length_logits`);
  }
}

export class AutoregressiveGenerator {
  readonly kind = 'autoregressive';
  constructor(
    readonly spec: GeneratorSpec,
    readonly tokenizer: TokenizerSpec,
    private readonly session: ort.InferenceSession,
    private readonly textSession: ort.InferenceSession,
    private readonly lengthEstimator: LengthEstimator | null,
  ) {}

  /** Auto duration: the fewest codes before `end` may be drawn (contracts/README.md, "Auto duration"). */
  async minAutoTokens(text: TextCondition, quantile: number): Promise<number> {
    const logits = this.lengthEstimator && quantile > 0 ? await this.lengthEstimator.logits(text) : null;
    return minAutoTokens(logits, quantile, this.spec.max_tokens);
  }

  /**
   * The step function of one generation: runs the text graph once, then owns its key/value cache (the step
   * graph reads it and returns only step s's key/value, written here at slot s); call with s = 0, 1, 2, ...
   * in order.
   */
  async stepper(text: TextCondition, guided: boolean): Promise<(token: number, s: number) => Promise<Float32Array>> {
    const cache = this.spec.cache!;
    const B = guided ? 2 : 1;
    const cacheDims = [cache.layers, B, cache.heads, cache.length, cache.head_dim];
    const cacheSize = cacheDims.reduce((a, b) => a * b, 1);
    const cacheK = new Float32Array(cacheSize);
    const cacheV = new Float32Array(cacheSize);
    const cache_k = float32Tensor(cacheK, cacheDims);
    const cache_v = float32Tensor(cacheV, cacheDims);
    const { cross_k, cross_v, memory_bias } = await this.textSession.run(textBatch(text, guided));
    let expected = 0;
    return async (token, s) => {
      if (s !== expected) throw new Error(`Autoregressive steps must run in order: expected step ${expected}, got ${s}`);
      expected += 1;
      const out = await this.session.run({
        token: int64Tensor(new Array<number>(B).fill(token), [B, 1]),
        step: int64Tensor([s], [1]),
        cross_k,
        cross_v,
        memory_bias,
        cache_k,
        cache_v,
      });
      writeSlot(cacheK, finiteFloats(out.new_k, `generator "${this.spec.id}" new_k`), s, cache.length, cache.head_dim);
      writeSlot(cacheV, finiteFloats(out.new_v, `generator "${this.spec.id}" new_v`), s, cache.length, cache.head_dim);
      return finiteFloats(out.logits, `generator "${this.spec.id}" logits`);
    };
  }

  /**
   * Codes for a fixed `length` of tokens, or until `end` (banned before `minTokens` codes) when length is null;
   * the first codes are `prefix`, written rather than drawn.
   */
  async generate(text: TextCondition, length: number | null, opts: SamplingOptions, rng: Rng, trace: StepTrace = {},
    minTokens = 1, prefix: readonly number[] = []): Promise<Int32Array> {
    const guided = opts.guidance !== 1;
    const step = await this.stepper(text, guided);
    const special = this.spec.special_tokens;
    const total = length ?? this.spec.max_tokens;
    const codes = await sampleAutoregressive(
      { end: special.end, begin: special.begin, pad: special.pad, maxTokens: this.spec.max_tokens, fixedLength: length, minTokens, prefix },
      opts,
      rng,
      async (token, s) => {
        const logits = await step(token, s);
        trace.onProgress?.(s + 1, total);
        return splitRows(logits, guided);
      },
    );
    return Int32Array.from(codes);
  }
}

export interface MaskedRequest {
  /** Time steps N. */
  length: number;
  steps: number;
  /** Inpainting: flat [N*C] tokens to keep and a flat [N*C] editable mask (1 = regenerate). */
  kept?: Int32Array;
  editable?: Uint8Array;
}

export class MaskedGenerator {
  readonly kind = 'masked';
  constructor(
    readonly spec: GeneratorSpec,
    readonly tokenizer: TokenizerSpec,
    private readonly session: ort.InferenceSession,
    private readonly lengthEstimator: LengthEstimator | null,
  ) {}

  get canEstimateLength(): boolean {
    return this.lengthEstimator !== null;
  }

  /** length_logits [max_tokens] for a sentence: index i means i+1 tokens. */
  async lengthLogits(text: TextCondition): Promise<Float32Array> {
    if (!this.lengthEstimator) throw new Error(`Generator "${this.spec.id}" has no length estimator; choose a duration in seconds`);
    return this.lengthEstimator.logits(text);
  }

  /** Auto duration: the most likely token count for a sentence. */
  async estimateLength(text: TextCondition): Promise<number> {
    return autoLength(await this.lengthLogits(text), this.spec.max_tokens);
  }

  /** One model pass over flat [N*C] ids: logits [B*N*C*K], B = 2 (cond, uncond) when guided. */
  async predict(text: TextCondition, ids: Int32Array, guided: boolean): Promise<Float32Array> {
    const C = this.tokenizer.columns;
    const K = this.tokenizer.codebook_size;
    const N = ids.length / C;
    const B = guided ? 2 : 1;
    const batch = new Int32Array(B * ids.length);
    for (let b = 0; b < B; b++) batch.set(ids, b * ids.length);
    const out = await this.session.run({ tokens: int64Tensor(batch, [B, N, C]), ...textBatch(text, guided) });
    const logits = finiteFloats(out.logits, `generator "${this.spec.id}" logits`);
    if (logits.length !== B * N * C * K) throw new Error(`Masked logits hold ${logits.length} values, expected ${B}x${N}x${C}x${K}`);
    return logits;
  }

  async generate(text: TextCondition, request: MaskedRequest, opts: SamplingOptions, rng: Rng, trace: StepTrace = {}): Promise<Int32Array> {
    const N = request.length;
    if (!Number.isInteger(N) || N < 1 || N > this.spec.max_tokens) throw new Error(`Token count ${N} is outside 1..${this.spec.max_tokens}`);
    const guided = opts.guidance !== 1;
    let calls = 0;
    return sampleMasked(
      { length: N, columns: this.tokenizer.columns, codebookSize: this.tokenizer.codebook_size,
        maskId: this.spec.special_tokens.mask, steps: request.steps, kept: request.kept ?? null, editable: request.editable ?? null },
      opts,
      rng,
      async (ids) => {
        const logits = await this.predict(text, ids, guided);
        calls += 1;
        trace.onProgress?.(calls, request.steps);
        return splitRows(logits, guided);
      },
    );
  }
}

export type Generator = AutoregressiveGenerator | MaskedGenerator;
