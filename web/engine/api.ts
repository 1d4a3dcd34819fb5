// What callers of the engine send and get back (directly or through the worker), and the errors their
// requests can cause. No runtime imports beyond this file, so the page can use it without loading the engine.

export interface LoadProgress { stage: 'manifest' | 'file'; file?: string; done: number; total: number }
export interface GenerateProgress { stage: 'text' | 'generate' | 'decode'; done: number; total: number }

/** Sampling settings a request may set; each one left out comes from the generator's manifest defaults. */
export interface SamplingSettings {
  temperature?: number;
  topK?: number;
  topP?: number;
  guidance?: number;
  /** Masked generators: decoding iterations. */
  steps?: number;
}

export interface GenerateRequest extends SamplingSettings {
  text: string;
  /** Generator id; the manifest's first generator when omitted. */
  generator?: string;
  seconds: number | 'auto';
  /** Exact number of motion tokens (time steps); overrides `seconds`. */
  tokenCount?: number;
  seed: number;
  /** Masked generators: regenerate only `editable` positions of `tokens` (flat [N*columns] codes). */
  inpaint?: { tokens: Int32Array; editable: Uint8Array };
  /** Autoregressive generators: codes written at steps 0..k-1 instead of drawn (continue, regenerate from step k). */
  prefix?: Int32Array;
  /** A style id of the style menu: the generator reads the understood content's style caption (engine/understanding.ts). */
  style?: string;
}

/** One segment of a chain: its prompt and duration, and optionally a body-part prompt over some columns. */
export interface ChainSegment {
  text: string;
  seconds: number | 'auto';
  /** Composition: `parts` (contracts/editing.json body_parts names) regenerated under `text`, the rest kept. */
  part?: { text: string; parts: string[] };
}

/** Chained and composed generation (contracts/README.md, "Editing, chaining and composing"): masked generators. */
export interface ChainRequest extends SamplingSettings {
  segments: ChainSegment[];
  generator?: string;
  seed: number;
  /** Joint compositing of a composition (contracts/README.md, "Joint compositing"); contracts/editing.json's default when absent. */
  jointCompositing?: boolean;
  /** A style-menu style: every segment's and part's prompt is read as its style caption. */
  style?: string;
}

/** Where a chain segment landed in the token map and the frames: steps [startStep, endStep), frames likewise. */
export interface SegmentSpan {
  text: string;
  seconds: number | 'auto';
  startStep: number;
  endStep: number;
  startFrame: number;
  endFrame: number;
  seed: number;
  /** Composition: the part prompt, its body parts, the columns they are, and the part's seed. */
  part?: { text: string; parts: string[]; columns: number[]; seed: number };
}

/** A seam's in-betweening: steps [startStep, endStep) of every column regenerated, frames likewise. */
export interface SeamSpan { boundary: number; startStep: number; endStep: number; startFrame: number; endFrame: number; seed: number }

export interface Composition { segments: SegmentSpan[]; seams: SeamSpan[] }

export interface GenerateResult {
  /** [frameCount, 18, 2] in motion units. */
  frames: Float32Array;
  frameCount: number;
  fps: number;
  /** Flat [timeSteps, columns] codes. */
  tokens: Int32Array;
  columns: number;
  generator: string;
  seed: number;
  timings: { text_ms: number; generate_ms: number; decode_ms: number; total_ms: number };
  /** Chained or composed results: the segments, their part columns and the seams. */
  composition?: Composition;
  /** The tokens' whole decode when `frames` is a joint composite (a composition, or a part edit in the app). */
  decoded?: Float32Array;
  /** How the prompt was understood; absent for a bundle without an understanding file, and for chains. */
  understood?: Understood;
  /** With a style-menu style: the style id and, for a single prompt, the text the generator read instead of it. */
  style?: { id: string; conditioning?: string };
}

/** How a prompt was understood (engine/understanding.ts; the Python side is motionscribe.understanding). */
export interface Understood {
  /** The nearest known caption's content id and its label for people ("walking backward"). */
  content: string;
  contentLabel: string;
  /** Style id and label; null when the nearest known caption names no style. */
  style: string | null;
  styleLabel: string | null;
  /** Cosine of the prompt's sentence embedding to the nearest known caption. */
  score: number;
  /** False when the prompt does not look English (the text encoder reads English only). */
  english: boolean;
  /** English and score >= the bundle's calibrated threshold. */
  inDomain: boolean;
  /** The content has too few training clips to be reliable. */
  weak: boolean;
  nearest: string;
  /** The nearest known captions, one per content, best first: one-click prompts. */
  suggestions: string[];
  /** Every content the bundle knows, as labels. */
  known: string[];
  /** The styles the style menu offers. */
  styles: StyleOption[];
}

export interface StyleOption { id: string; label: string }

export interface ReconstructRequest {
  /** Flat [T, 18, 2] in motion units, every joint present. */
  frames: Float32Array;
  /** Frame rate of `frames`; must be the bundle's. */
  fps: number;
  /** Tokenizer id. */
  tokenizer: string;
}

export interface ReconstructResult {
  /** The frames compared: the input's first floor(T / downsample) * downsample, flat [frameCount, 18, 2]. */
  original: Float32Array;
  /** The tokenizer's decoding of `tokens`, flat [frameCount, 18, 2]. */
  motion: Float32Array;
  frameCount: number;
  /** Input frames left out to make the length a multiple of the tokenizer's downsample. */
  droppedFrames: number;
  fps: number;
  /** Flat [timeSteps, columns] codes. */
  tokens: Int32Array;
  columns: number;
  tokenizer: string;
  /** Mean per-joint position error in motion units (the bundle's normalisation unit). */
  mpjpe: number;
  /** The same in pixels of a 512-pixel frame (reconstruct.ts, PIXELS_PER_UNIT). */
  mpjpePx: number;
  timings: { encode_ms: number; decode_ms: number; total_ms: number };
}

/** A request the engine cannot carry out as asked: a bad setting, an unknown generator or tokenizer. */
export class GenerateRequestError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'GenerateRequestError';
  }
}

/** Text the text encoder cannot take: empty, or longer than it reads. */
export class TextInputError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'TextInputError';
  }
}
