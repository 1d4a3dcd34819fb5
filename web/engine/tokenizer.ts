// The motion tokenizer: motion units <-> discrete codes, through the encoder/decoder ONNX graphs.
import { JOINT_COUNT, VALUES_PER_FRAME } from '../contracts/skeleton';
import type { TokenizerSpec } from '../contracts/manifest';
import { finiteFloats, float32Tensor, int64Tensor, integers, type ort } from './session';

export const TOKENIZER_ENCODER_IO = { inputs: ['motion'], outputs: ['tokens'] } as const;
export const TOKENIZER_DECODER_IO = { inputs: ['tokens'], outputs: ['motion'] } as const;

/** Repeats the last frame until the frame count is a multiple of `multiple` (the contract's padding). */
export function padFrames(frames: Float32Array, multiple: number): Float32Array {
  const T = frames.length / VALUES_PER_FRAME;
  if (!Number.isInteger(T) || T < 1) throw new Error(`Motion must hold a positive number of ${JOINT_COUNT}-joint frames`);
  const padded = Math.ceil(T / multiple) * multiple;
  if (padded === T) return frames;
  const out = new Float32Array(padded * VALUES_PER_FRAME);
  out.set(frames);
  const last = frames.subarray((T - 1) * VALUES_PER_FRAME);
  for (let t = T; t < padded; t++) out.set(last, t * VALUES_PER_FRAME);
  return out;
}

export class MotionTokenizer {
  constructor(
    readonly spec: TokenizerSpec,
    private readonly decoder: ort.InferenceSession,
    private readonly loadEncoder: () => Promise<ort.InferenceSession>,
  ) {}

  private tokenDims(timeSteps: number): number[] {
    return this.spec.kind === 'joint2d' ? [1, timeSteps, this.spec.columns] : [1, timeSteps];
  }

  /** Flat [N*columns] codes -> flat [downsample*N, 18, 2] motion. */
  async decode(codes: Int32Array): Promise<Float32Array> {
    const { columns, codebook_size: K, downsample } = this.spec;
    const N = codes.length / columns;
    if (!Number.isInteger(N) || N < 1) throw new Error(`Cannot decode ${codes.length} codes with ${columns} columns`);
    for (const code of codes) if (code < 0 || code >= K) throw new Error(`Code ${code} is outside the codebook 0..${K - 1}`);
    const out = await this.decoder.run({ tokens: int64Tensor(codes, this.tokenDims(N)) });
    const motion = finiteFloats(out.motion, `tokenizer "${this.spec.id}" decoder motion`);
    if (motion.length !== downsample * N * VALUES_PER_FRAME) {
      throw new Error(`Decoder returned ${motion.length} values, expected ${downsample * N} frames`);
    }
    return motion;
  }

  /** Flat [T, 18, 2] motion (padded to a multiple of downsample) -> flat [ceil(T/4)*columns] codes. */
  async encode(frames: Float32Array): Promise<Int32Array> {
    const padded = padFrames(frames, this.spec.downsample);
    const T = padded.length / VALUES_PER_FRAME;
    const encoder = await this.loadEncoder();
    const out = await encoder.run({ motion: float32Tensor(padded, [1, T, JOINT_COUNT, 2]) });
    const codes = integers(out.tokens, `tokenizer "${this.spec.id}" encoder tokens`);
    const expected = (T / this.spec.downsample) * this.spec.columns;
    if (codes.length !== expected) throw new Error(`Encoder returned ${codes.length} codes, expected ${expected}`);
    return codes;
  }
}
