// The engine: one model bundle, loaded from its manifest, turned into text -> COCO-18 motion.
import { TOKENIZER_FILE_NAMES, type GeneratorSpec, type Manifest } from '../contracts/manifest';
import { JOINT_NAMES, VALUES_PER_FRAME } from '../contracts/skeleton';
import {
  GenerateRequestError, type ChainRequest, type GenerateProgress, type GenerateRequest, type GenerateResult,
  type LoadProgress, type ReconstructRequest, type ReconstructResult, type Understood,
} from './api';
import { runChain } from './chainRequest';
import { inpaintWindow } from './compose';
import { tokenCountForSeconds, tokenTiming } from './duration';
import {
  AUTOREGRESSIVE_IO, AUTOREGRESSIVE_TEXT_IO, AutoregressiveGenerator, LENGTH_ESTIMATOR_IO, LengthEstimator, MASKED_IO, MaskedGenerator,
  type Generator, type StepTrace,
} from './generators';
import { fetchLoader, type FileCache, type Loader } from './loader';
import { BundleReader, loadManifest } from './manifestLoader';
import { NO_GENERATOR_MESSAGE } from './messages';
import { timed } from './phases';
import { firstMissingJoint, mpjpe, trimFrames, unitsToPixels } from './reconstruct';
import { mulberry32, type Rng } from './sampling';
import { checkSampling, resolveSampling, type ResolvedSampling } from './samplingSettings';
import { configureRuntime, createSession, type RuntimeOptions, type ort } from './session';
import { TextEncoderModel, type TextCondition } from './text';
import { loadUnderstanding, type Understanding } from './understanding';
import { MotionTokenizer, TOKENIZER_DECODER_IO, TOKENIZER_ENCODER_IO } from './tokenizer';

export interface EngineOptions {
  loader?: Loader;
  /** Where checked bundle files are kept for the next visit (the worker's Cache Storage); unset, nothing is kept. */
  cache?: FileCache | null;
  /** The generator the first request will use, loaded with the bundle; unset or not in it, the bundle's first. */
  generator?: string;
  runtime?: RuntimeOptions;
  onProgress?: (p: LoadProgress) => void;
}

const now = () => performance.now();

export class Engine {
  private readonly generators = new Map<string, Promise<Generator>>();
  private readonly tokenizers = new Map<string, Promise<MotionTokenizer>>();
  /** The bundle's "Understood as" rule; null when its manifest names no understanding file. */
  private understanding: Understanding | null = null;
  /** Set by load, which builds it beside the first generator. */
  text!: TextEncoderModel;

  private constructor(
    readonly manifest: Manifest,
    readonly manifestLocation: string,
    private readonly files: BundleReader,
    private readonly onProgress: (p: LoadProgress) => void,
  ) {}

  /**
   * Loads the manifest, then, side by side, what the first generation needs and nothing more: the text encoder and
   * its tokenizer files, the chosen generator with its graphs and its tokenizer's decoder, and the understanding
   * file. Other generators, tokenizer encoders and other decoders load on first use. Each file is checked against
   * the manifest as it is read (manifestLoader.ts).
   */
  static async load(manifestLocation: string, options: EngineOptions = {}): Promise<Engine> {
    const loader = options.loader ?? fetchLoader();
    const cache = options.cache ?? null;
    const onProgress = options.onProgress ?? (() => {});
    configureRuntime(options.runtime);
    onProgress({ stage: 'manifest', done: 0, total: 1 });
    const manifest = await loadManifest(manifestLocation, loader, cache);
    onProgress({ stage: 'manifest', done: 1, total: 1 });
    const files = new BundleReader(manifest, manifestLocation, loader, cache);
    const engine = new Engine(manifest, manifestLocation, files, onProgress);
    // Asked for smallest first (the largest, the text encoder, last), as reads from the cache are served in turn.
    const chosen = manifest.generators.find((g) => g.id === options.generator) ?? manifest.generators.at(0);
    // A bundle of tokenizers only (no generator yet) still reconstructs motions.
    const models = timed<unknown>('generator', () => (chosen ? engine.generator(chosen.id) : engine.tokenizer(manifest.tokenizers[0].id)));
    const understanding = timed('understanding', () => loadUnderstanding(manifest, manifestLocation, files.asLoader())).then((u) => { engine.understanding = u; });
    const textModel = timed('text encoder', async () => {
      const spec = manifest.text_encoder;
      const tokenizerFiles = engine.readTokenizerFiles();
      const bytes = engine.readFile(spec.onnx.file);
      engine.text = await TextEncoderModel.create(manifest, loader.folderOf(manifestLocation), bytes, tokenizerFiles,
        (read) => files.fromCache(read));
      files.keep(spec.onnx.file, await bytes);
    });
    await Promise.all([textModel, understanding, models]);
    return engine;
  }

  /** A bundle file's bytes, checked against the manifest, with load progress. */
  private async readFile(file: string): Promise<Uint8Array> {
    this.onProgress({ stage: 'file', file, done: 0, total: 1 });
    const bytes = await this.files.read(file);
    this.onProgress({ stage: 'file', file, done: 1, total: 1 });
    return bytes;
  }

  /** The text tokenizer's files (text_encoder.tokenizer_dir) by name, for transformers.js. */
  private async readTokenizerFiles(): Promise<Map<string, Uint8Array>> {
    const dir = this.manifest.text_encoder.tokenizer_dir.replace(/\/+$/, '');
    const names = [...TOKENIZER_FILE_NAMES];
    const bytes = await Promise.all(names.map((name) => this.readFile(dir === '' || dir === '.' ? name : `${dir}/${name}`)));
    return new Map(names.map((name, i) => [name, bytes[i]]));
  }

  private async session(file: { file: string } & Parameters<typeof createSession>[1], role: string,
    io: { inputs: readonly string[]; outputs: readonly string[] }): Promise<ort.InferenceSession> {
    const bytes = await this.readFile(file.file);
    const session = await createSession(bytes, file, role, io, this.files.fromCache(bytes));
    this.files.keep(file.file, bytes);
    return session;
  }

  tokenizer(id: string): Promise<MotionTokenizer> {
    let pending = this.tokenizers.get(id);
    if (!pending) {
      const spec = this.manifest.tokenizers.find((t) => t.id === id);
      if (!spec) throw new GenerateRequestError(`This bundle has no tokenizer "${id}"`);
      let encoder: Promise<ort.InferenceSession> | null = null;
      const loadEncoder = () => (encoder ??= this.session(spec.encoder, `tokenizer "${id}" encoder`, TOKENIZER_ENCODER_IO));
      pending = this.session(spec.decoder, `tokenizer "${id}" decoder`, TOKENIZER_DECODER_IO)
        .then((decoder) => new MotionTokenizer(spec, decoder, loadEncoder));
      this.tokenizers.set(id, pending);
      pending.catch(() => this.tokenizers.delete(id));
    }
    return pending;
  }

  generatorSpec(id?: string): GeneratorSpec {
    if (this.manifest.generators.length === 0) throw new GenerateRequestError(NO_GENERATOR_MESSAGE);
    const spec = id === undefined ? this.manifest.generators[0] : this.manifest.generators.find((g) => g.id === id);
    if (!spec) {
      throw new GenerateRequestError(`This bundle has no generator "${id}" (it has ${this.manifest.generators.map((g) => g.id).join(', ')})`);
    }
    return spec;
  }

  generator(id?: string): Promise<Generator> {
    const spec = this.generatorSpec(id);
    let pending = this.generators.get(spec.id);
    if (!pending) {
      const tokenizerSpec = this.manifest.tokenizers.find((t) => t.id === spec.tokenizer)!;
      const role = `generator "${spec.id}"`;
      pending = (async (): Promise<Generator> => {
        // Its graphs and its tokenizer's decoder side by side, each session made as soon as its bytes are in; the
        // small length estimator asked for first, so the runtime starts (on the first session) before the big reads end.
        const lengthEstimator = spec.length_estimator
          ? this.session(spec.length_estimator, `${role} length estimator`, LENGTH_ESTIMATOR_IO).then((s) => new LengthEstimator(s, spec.id))
          : Promise.resolve(null);
        const decoder = this.tokenizer(spec.tokenizer);
        if (spec.kind === 'autoregressive') {
          const [step, text, lengths] = await Promise.all([
            this.session(spec.onnx, role, AUTOREGRESSIVE_IO),
            this.session(spec.text_onnx!, `${role} text graph`, AUTOREGRESSIVE_TEXT_IO),
            lengthEstimator,
            decoder,
          ]);
          return new AutoregressiveGenerator(spec, tokenizerSpec, step, text, lengths);
        }
        const [session, lengths] = await Promise.all([this.session(spec.onnx, role, MASKED_IO), lengthEstimator, decoder]);
        return new MaskedGenerator(spec, tokenizerSpec, session, lengths);
      })();
      this.generators.set(spec.id, pending);
      pending.catch(() => this.generators.delete(spec.id));
    }
    return pending;
  }

  /** Encodes a motion with one tokenizer, decodes the codes, and measures the error against the input. */
  async reconstruct(req: ReconstructRequest): Promise<ReconstructResult> {
    const start = now();
    const fps = this.manifest.motion.fps;
    if (!(Math.abs(req.fps - fps) < 1e-6)) {
      throw new GenerateRequestError(`The motion is at ${req.fps} fps; this bundle's tokenizers work at ${fps} fps. Resample it first.`);
    }
    const missing = firstMissingJoint(req.frames);
    if (missing) {
      throw new GenerateRequestError(`Frame ${missing[0] + 1}, joint ${JOINT_NAMES[missing[1]]} has no position; the tokenizer needs every joint in every frame`);
    }
    const tokenizer = await this.tokenizer(req.tokenizer);
    const { downsample, columns } = tokenizer.spec;
    const original = trimFrames(req.frames, downsample);
    const tokens = await tokenizer.encode(original);
    const encoded = now();
    const motion = await tokenizer.decode(tokens);
    const end = now();
    const error = mpjpe(original, motion);
    const frameCount = original.length / VALUES_PER_FRAME;
    return {
      original, motion, frameCount, droppedFrames: req.frames.length / VALUES_PER_FRAME - frameCount, fps, tokens, columns,
      tokenizer: req.tokenizer, mpjpe: error, mpjpePx: unitsToPixels(error),
      timings: { encode_ms: encoded - start, decode_ms: end - encoded, total_ms: end - start },
    };
  }

  /** Prefix codes as the sampler takes them, or a GenerateRequestError naming the limit they break. */
  private checkPrefix(prefix: Int32Array, length: number | null, spec: GeneratorSpec, codebookSize: number): number[] {
    const k = prefix.length;
    if (k < 1) throw new GenerateRequestError('A prefix needs at least one code');
    if (k >= spec.max_tokens) {
      throw new GenerateRequestError(`A prefix of ${k} codes is too long: this generator writes at most ${spec.max_tokens} tokens, so keep at most ${spec.max_tokens - 1}`);
    }
    if (length !== null && length <= k) {
      throw new GenerateRequestError(`The motion must be longer than its prefix: ${length} tokens asked for, ${k} kept`);
    }
    const bad = prefix.findIndex((c) => !(c >= 0 && c < codebookSize));
    if (bad >= 0) throw new GenerateRequestError(`Prefix code ${bad} is ${prefix[bad]}, outside the codebook 0..${codebookSize - 1}`);
    return Array.from(prefix);
  }

  /**
   * Inpainting a map past max_tokens (a chain's, say): the generator runs on one max_tokens window holding every
   * editable step (compose.ts inpaintWindow), the rest of the map is kept as it is and decoded whole.
   */
  private async inpaintLongMap(generator: MaskedGenerator, text: TextCondition, inpaint: { tokens: Int32Array; editable: Uint8Array },
    opts: ResolvedSampling, rng: Rng, trace: StepTrace): Promise<Int32Array> {
    const C = generator.tokenizer.columns;
    const max = generator.spec.max_tokens;
    if (inpaint.editable.length !== inpaint.tokens.length) {
      throw new GenerateRequestError(`The editable mask holds ${inpaint.editable.length} entries for ${inpaint.tokens.length} tokens`);
    }
    const codes = Int32Array.from(inpaint.tokens);
    if (!inpaint.editable.some((e) => e === 1)) return codes;
    const window = inpaintWindow(inpaint.editable, C, max);
    if (!window) {
      throw new GenerateRequestError(`The edit spans more than ${max} steps; this generator regenerates at most ${max} steps at a time: select fewer`);
    }
    const [from, to] = [window.start * C, window.end * C];
    const made = await generator.generate(text, {
      length: window.end - window.start, steps: opts.steps, kept: codes.slice(from, to), editable: inpaint.editable.slice(from, to),
    }, opts, rng, trace);
    codes.set(made, from);
    return codes;
  }

  /** A style-menu style must be one of the bundle's (checked before any model runs). */
  checkStyle(style: string | undefined): void {
    if (style === undefined) return;
    if (!this.understanding) throw new GenerateRequestError('This bundle has no understanding file, so it offers no style menu');
    if (!this.understanding.styles.some((st) => st.id === style)) {
      throw new GenerateRequestError(`Unknown style "${style}"; this bundle knows: ${this.understanding.styles.map((st) => st.id).join(', ')}`);
    }
  }

  /**
   * What the generator reads for a prompt (`prompt`: its encoding; `understood`: its reading, when already made):
   * the prompt itself, or with a style-menu style its style caption (engine/understanding.ts; Python: Bundle.condition).
   */
  async condition(text: string, prompt: TextCondition, style: string | undefined, understood?: Understood) {
    if (style === undefined) return { conditioning: text, text: prompt };
    const conditioning = this.styleCaption(text, prompt, style, understood);
    return { conditioning, text: await this.text.encodeTokens(this.text.tokenize(conditioning)) };
  }

  private styleCaption(text: string, prompt: TextCondition, style: string, understood?: Understood): string {
    return this.understanding!.conditioning(text, understood ?? this.understanding!.understand(text, prompt.sentenceEmbedding), style);
  }

  /**
   * What the generator reads for `text` with the style menu at `style`, as generate and chain read it (condition):
   * the chain panel shows it on each segment. Null without an understanding file; an unknown style is refused.
   */
  async reads(text: string, style: string): Promise<string | null> {
    if (!this.understanding) return null;
    this.checkStyle(style);
    return this.styleCaption(text, await this.text.encodeTokens(this.text.tokenize(text)), style);
  }

  /** A chain of segments, each optionally composed with a body-part prompt, joined by in-betweened seams (chainRequest.ts). */
  chain(req: ChainRequest, onProgress: (p: GenerateProgress) => void = () => {}): Promise<GenerateResult> {
    return runChain(this, req, onProgress);
  }

  /** How `text` is understood (nearest known content and style, in or out of domain); null without an understanding file. */
  async understand(text: string): Promise<Understood | null> {
    if (!this.understanding) return null;
    const condition = await this.text.encodeTokens(this.text.tokenize(text));
    return this.understanding.understand(text, condition.sentenceEmbedding);
  }

  async generate(req: GenerateRequest, onProgress: (p: GenerateProgress) => void = () => {}): Promise<GenerateResult> {
    const start = now();
    const spec = this.generatorSpec(req.generator);
    if (!Number.isInteger(req.seed)) throw new GenerateRequestError(`Seed must be a whole number, got ${req.seed}`);
    const opts = checkSampling(resolveSampling(spec.defaults, req));
    const { tokenCount } = req;
    if (tokenCount !== undefined && !(Number.isInteger(tokenCount) && tokenCount >= 1 && tokenCount <= spec.max_tokens)) {
      throw new GenerateRequestError(`Token count must be a whole number in 1..${spec.max_tokens}, got ${tokenCount}`);
    }
    const timing = tokenTiming(this.manifest, spec);
    const tokenized = this.text.tokenize(req.text);
    this.checkStyle(req.style);
    const [generator, tokenizer] = await Promise.all([this.generator(spec.id), this.tokenizer(spec.tokenizer)]);

    onProgress({ stage: 'text', done: 0, total: 1 });
    const prompt = await this.text.encodeTokens(tokenized);
    const understood = this.understanding?.understand(req.text, prompt.sentenceEmbedding);
    const { conditioning, text } = await this.condition(req.text, prompt, req.style, understood);
    const textDone = now();
    onProgress({ stage: 'text', done: 1, total: 1 });

    const rng = mulberry32(req.seed);
    const trace = { onProgress: (done: number, total: number) => onProgress({ stage: 'generate', done, total }) };
    let codes: Int32Array;
    if (generator.kind === 'autoregressive') {
      if (req.inpaint) throw new GenerateRequestError('Inpainting needs a masked generator');
      const length = tokenCount ?? (req.seconds === 'auto' ? null : tokenCountForSeconds(req.seconds, timing));
      const prefix = req.prefix ? this.checkPrefix(req.prefix, length, spec, generator.tokenizer.codebook_size) : [];
      const minTokens = length === null ? await generator.minAutoTokens(text, opts.minLengthQuantile) : 1;
      codes = await generator.generate(text, length, opts, rng, trace, minTokens, prefix);
    } else {
      if (req.prefix) throw new GenerateRequestError('Prefix continuation needs an autoregressive generator; a masked one continues by inpainting');
      const C = generator.tokenizer.columns;
      let length: number;
      if (req.inpaint && req.inpaint.tokens.length / C > spec.max_tokens) {
        codes = await this.inpaintLongMap(generator, text, req.inpaint, opts, rng, trace);
      } else {
        if (req.inpaint) length = req.inpaint.tokens.length / C;
        else if (tokenCount !== undefined) length = tokenCount;
        else if (req.seconds === 'auto') length = await generator.estimateLength(text);
        else length = tokenCountForSeconds(req.seconds, timing);
        codes = await generator.generate(text, { length, steps: opts.steps, kept: req.inpaint?.tokens, editable: req.inpaint?.editable }, opts, rng, trace);
      }
    }
    const generated = now();

    onProgress({ stage: 'decode', done: 0, total: 1 });
    const frames = await tokenizer.decode(codes);
    const end = now();
    onProgress({ stage: 'decode', done: 1, total: 1 });
    return {
      frames,
      frameCount: frames.length / VALUES_PER_FRAME,
      fps: this.manifest.motion.fps,
      tokens: codes,
      columns: tokenizer.spec.columns,
      generator: spec.id,
      seed: req.seed,
      timings: { text_ms: textDone - start, generate_ms: generated - textDone, decode_ms: end - generated, total_ms: end - start },
      ...(understood && { understood }),
      ...(req.style !== undefined && { style: { id: req.style, conditioning } }),
    };
  }
}
