// Text conditioning: transformers.js tokenizer from the bundle (our origin / file system only), padded to
// the encoder's fixed length, then the text encoder ONNX.
import { AutoTokenizer, env, type PreTrainedTokenizer } from '@huggingface/transformers';
import type { Manifest } from '../contracts/manifest';
import { createSession, finiteFloats, int64Tensor, type ort } from './session';

export class TextInputError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'TextInputError';
  }
}

/** Loads `tokenizerDir` (relative to the bundle folder) with transformers.js, never reaching a remote host. */
export async function loadTextTokenizer(bundleFolder: string, tokenizerDir: string): Promise<PreTrainedTokenizer> {
  env.allowRemoteModels = false;
  env.allowLocalModels = true;
  env.localModelPath = bundleFolder;
  env.useBrowserCache = false;
  env.useFSCache = false;
  env.useWasmCache = false;
  try {
    return await AutoTokenizer.from_pretrained(tokenizerDir.replace(/\/+$/, ''));
  } catch (err) {
    throw new Error(`Could not load the text tokenizer from ${bundleFolder}${tokenizerDir}: ${(err as Error).message}`);
  }
}

export interface TokenizedText {
  /** [maxTokens] ids, padded. */
  inputIds: number[];
  /** [maxTokens] 1 for real tokens, 0 for padding. */
  attentionMask: number[];
  /** Tokens before padding (special tokens included). */
  length: number;
}

/** Tokenizes one text to exactly `maxTokens` ids; texts that would need truncating are refused. */
export function tokenizeText(tokenizer: PreTrainedTokenizer, text: string, maxTokens: number): TokenizedText {
  const trimmed = text.trim();
  if (trimmed === '') throw new TextInputError('Type a description of the motion first.');
  const unpadded = tokenizer(trimmed, { add_special_tokens: true });
  const length = (unpadded.input_ids as { dims: number[] }).dims.at(-1) ?? 0;
  if (length > maxTokens) {
    throw new TextInputError(
      `The text is ${length} tokens long; this model reads at most ${maxTokens} (about ${Math.round(maxTokens * 0.75)} words). Shorten it.`,
    );
  }
  const padded = tokenizer(trimmed, { padding: 'max_length', truncation: true, max_length: maxTokens });
  const inputIds = Array.from(padded.input_ids.data as BigInt64Array, Number);
  const attentionMask = Array.from(padded.attention_mask.data as BigInt64Array, Number);
  if (inputIds.length !== maxTokens) throw new Error(`Tokenizer padded to ${inputIds.length} ids, expected ${maxTokens}`);
  return { inputIds, attentionMask, length };
}

export interface TextCondition {
  /** [1, L, H] */
  tokenStates: Float32Array;
  /** [L] */
  mask: number[];
  /** [H] */
  sentenceEmbedding: Float32Array;
  length: number;
  hidden: number;
}

export const TEXT_ENCODER_IO = { inputs: ['input_ids', 'attention_mask'], outputs: ['token_states', 'sentence_embedding'] } as const;

export class TextEncoderModel {
  private constructor(
    private readonly tokenizer: PreTrainedTokenizer,
    private readonly session: ort.InferenceSession,
    readonly maxTokens: number,
    readonly hidden: number,
  ) {}

  static async create(manifest: Manifest, bundleFolder: string, onnxBytes: Uint8Array): Promise<TextEncoderModel> {
    const spec = manifest.text_encoder;
    const [tokenizer, session] = await Promise.all([
      loadTextTokenizer(bundleFolder, spec.tokenizer_dir),
      createSession(onnxBytes, spec.onnx, 'text encoder', TEXT_ENCODER_IO),
    ]);
    return new TextEncoderModel(tokenizer, session, spec.max_tokens, spec.hidden_size);
  }

  tokenize(text: string): TokenizedText {
    return tokenizeText(this.tokenizer, text, this.maxTokens);
  }

  async encodeTokens(tokens: TokenizedText): Promise<TextCondition> {
    const L = tokens.inputIds.length;
    const out = await this.session.run({
      input_ids: int64Tensor(tokens.inputIds, [1, L]),
      attention_mask: int64Tensor(tokens.attentionMask, [1, L]),
    });
    const tokenStates = finiteFloats(out.token_states, 'text encoder token_states');
    const sentenceEmbedding = finiteFloats(out.sentence_embedding, 'text encoder sentence_embedding');
    if (tokenStates.length !== L * this.hidden) {
      throw new Error(`text encoder token_states has ${tokenStates.length} values, expected ${L}x${this.hidden}`);
    }
    return { tokenStates, mask: tokens.attentionMask, sentenceEmbedding, length: L, hidden: this.hidden };
  }

  async encode(text: string): Promise<TextCondition> {
    return this.encodeTokens(this.tokenize(text));
  }
}
