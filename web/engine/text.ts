// Text conditioning: transformers.js tokenizer from the bundle (its own origin or the file system, never a remote hub), then the
// text encoder ONNX.
import { AutoTokenizer, env, type PreTrainedTokenizer } from '@huggingface/transformers';
import type { Manifest } from '../contracts/manifest';
import { TextInputError } from './api';
import { timed } from './phases';
import { createSession, finiteFloats, int64Tensor, type ort } from './session';
import { tokenizerFolder } from './tokenizerFolder';

/**
 * transformers.js 4.3 skips its local-file check when the local path is a full http(s) URL (and remote
 * loading is off), so on the web it wants a root-relative path; in Node, a file path.
 */
export function localModelPath(bundleFolder: string): string {
  if (!/^https?:/.test(bundleFolder)) return bundleFolder;
  return new URL(bundleFolder).pathname;
}

/**
 * transformers.js's fetch, with root-relative paths resolved on the bundle's origin: the page's own for the
 * app, the widget's site when the widget's worker (a blob: URL, no base to resolve against) runs elsewhere.
 */
export function fetchOnOrigin(origin: string): typeof fetch {
  return (input, init) => fetch(typeof input === 'string' && input.startsWith('/') ? new URL(input, origin) : input, init);
}

/**
 * A fetch that answers requests for the URLs in `files` with their bytes (already read and checked by the engine,
 * so transformers.js does not fetch them a second time) and sends any other request to `fallback`.
 */
export function servingFiles(files: ReadonlyMap<string, Uint8Array>, origin: string, fallback: typeof fetch): typeof fetch {
  return (input, init) => {
    const url = typeof input === 'string' ? new URL(input, origin).href : input instanceof URL ? input.href : null;
    const bytes = url === null ? undefined : files.get(url);
    if (bytes === undefined) return fallback(input, init);
    return Promise.resolve(new Response(bytes as Uint8Array<ArrayBuffer>, { headers: { 'content-type': 'application/json', 'content-length': String(bytes.length) } }));
  };
}

/**
 * Loads `tokenizerDir` (relative to the bundle folder) with transformers.js, never reaching a remote host.
 * `files`: the folder's files by name, already read; on the web transformers.js gets them from here.
 */
export async function loadTextTokenizer(bundleFolder: string, tokenizerDir: string, files?: ReadonlyMap<string, Uint8Array>): Promise<PreTrainedTokenizer> {
  env.allowRemoteModels = false;
  env.allowLocalModels = true;
  env.localModelPath = localModelPath(bundleFolder);
  if (/^https?:/.test(bundleFolder)) {
    const origin = new URL(bundleFolder).origin;
    const folder = new URL(`${tokenizerDir.replace(/\/+$/, '')}/`, bundleFolder);
    const byUrl = new Map([...(files ?? [])].map(([name, bytes]) => [new URL(name, folder).href, bytes]));
    env.fetch = servingFiles(byUrl, origin, fetchOnOrigin(origin));
  }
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
  /** [L] ids, special tokens included, unpadded (L <= maxTokens). */
  inputIds: number[];
  /** [L] ones; padding is never needed for one caption (the graphs take any L, and masks padded slots). */
  attentionMask: number[];
}

/**
 * Tokenizes one caption as the Python side does (export/motionscribe/goldens.py): unpadded, special
 * tokens included. A text over `maxTokens` is refused rather than silently cut.
 */
export function tokenizeText(tokenizer: PreTrainedTokenizer, text: string, maxTokens: number): TokenizedText {
  const trimmed = text.trim();
  if (trimmed === '') throw new TextInputError('Type a description of the motion first.');
  const encoded = tokenizer(trimmed, { add_special_tokens: true, padding: false, truncation: false });
  const inputIds = Array.from(encoded.input_ids.data as BigInt64Array, Number);
  if (inputIds.length > maxTokens) {
    throw new TextInputError(
      `The text is ${inputIds.length} tokens long; this model reads at most ${maxTokens} (about ${Math.round(maxTokens * 0.75)} words). Shorten it.`,
    );
  }
  return { inputIds, attentionMask: inputIds.map(() => 1) };
}

/** Pads tokenized text to `length` (pad id 0, mask 0): equivalent input for the graphs, used to check masking. */
export function padTokens(tokens: TokenizedText, length: number, padId = 0): TokenizedText {
  const extra = length - tokens.inputIds.length;
  if (extra < 0) throw new Error(`Cannot pad ${tokens.inputIds.length} tokens to ${length}`);
  return {
    inputIds: [...tokens.inputIds, ...new Array<number>(extra).fill(padId)],
    attentionMask: [...tokens.attentionMask, ...new Array<number>(extra).fill(0)],
  };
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

  /**
   * `tokenizerFiles`: the tokenizer folder's files by name, as they are read (loadTextTokenizer). `onnxBytes`: the
   * graph's, as they are read. Each half starts when its own files are in: the tokenizer is built while the graph,
   * twenty times larger, is still downloading. `checked(bytes)`: the graph's bytes came from the cache under the
   * manifest's sha256, so they are not hashed again (createSession).
   */
  static async create(manifest: Manifest, bundleFolder: string, onnxBytes: Promise<Uint8Array>,
    tokenizerFiles: Promise<ReadonlyMap<string, Uint8Array> | undefined> = Promise.resolve(undefined),
    checked: (bytes: Uint8Array) => boolean = () => false): Promise<TextEncoderModel> {
    const spec = manifest.text_encoder;
    const folder = tokenizerFolder(bundleFolder, spec.tokenizer_dir);
    const [tokenizer, session] = await Promise.all([
      tokenizerFiles.then((files) => timed('text tokenizer', () => loadTextTokenizer(folder.root, folder.name, files))),
      onnxBytes.then((bytes) => createSession(bytes, spec.onnx, 'text encoder', TEXT_ENCODER_IO, checked(bytes))),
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
