// The engine: one model bundle, loaded from its manifest, turned into text -> COCO-18 motion.
import type { GeneratorSpec, Manifest } from '../contracts/manifest';
import { JOINT_NAMES, VALUES_PER_FRAME } from '../contracts/skeleton';
import {
  GenerateRequestError, type GenerateProgress, type GenerateRequest, type GenerateResult, type LoadProgress,
  type ReconstructRequest, type ReconstructResult,
} from './api';
import { tokenCountForSeconds, tokenTiming } from './duration';
import { AUTOREGRESSIVE_IO, AUTOREGRESSIVE_TEXT_IO, AutoregressiveGenerator, LENGTH_ESTIMATOR_IO, LengthEstimator, MASKED_IO, MaskedGenerator, type Generator } from './generators';
import { fetchLoader, type Loader } from './loader';
import { loadManifest } from './manifestLoader';
import { NO_GENERATOR_MESSAGE } from './messages';
import { firstMissingJoint, mpjpe, trimFrames, unitsToPixels } from './reconstruct';
import { mulberry32 } from './sampling';
import { checkSampling, resolveSampling } from './samplingSettings';
import { configureRuntime, createSession, type RuntimeOptions, type ort } from './session';
import { TextEncoderModel } from './text';
import { MotionTokenizer, TOKENIZER_DECODER_IO, TOKENIZER_ENCODER_IO } from './tokenizer';

export interface EngineOptions {
  loader?: Loader;
  runtime?: RuntimeOptions;
  onProgress?: (p: LoadProgress) => void;
}

const now = () => performance.now();

export class Engine {
  private readonly generators = new Map<string, Promise<Generator>>();
  private readonly tokenizers = new Map<string, Promise<MotionTokenizer>>();

  private constructor(
    readonly manifest: Manifest,
    readonly manifestLocation: string,
    private readonly loader: Loader,
    readonly text: TextEncoderModel,
    private readonly onProgress: (p: LoadProgress) => void,
  ) {}

  /** Loads and checks the manifest, the text encoder and the first generator (others load on first use). */
  static async load(manifestLocation: string, options: EngineOptions = {}): Promise<Engine> {
    const loader = options.loader ?? fetchLoader();
    const onProgress = options.onProgress ?? (() => {});
    configureRuntime(options.runtime);
    onProgress({ stage: 'manifest', done: 0, total: 1 });
    const manifest = await loadManifest(manifestLocation, loader);
    onProgress({ stage: 'manifest', done: 1, total: 1 });
    const folder = loader.folderOf(manifestLocation);
    const textBytes = await loader.read(loader.resolve(manifestLocation, manifest.text_encoder.onnx.file));
    const text = await TextEncoderModel.create(manifest, folder, textBytes);
    const engine = new Engine(manifest, manifestLocation, loader, text, onProgress);
    // A bundle of tokenizers only (no generator yet) still reconstructs motions.
    if (manifest.generators.length > 0) await engine.generator(manifest.generators[0].id);
    else await engine.tokenizer(manifest.tokenizers[0].id);
    return engine;
  }

  private async session(file: { file: string } & Parameters<typeof createSession>[1], role: string,
    io: { inputs: readonly string[]; outputs: readonly string[] }): Promise<ort.InferenceSession> {
    this.onProgress({ stage: 'file', file: file.file, done: 0, total: 1 });
    const bytes = await this.loader.read(this.loader.resolve(this.manifestLocation, file.file));
    const session = await createSession(bytes, file, role, io);
    this.onProgress({ stage: 'file', file: file.file, done: 1, total: 1 });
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
        await this.tokenizer(spec.tokenizer);
        const lengthEstimator = spec.length_estimator
          ? this.session(spec.length_estimator, `${role} length estimator`, LENGTH_ESTIMATOR_IO).then((s) => new LengthEstimator(s, spec.id))
          : Promise.resolve(null);
        if (spec.kind === 'autoregressive') {
          const [step, text, lengths] = await Promise.all([
            this.session(spec.onnx, role, AUTOREGRESSIVE_IO),
            this.session(spec.text_onnx!, `${role} text graph`, AUTOREGRESSIVE_TEXT_IO),
            lengthEstimator,
          ]);
          return new AutoregressiveGenerator(spec, tokenizerSpec, step, text, lengths);
        }
        const [session, lengths] = await Promise.all([this.session(spec.onnx, role, MASKED_IO), lengthEstimator]);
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
    const [generator, tokenizer] = await Promise.all([this.generator(spec.id), this.tokenizer(spec.tokenizer)]);

    onProgress({ stage: 'text', done: 0, total: 1 });
    const text = await this.text.encodeTokens(tokenized);
    const textDone = now();
    onProgress({ stage: 'text', done: 1, total: 1 });

    const rng = mulberry32(req.seed);
    const trace = { onProgress: (done: number, total: number) => onProgress({ stage: 'generate', done, total }) };
    let codes: Int32Array;
    if (generator.kind === 'autoregressive') {
      if (req.inpaint) throw new GenerateRequestError('Inpainting needs a masked generator');
      const length = tokenCount ?? (req.seconds === 'auto' ? null : tokenCountForSeconds(req.seconds, timing));
      const minTokens = length === null ? await generator.minAutoTokens(text, opts.minLengthQuantile) : 1;
      codes = await generator.generate(text, length, opts, rng, trace, minTokens);
    } else {
      const C = generator.tokenizer.columns;
      let length: number;
      if (req.inpaint) length = req.inpaint.tokens.length / C;
      else if (tokenCount !== undefined) length = tokenCount;
      else if (req.seconds === 'auto') length = await generator.estimateLength(text);
      else length = tokenCountForSeconds(req.seconds, timing);
      codes = await generator.generate(text, { length, steps: opts.steps, kept: req.inpaint?.tokens, editable: req.inpaint?.editable }, opts, rng, trace);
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
    };
  }
}
