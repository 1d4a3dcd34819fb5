// Motion files people upload: the format of one public/data/clips.json entry,
//   {"fps": 20, "frames": [[[x, y] * 18] * T], "caption"?: "...", "id"?: "..."}
// or just the "frames" array (then the bundle's frame rate is assumed). Coordinates are motion units as the
// bundle's manifest says (normalisation: origin mid-hip, unit body height, x right, y down), joints in
// COCO-18 order (contracts/coco18.json). Every joint of every frame must be a finite number.
import { JOINT_COUNT, JOINT_NAMES, VALUES_PER_FRAME } from '../contracts/skeleton';
import { makeMotion, type Motion } from './motion';

/** Longest motion accepted: 10 minutes at 20 fps; far beyond any clip, small enough not to stall the tab. */
export const MAX_FILE_FRAMES = 12_000;
export const MAX_FILE_BYTES = 32 * 1024 * 1024;

export class MotionFileError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'MotionFileError';
  }
}

export interface MotionFile { motion: Motion; caption?: string; id?: string }

function frameError(t: number, what: string): MotionFileError {
  return new MotionFileError(`frames[${t}] ${what}; each frame must be ${JOINT_COUNT} [x, y] pairs in COCO-18 order`);
}

function readFrames(nested: unknown): Float32Array {
  if (!Array.isArray(nested) || nested.length === 0) throw new MotionFileError('"frames" must be a non-empty array of frames');
  if (nested.length > MAX_FILE_FRAMES) throw new MotionFileError(`The motion has ${nested.length} frames; at most ${MAX_FILE_FRAMES} are accepted`);
  const out = new Float32Array(nested.length * VALUES_PER_FRAME);
  nested.forEach((joints: unknown, t) => {
    if (!Array.isArray(joints)) throw frameError(t, 'is not an array');
    if (joints.length !== JOINT_COUNT) throw frameError(t, `has ${joints.length} joints`);
    joints.forEach((xy: unknown, j) => {
      const [x, y] = Array.isArray(xy) && xy.length === 2 ? xy : [];
      if (typeof x !== 'number' || typeof y !== 'number' || !Number.isFinite(x) || !Number.isFinite(y)) {
        throw new MotionFileError(`frames[${t}][${j}] (${JOINT_NAMES[j]}) must be [x, y] with two finite numbers, got ${JSON.stringify(xy)}`);
      }
      out[t * VALUES_PER_FRAME + j * 2] = x;
      out[t * VALUES_PER_FRAME + j * 2 + 1] = y;
    });
  });
  return out;
}

/** Parses an uploaded motion file's text; `defaultFps` applies when the file gives only frames. */
export function parseMotionFile(text: string, defaultFps: number): MotionFile {
  let json: unknown;
  try {
    json = JSON.parse(text);
  } catch (err) {
    throw new MotionFileError(`The file is not valid JSON (${(err as Error).message})`);
  }
  if (Array.isArray(json)) return { motion: makeMotion(readFrames(json), defaultFps, 'down') };
  if (typeof json !== 'object' || json === null || !('frames' in json)) {
    throw new MotionFileError('Expected {"fps": number, "frames": [[[x, y] × 18] × T]} or a bare frames array');
  }
  const file = json as { frames: unknown; fps?: unknown; caption?: unknown; id?: unknown };
  let fps = defaultFps;
  if (file.fps !== undefined) {
    if (typeof file.fps !== 'number' || !(file.fps > 0) || !Number.isFinite(file.fps)) {
      throw new MotionFileError(`"fps" must be a positive number, got ${JSON.stringify(file.fps)}`);
    }
    fps = file.fps;
  }
  return {
    motion: makeMotion(readFrames(file.frames), fps, 'down'),
    caption: typeof file.caption === 'string' ? file.caption : undefined,
    id: typeof file.id === 'string' ? file.id : undefined,
  };
}

/** Reads an uploaded File and parses it (size-checked first, so a huge file never reaches JSON.parse). */
export async function readMotionFile(file: Blob & { name?: string }, defaultFps: number): Promise<MotionFile> {
  if (file.size > MAX_FILE_BYTES) {
    throw new MotionFileError(`The file is ${(file.size / 1048576).toFixed(1)} MB; at most ${MAX_FILE_BYTES / 1048576} MB are accepted`);
  }
  return parseMotionFile(await file.text(), defaultFps);
}

/** A motion as a file in this format (the inverse of parseMotionFile), for downloads. */
export function motionFileText(motion: Motion, caption?: string): string {
  const frames: number[][][] = [];
  for (let t = 0; t < motion.frameCount; t++) {
    const joints: number[][] = [];
    for (let j = 0; j < JOINT_COUNT; j++) {
      const i = t * VALUES_PER_FRAME + j * 2;
      joints.push([Number(motion.frames[i].toFixed(5)), Number(motion.frames[i + 1].toFixed(5))]);
    }
    frames.push(joints);
  }
  return JSON.stringify(caption === undefined ? { fps: motion.fps, frames } : { fps: motion.fps, caption, frames });
}
