// A chain request (ChainRequest) carried out on an engine: every segment checked before any model runs, the
// segments planned (each read as its prompt or style caption, its length set or estimated), the chain
// generated with its seams (compose.ts generateChain), decoded and, for a composition, composited, and the
// result's composition assembled. Engine.chain delegates here.
import { VALUES_PER_FRAME } from '../contracts/skeleton';
import { CHAIN, COMPOSITING, columnPartNames } from '../contracts/editing';
import { GenerateRequestError, TextInputError, type ChainRequest, type GenerateProgress, type GenerateResult } from './api';
import { chainCalls, compositeParts, generateChain, type PlannedSegment } from './compose';
import { tokenCountForSeconds, tokenTiming } from './duration';
import type { Engine } from './engine';
import { partsNamed } from './promptSplit';
import { checkSampling, resolveSampling } from './samplingSettings';

/** What a chain needs of the engine: its bundle, text encoder, models, plain generation and style rule. */
export type ChainEngine = Pick<Engine, 'manifest' | 'text' | 'generatorSpec' | 'generator' | 'tokenizer' | 'generate' | 'checkStyle' | 'condition'>;

const now = () => performance.now();

/** A chain of segments, each optionally composed with a body-part prompt, joined by in-betweened seams. */
export async function runChain(engine: ChainEngine, req: ChainRequest, onProgress: (p: GenerateProgress) => void): Promise<GenerateResult> {
  const start = now();
  const spec = engine.generatorSpec(req.generator);
  if (spec.kind !== 'masked') {
    const [only, ...rest] = req.segments;
    if (rest.length > 0 || only?.part) {
      throw new GenerateRequestError(`Chaining and composing need a masked generator; "${spec.id}" is autoregressive (continue its motion with a prefix instead)`);
    }
    // One segment without a part is a plain generation (seed s), as editing_bundle.py has it for any generator.
    if (only) {
      const { segments: _segments, ...settings } = req;
      const plain = await engine.generate({ ...settings, text: only.text, seconds: only.seconds }, onProgress);
      const steps = plain.tokens.length / plain.columns;
      const frames = plain.frameCount;
      return { ...plain, composition: { segments: [{ text: only.text, seconds: only.seconds, startStep: 0, endStep: steps, startFrame: 0, endFrame: frames, seed: plain.seed }], seams: [] } };
    }
  }
  if (!Number.isInteger(req.seed)) throw new GenerateRequestError(`Seed must be a whole number, got ${req.seed}`);
  const n = req.segments.length;
  if (n < 1) throw new GenerateRequestError('A chain needs at least one segment');
  if (n > CHAIN.max_segments) throw new GenerateRequestError(`A chain has at most ${CHAIN.max_segments} segments; this one has ${n}`);
  const opts = checkSampling(resolveSampling(spec.defaults, req));
  engine.checkStyle(req.style);
  const timing = tokenTiming(engine.manifest, spec);
  const tokenizerSpec = engine.manifest.tokenizers.find((t) => t.id === spec.tokenizer)!;
  const C = tokenizerSpec.columns;
  const names = columnPartNames(tokenizerSpec.joint_groups, C);
  const label = (i: number) => (n > 1 ? `Segment ${i + 1}: ` : '');
  const tokenize = (text: string, i: number, what: string) => {
    try {
      return engine.text.tokenize(text);
    } catch (err) {
      if (err instanceof TextInputError) throw new TextInputError(`${label(i)}${what}${err.message}`);
      throw err;
    }
  };
  // Every segment is checked before any model runs, so a bad one costs nothing.
  const checked = req.segments.map((segment, i) => {
    const base = tokenize(segment.text, i, '');
    const length = segment.seconds === 'auto' ? null : tokenCountForSeconds(segment.seconds, timing);
    if (length === null && !spec.length_estimator) {
      throw new GenerateRequestError(`${label(i)}generator "${spec.id}" has no length estimator; give the segment a duration in seconds`);
    }
    let part: { tokens: ReturnType<typeof tokenize>; columns: number[] } | undefined;
    if (segment.part) {
      // No parts given: the parts the part prompt names (contracts/editing.json compose.parts), as editing_bundle.py does.
      const parts = segment.part.parts.length ? segment.part.parts : partsNamed(segment.part.text);
      const columns = parts.map((name) => {
        const c = names.indexOf(name);
        if (c < 0) throw new GenerateRequestError(`${label(i)}this generator's columns are ${names.join(', ')}; it has no "${name}"`);
        return c;
      });
      part = { tokens: tokenize(segment.part.text, i, 'part prompt: '), columns: [...new Set(columns)].sort((a, b) => a - b) };
    }
    return { base, length, part };
  });
  const [generator, tokenizer] = await Promise.all([engine.generator(spec.id), engine.tokenizer(spec.tokenizer)]);
  if (generator.kind !== 'masked') throw new GenerateRequestError(`Generator "${spec.id}" is not masked`);

  onProgress({ stage: 'text', done: 0, total: n });
  const planned: PlannedSegment[] = [];
  for (const [i, c] of checked.entries()) {
    const base = (await engine.condition(req.segments[i].text, await engine.text.encodeTokens(c.base), req.style)).text;
    const length = c.length ?? await generator.estimateLength(base);
    const part = c.part && {
      text: (await engine.condition(req.segments[i].part!.text, await engine.text.encodeTokens(c.part.tokens), req.style)).text, columns: c.part.columns,
    };
    planned.push({ base, length, part });
    onProgress({ stage: 'text', done: i + 1, total: n });
  }
  const textDone = now();

  const total = chainCalls(planned, opts.steps);
  let calls = 0;
  const sampler = {
    generate: (...args: Parameters<typeof generator.generate>) => generator.generate(args[0], args[1], args[2], args[3], {
      onProgress: () => onProgress({ stage: 'generate', done: ++calls, total }),
    }),
  };
  const chain = await generateChain(planned, C, req.seed, opts, sampler);
  const generated = now();

  onProgress({ stage: 'decode', done: 0, total: 1 });
  const decoded = await tokenizer.decode(chain.tokens);
  // A composition's kept joints as its base map decodes them, its parts re-attached (compose.ts compositeParts).
  const composite = chain.baseTokens && (req.jointCompositing ?? COMPOSITING.default);
  const kept = composite ? await tokenizer.decode(chain.baseTokens!) : null;
  const edited = [...new Set(planned.flatMap((p) => p.part?.columns.map((c) => names[c]) ?? []))];
  const frames = kept ? compositeParts(kept, kept, decoded, edited) : decoded;
  const end = now();
  onProgress({ stage: 'decode', done: 1, total: 1 });
  const ds = tokenizerSpec.downsample;
  let at = 0;
  const segments = planned.map((p, i) => {
    const segment = req.segments[i];
    const span = {
      text: segment.text, seconds: segment.seconds, startStep: at, endStep: at + p.length,
      startFrame: at * ds, endFrame: (at + p.length) * ds, seed: chain.seeds.base[i],
      ...(segment.part && p.part && {
        part: { text: segment.part.text, parts: p.part.columns.map((c) => names[c]), columns: [...p.part.columns], seed: chain.seeds.part[i] },
      }),
    };
    at += p.length;
    return span;
  });
  const seams = chain.seams.map((w, j) => ({
    boundary: w.boundary, startStep: w.startStep, endStep: w.endStep, startFrame: w.startStep * ds, endFrame: w.endStep * ds,
    seed: chain.seeds.seams[j],
  }));
  return {
    frames, frameCount: frames.length / VALUES_PER_FRAME, fps: engine.manifest.motion.fps, tokens: chain.tokens, columns: C,
    generator: spec.id, seed: req.seed, composition: { segments, seams }, ...(kept && { decoded }),
    ...(req.style !== undefined && { style: { id: req.style } }),
    timings: { text_ms: textDone - start, generate_ms: generated - textDone, decode_ms: end - generated, total_ms: end - start },
  };
}
