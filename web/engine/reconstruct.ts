// Tokenizer reconstruction of one motion (the 2CM-GPT paper's Figure 3) and its error, measured as
// export/motionscribe/eval/reconstruction.py measures it, so figures here and in its tables agree.
import { JOINT_COUNT, VALUES_PER_FRAME } from '../contracts/skeleton';

/**
 * Pixels per motion unit in a 512-pixel frame in which the body height (the motion unit) spans 80% of the
 * frame: reconstruction.py's PIXELS_PER_UNIT = 512 * 0.8.
 */
export const PIXELS_PER_UNIT = 512 * 0.8;

/** An MPJPE (or any length) in motion units as pixels of that 512-pixel frame. */
export function unitsToPixels(units: number): number {
  return units * PIXELS_PER_UNIT;
}

/**
 * The first floor(T / multiple) * multiple frames: as reconstruction.py trims each clip (rather than padding
 * it), so every reconstructed frame has an original to compare with.
 */
export function trimFrames(frames: Float32Array, multiple: number): Float32Array {
  const T = frames.length / VALUES_PER_FRAME;
  if (!Number.isInteger(T)) throw new Error(`Motion data holds ${frames.length} values, not a whole number of ${JOINT_COUNT}-joint frames`);
  const kept = Math.floor(T / multiple) * multiple;
  if (kept < 1) throw new Error(`The motion has ${T} frame${T === 1 ? '' : 's'}; the tokenizer needs at least ${multiple}`);
  return kept === T ? frames : frames.slice(0, kept * VALUES_PER_FRAME);
}

/** Mean per-joint position error: the Euclidean (x, y) distance averaged over every frame and joint. */
export function mpjpe(original: Float32Array, reconstruction: Float32Array): number {
  if (original.length !== reconstruction.length) {
    throw new Error(`Cannot compare ${original.length / VALUES_PER_FRAME} frames with ${reconstruction.length / VALUES_PER_FRAME}`);
  }
  const points = original.length / 2;
  if (!Number.isInteger(points / JOINT_COUNT) || points === 0) throw new Error('MPJPE needs at least one whole frame');
  let sum = 0;
  for (let i = 0; i < original.length; i += 2) {
    const dx = reconstruction[i] - original[i];
    const dy = reconstruction[i + 1] - original[i + 1];
    sum += Math.sqrt(dx * dx + dy * dy);
  }
  if (!Number.isFinite(sum)) throw new Error('MPJPE needs finite joint positions in both motions');
  return sum / points;
}

/** The first joint that is not a finite number, as [frame, joint], or null when all are. */
export function firstMissingJoint(frames: Float32Array): [number, number] | null {
  for (let i = 0; i < frames.length; i++) {
    if (!Number.isFinite(frames[i])) return [Math.floor(i / VALUES_PER_FRAME), Math.floor((i % VALUES_PER_FRAME) / 2)];
  }
  return null;
}
