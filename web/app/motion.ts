// A motion as the player sees it: flat [frameCount, 18, 2] joint positions plus how to read them.
import { JOINT_COUNT, VALUES_PER_FRAME } from '../contracts/skeleton';

export interface Motion {
  /** Flat [frameCount, 18, 2]; NaN marks a joint that is not there. */
  frames: Float32Array;
  frameCount: number;
  fps: number;
  /** 'down' = image coordinates (y grows downwards), 'up' = y grows upwards. */
  yAxis: 'down' | 'up';
}

export function makeMotion(frames: Float32Array, fps: number, yAxis: 'down' | 'up' = 'down'): Motion {
  const frameCount = frames.length / VALUES_PER_FRAME;
  if (!Number.isInteger(frameCount)) throw new Error(`Motion data holds ${frames.length} values, not a whole number of frames`);
  return { frames, frameCount, fps, yAxis };
}

/** Nested [[[x, y] * 18] * T] (dataset clips), null or non-numbers meaning a missing joint. */
export function motionFromNested(nested: (readonly ((number | null)[] | null)[])[], fps: number): Motion {
  const frames = new Float32Array(nested.length * VALUES_PER_FRAME).fill(NaN);
  nested.forEach((joints, t) => {
    if (joints.length !== JOINT_COUNT) throw new Error(`Frame ${t} has ${joints.length} joints, expected ${JOINT_COUNT}`);
    joints.forEach((xy, j) => {
      if (!xy) return;
      const [x, y] = xy;
      if (typeof x === 'number' && typeof y === 'number') {
        frames[t * VALUES_PER_FRAME + j * 2] = x;
        frames[t * VALUES_PER_FRAME + j * 2 + 1] = y;
      }
    });
  });
  return makeMotion(frames, fps, 'down');
}

/** FNV-1a over the frames' float32 bytes: equal digests mean bit-identical frames (for tests and links). */
export function motionDigest(motion: Motion): string {
  const bytes = new Uint8Array(motion.frames.buffer, motion.frames.byteOffset, motion.frames.byteLength);
  let h = 0x811c9dc5;
  for (let i = 0; i < bytes.length; i++) h = Math.imul(h ^ bytes[i], 0x01000193);
  return `${motion.frameCount}:${(h >>> 0).toString(16).padStart(8, '0')}`;
}
