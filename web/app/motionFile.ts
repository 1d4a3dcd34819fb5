// Motion files people upload, in any format the app exports:
// - our motion file (contracts/motion.schema.json): frames in motion units plus provenance;
// - one public/data/clips.json entry, {"fps": 20, "frames": [[[x, y] * 18] * T], "caption"?, "id"?}, or just the
//   "frames" array (then the bundle's frame rate is assumed); every joint a finite number;
// - keypoint files in canvas pixels (web/import/keypoints.ts): a set of OpenPose or ControlNet per-frame JSON
//   files, a ComfyUI POSE_KEYPOINT list, or a zip of any of these; mapped to motion units by PIXEL_UNITS_RULE.
// - a BVH file (web/import/bvh.ts): converted to motion units as the dataset pipeline converts a clip.
// Coordinates are motion units as the bundle's manifest says (origin mid-hip, unit body height, x right,
// y down), joints in COCO-18 order (contracts/coco18.json).
import Ajv, { type ErrorObject } from 'ajv';
import { unzipSync } from 'fflate';
import schema from '../../contracts/motion.schema.json';
import { JOINT_COUNT, JOINT_NAMES, VALUES_PER_FRAME } from '../contracts/skeleton';
import { MOTION_FORMAT, type MotionDocument, type Provenance } from '../export/motionJson';
import { BVH_UNITS_RULE, BvhError, bvhToMotion } from '../import/bvh';
import {
  KeypointFileError, PIXEL_UNITS_RULE, frameFormat, isComfyUiList, motionUnitsFromPixels, posesFromComfyUi, posesFromFrames,
  type PixelPoses,
} from '../import/keypoints';
import { makeMotion, type Motion } from './motion';

/** Longest motion accepted: 10 minutes at 20 fps; far beyond any clip, small enough not to stall the tab. */
export const MAX_FILE_FRAMES = 12_000;
export const MAX_FILE_BYTES = 32 * 1024 * 1024;
/** Highest frame rate accepted: well past any capture rate (mocap runs at 120-240 fps). */
export const MAX_FPS = 1000;

export class MotionFileError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'MotionFileError';
  }
}

export interface MotionFile {
  motion: Motion;
  caption?: string;
  id?: string;
  /** What was read, e.g. "MotionScribe motion", "OpenPose keypoints (48 files)". */
  format: string;
  provenance?: Provenance;
  /** How the coordinates map to the bundle's motion units (keypoint imports: PIXEL_UNITS_RULE). */
  units?: string;
}

const validateDocument = new Ajv({ allErrors: true, strict: true }).compile<MotionDocument>(schema);

function describe(error: ErrorObject): string {
  const at = error.instancePath === '' ? 'the file' : `field ${error.instancePath}`;
  if (error.keyword === 'required') return `${at} is missing "${error.params.missingProperty}"`;
  if (error.keyword === 'additionalProperties') return `${at} has unknown field "${error.params.additionalProperty}"`;
  return `${at} ${error.message ?? 'is invalid'}`;
}

/** Largest magnitude a float32 holds: a coordinate past it would become Infinity in the motion. */
const FLOAT32_MAX = 3.4028234663852886e38;

/** A value as a short quote for a message: a whole bad subtree (megabytes, or nested too deep to print) must not be. */
function preview(value: unknown, max = 60): string {
  let text: string;
  try {
    text = JSON.stringify(value) ?? String(value);
  } catch {
    text = Array.isArray(value) ? 'an array nested too deep' : typeof value;
  }
  return text.length > max ? `${text.slice(0, max)}… (${text.length} characters)` : text;
}

function checkFps(fps: unknown): number {
  if (typeof fps !== 'number' || !(fps > 0) || !(fps <= MAX_FPS)) {
    throw new MotionFileError(`"fps" must be a positive number, got ${preview(fps)} (and at most ${MAX_FPS})`);
  }
  return fps;
}

/** The last checks every import passes: coordinates a float32 holds, and at least one joint in some frame. */
function playable(file: MotionFile): MotionFile {
  const { frames, frameCount } = file.motion;
  let present = false;
  for (let i = 0; i < frames.length; i++) {
    const v = frames[i];
    if (Number.isNaN(v)) continue;
    if (!Number.isFinite(v)) {
      const t = Math.floor(i / VALUES_PER_FRAME), j = Math.floor((i % VALUES_PER_FRAME) / 2);
      throw new MotionFileError(`frames[${t}][${j}] (${JOINT_NAMES[j]}) is too far out to draw (beyond ±${FLOAT32_MAX.toPrecision(3)} once read)`);
    }
    present = true;
  }
  if (!present) {
    throw new MotionFileError(`None of the ${frameCount} frames has a joint in it (every joint is missing or below the confidence the format needs)`);
  }
  return file;
}

function checkFrameCount(frameCount: number): void {
  if (frameCount > MAX_FILE_FRAMES) throw new MotionFileError(`The motion has ${frameCount} frames; at most ${MAX_FILE_FRAMES} are accepted`);
}

function coordinateError(t: number, j: number, xy: unknown): MotionFileError {
  return new MotionFileError(`frames[${t}][${j}] (${JOINT_NAMES[j]}) must be [x, y] with two finite numbers, got ${preview(xy)}`);
}

function frameError(t: number, what: string): MotionFileError {
  return new MotionFileError(`frames[${t}] ${what}; each frame must be ${JOINT_COUNT} [x, y] pairs in COCO-18 order`);
}

function readFrames(nested: unknown): Float32Array {
  if (!Array.isArray(nested) || nested.length === 0) throw new MotionFileError('"frames" must be a non-empty array of frames');
  checkFrameCount(nested.length);
  const out = new Float32Array(nested.length * VALUES_PER_FRAME);
  nested.forEach((joints: unknown, t) => {
    if (!Array.isArray(joints)) throw frameError(t, 'is not an array');
    if (joints.length !== JOINT_COUNT) throw frameError(t, `has ${joints.length} joints`);
    joints.forEach((xy: unknown, j) => {
      const [x, y] = Array.isArray(xy) && xy.length === 2 ? xy : [];
      if (typeof x !== 'number' || typeof y !== 'number' || !(Math.abs(x) <= FLOAT32_MAX) || !(Math.abs(y) <= FLOAT32_MAX)) {
        throw coordinateError(t, j, xy);
      }
      out[t * VALUES_PER_FRAME + j * 2] = x;
      out[t * VALUES_PER_FRAME + j * 2 + 1] = y;
    });
  });
  return out;
}

/** Parses an uploaded motion file's text; `defaultFps` applies when the file gives only frames. */
export function parseMotionFile(text: string, defaultFps: number, keypointFps = defaultFps): MotionFile {
  let json: unknown;
  try {
    json = JSON.parse(text);
  } catch (err) {
    throw new MotionFileError(`The file is not valid JSON (${(err as Error).message})`);
  }
  return parseMotionJson(json, defaultFps, keypointFps, 'The file');
}

/** Every import's one way out: a playable motion, or MotionFileError (keypoint errors reworded as one). */
function parseMotionJson(json: unknown, defaultFps: number, keypointFps: number, name: string): MotionFile {
  try {
    return playable(motionFromJson(json, defaultFps, keypointFps, name));
  } catch (err) {
    if (err instanceof KeypointFileError) throw new MotionFileError(err.message);
    throw err;
  }
}

function motionFromJson(json: unknown, defaultFps: number, keypointFps: number, name: string): MotionFile {
  if (isComfyUiList(json)) return fromPixels(posesFromComfyUi(json as unknown[], name), keypointFps, '');
  if (frameFormat(json)) return fromPixels(posesFromFrames([{ name, json }]), keypointFps, '');
  if (Array.isArray(json)) return { motion: makeMotion(readFrames(json), defaultFps, 'down'), format: 'frames array' };
  if (typeof json === 'object' && json !== null && 'format' in json) return fromDocument(json);
  if (typeof json !== 'object' || json === null || !('frames' in json)) {
    throw new MotionFileError('Expected {"fps": number, "frames": [[[x, y] × 18] × T]}, a bare frames array, a MotionScribe motion file or OpenPose / ControlNet / ComfyUI keypoints');
  }
  const file = json as { frames: unknown; fps?: unknown; caption?: unknown; id?: unknown };
  const fps = file.fps === undefined ? defaultFps : checkFps(file.fps);
  return {
    motion: makeMotion(readFrames(file.frames), fps, 'down'),
    caption: typeof file.caption === 'string' ? file.caption : undefined,
    id: typeof file.id === 'string' ? file.id : undefined,
    format: 'clip JSON',
  };
}

function fromDocument(json: object): MotionFile {
  if ((json as { format?: unknown }).format !== MOTION_FORMAT) {
    throw new MotionFileError(`Unknown "format" ${preview((json as { format?: unknown }).format)}; expected "${MOTION_FORMAT}"`);
  }
  if (!validateDocument(json)) {
    const problems = (validateDocument.errors ?? []).filter((e) => e.keyword !== 'oneOf').map(describe);
    throw new MotionFileError(`Not a valid MotionScribe motion file: ${[...new Set(problems)].slice(0, 4).join('; ')}`);
  }
  checkFrameCount(json.frames.length);
  const frames = new Float32Array(json.frames.length * VALUES_PER_FRAME).fill(NaN);
  json.frames.forEach((joints, t) => joints.forEach((xy, j) => {
    // The schema says "number", which 1e999 (read as Infinity) and 1e39 (Infinity as a float32) both are.
    if (xy && !xy.every((v) => Math.abs(v) <= FLOAT32_MAX)) {
      throw coordinateError(t, j, xy);
    }
    if (xy) frames.set(xy, t * VALUES_PER_FRAME + j * 2);
  }));
  return {
    motion: makeMotion(frames, checkFps(json.fps), json.y_axis), caption: json.caption, format: 'MotionScribe motion',
    provenance: json.provenance, units: json.units,
  };
}

function fromPixels(poses: PixelPoses, fps: number, what: string): MotionFile {
  checkFrameCount(poses.frameCount);
  const { frames } = motionUnitsFromPixels(poses.points, poses.frameCount);
  return { motion: makeMotion(frames, fps, 'down'), format: `${poses.format} keypoints${what}`, units: PIXEL_UNITS_RULE };
}

interface Entry { name: string; text: () => Promise<string> | string; size: number }

function parseEntry(name: string, text: string): unknown {
  try {
    return JSON.parse(text);
  } catch (err) {
    throw new MotionFileError(`${name} is not valid JSON (${(err as Error).message})`);
  }
}

/** Zip entries worth reading: JSON files, no folders or macOS resource forks; the unpacked size is capped. */
function unzipEntries(name: string, bytes: Uint8Array): Entry[] {
  let total = 0;
  let files: Record<string, Uint8Array>;
  try {
    files = unzipSync(bytes, {
      filter: (f) => {
        if (!f.name.toLowerCase().endsWith('.json') || f.name.startsWith('__MACOSX/')) return false;
        total += f.originalSize;
        if (total > MAX_FILE_BYTES) throw new MotionFileError(`${name} unpacks to more than ${MAX_FILE_BYTES / 1048576} MB`);
        return true;
      },
    });
  } catch (err) {
    if (err instanceof MotionFileError) throw err;
    throw new MotionFileError(`${name} is not a readable zip file (${(err as Error).message})`);
  }
  const decoder = new TextDecoder();
  return Object.entries(files).map(([entry, data]) => ({ name: entry, size: data.length, text: () => decoder.decode(data) }));
}

/** The files a file input holds, and a label for messages; the input is cleared so choosing the same files
 * again fires again. Null when nothing was chosen. */
export function takeChosenFiles(input: HTMLInputElement): { files: File[]; label: string } | null {
  const files = Array.from(input.files ?? []);
  input.value = '';
  if (files.length === 0) return null;
  return { files, label: files.length === 1 ? files[0].name : `${files.length} files` };
}

/**
 * Reads what the user chose: one motion or keypoint file, a zip, or several per-frame keypoint files (frame
 * order: their names in natural order, as OpenPose and our exports number them). Throws MotionFileError.
 * Keypoint files carry no frame rate: they are read at `keypointFps` (the app passes its export framing's rate,
 * so files exported with it come back at their own speed); motion files without "fps" at `defaultFps`.
 */
export async function readMotionFiles(files: (Blob & { name: string })[], defaultFps: number, keypointFps = defaultFps): Promise<MotionFile> {
  if (files.length === 0) throw new MotionFileError('No file was chosen');
  const size = files.reduce((s, f) => s + f.size, 0);
  if (size > MAX_FILE_BYTES) {
    throw new MotionFileError(`The files are ${(size / 1048576).toFixed(1)} MB; at most ${MAX_FILE_BYTES / 1048576} MB are accepted`);
  }
  if (files.some((f) => f.name.toLowerCase().endsWith('.bvh'))) return readBvhFile(files, defaultFps);
  let entries: Entry[] = [];
  for (const f of files) {
    if (f.name.toLowerCase().endsWith('.zip')) entries.push(...unzipEntries(f.name, new Uint8Array(await f.arrayBuffer())));
    else entries.push({ name: f.name, size: f.size, text: () => f.text() });
  }
  if (entries.length === 0) throw new MotionFileError('The zip holds no .json files');
  entries = entries.sort((a, b) => a.name.localeCompare(b.name, 'en', { numeric: true }));
  try {
    if (entries.length === 1) return parseMotionJson(parseEntry(entries[0].name, await entries[0].text()), defaultFps, keypointFps, entries[0].name);
    const frames = [];
    for (const e of entries) frames.push({ name: e.name, json: parseEntry(e.name, await e.text()) });
    if (!frameFormat(frames[0].json)) {
      throw new MotionFileError(`${frames[0].name} is not an OpenPose or ControlNet keypoint file; several files must be one keypoint file per frame`);
    }
    return playable(fromPixels(posesFromFrames(frames), keypointFps, ` (${frames.length} files)`));
  } catch (err) {
    if (err instanceof KeypointFileError) throw new MotionFileError(err.message);
    throw err;
  }
}

/** A BVH file (web/import/bvh.ts) as motion units at the bundle's rate, converted as the dataset pipeline does. */
async function readBvhFile(files: (Blob & { name: string })[], fps: number): Promise<MotionFile> {
  if (files.length > 1) throw new MotionFileError('Open one BVH file at a time (each is one clip)');
  try {
    const m = bvhToMotion(await files[0].text(), { fps, maxFrames: MAX_FILE_FRAMES });
    return playable({
      motion: makeMotion(m.frames, m.fps, 'down'), format: `BVH (${m.rig} rig, ${m.sourceFrames} frames at ${Number(m.sourceFps.toFixed(2))} fps)`,
      units: BVH_UNITS_RULE,
    });
  } catch (err) {
    if (err instanceof BvhError) throw new MotionFileError(`${files[0].name}: ${err.message}`);
    throw err;
  }
}

/** Reads an uploaded File and parses it (size-checked first, so a huge file never reaches JSON.parse). */
export async function readMotionFile(file: Blob & { name?: string }, defaultFps: number): Promise<MotionFile> {
  const named = typeof file.name === 'string' ? (file as Blob & { name: string }) : Object.assign(file, { name: 'motion.json' });
  return readMotionFiles([named], defaultFps);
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
