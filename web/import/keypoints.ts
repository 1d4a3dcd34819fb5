// Reading keypoint files back (the formats web/export/keypoints.ts writes, and the same files from OpenPose,
// ControlNet's editor or ComfyUI): per-frame COCO-18 pixels, then mapped to motion units by one rule
// (motionUnitsFromPixels) since no keypoint format says where the body's origin or unit is.
import { JOINT_COUNT, VALUES_PER_FRAME, jointIndex } from '../contracts/skeleton';

export type KeypointFormat = 'OpenPose' | 'ControlNet' | 'ComfyUI';

export class KeypointFileError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'KeypointFileError';
  }
}

export interface PixelPoses {
  format: KeypointFormat;
  /** Flat [frameCount, 18, 2] canvas pixels (x right, y down), NaN where a joint is missing. */
  points: Float32Array;
  frameCount: number;
  /** Canvas size when the files give it (ControlNet, ComfyUI; OpenPose files do not). */
  canvas?: { width: number; height: number };
}

const isObject = (v: unknown): v is Record<string, unknown> => typeof v === 'object' && v !== null && !Array.isArray(v);

/** Which per-frame format one parsed JSON value is, or null. A ComfyUI list is a list of ControlNet-like dicts. */
export function frameFormat(json: unknown): 'OpenPose' | 'ControlNet' | null {
  if (!isObject(json) || !Array.isArray(json.people)) return null;
  if ('canvas_width' in json && 'canvas_height' in json) return 'ControlNet';
  if ('version' in json) return 'OpenPose';
  return null;
}

export function isComfyUiList(json: unknown): boolean {
  return Array.isArray(json) && json.length > 0 && json.every((f) => frameFormat(f) === 'ControlNet');
}

function canvasOf(frame: Record<string, unknown>, where: string): { width: number; height: number } {
  const { canvas_width: width, canvas_height: height } = frame;
  if (typeof width !== 'number' || typeof height !== 'number' || !(width > 0) || !(height > 0)) {
    throw new KeypointFileError(`${where}: canvas_width and canvas_height must be positive numbers`);
  }
  return { width, height };
}

/** Writes the first person of one frame into `out` (scaled by sx, sy); joints with confidence < 1 stay NaN,
 * as ControlNet and ComfyUI drop them (OpenPose's own confidences: any c > 0 is a detection). */
function readPerson(frame: Record<string, unknown>, where: string, out: Float32Array, t: number, sx: number, sy: number, minConfidence: number) {
  const people = frame.people as unknown[];
  if (people.length === 0) return; // nobody detected: every joint missing
  const person = people[0];
  const kp = isObject(person) ? person.pose_keypoints_2d : undefined;
  if (!Array.isArray(kp) || kp.length !== JOINT_COUNT * 3 || !kp.every((v) => typeof v === 'number' && Number.isFinite(v))) {
    throw new KeypointFileError(`${where}: people[0].pose_keypoints_2d must be ${JOINT_COUNT * 3} numbers (x, y, confidence for each COCO-18 joint)${Array.isArray(kp) && kp.length === 75 ? '; 75 numbers is BODY_25, a different joint order' : ''}`);
  }
  for (let j = 0; j < JOINT_COUNT; j++) {
    const [x, y, c] = [kp[j * 3], kp[j * 3 + 1], kp[j * 3 + 2]] as number[];
    if (c < minConfidence || c <= 0) continue;
    out[t * VALUES_PER_FRAME + j * 2] = x * sx;
    out[t * VALUES_PER_FRAME + j * 2 + 1] = y * sy;
  }
}

/** Per-frame files (OpenPose or ControlNet), already in frame order. */
export function posesFromFrames(frames: { name: string; json: unknown }[]): PixelPoses {
  const format = frameFormat(frames[0]?.json);
  if (!format) throw new KeypointFileError(`${frames[0]?.name ?? 'The files'}: not an OpenPose or ControlNet keypoint file`);
  const points = new Float32Array(frames.length * VALUES_PER_FRAME).fill(NaN);
  let canvas: PixelPoses['canvas'];
  frames.forEach(({ name, json }, t) => {
    if (frameFormat(json) !== format) throw new KeypointFileError(`${name}: not a ${format} keypoint file like ${frames[0].name}; use one format at a time`);
    const frame = json as Record<string, unknown>;
    if (format === 'ControlNet') {
      const c = canvasOf(frame, name);
      if (canvas && (c.width !== canvas.width || c.height !== canvas.height)) {
        throw new KeypointFileError(`${name}: canvas ${c.width}x${c.height}, but ${frames[0].name} is ${canvas.width}x${canvas.height}`);
      }
      canvas = c;
    }
    readPerson(frame, name, points, t, 1, 1, format === 'ControlNet' ? 1 : 0);
  });
  return { format, points, frameCount: frames.length, canvas };
}

/** A ComfyUI POSE_KEYPOINT list (normalised coordinates times each frame's canvas size). */
export function posesFromComfyUi(list: unknown[], name: string): PixelPoses {
  const points = new Float32Array(list.length * VALUES_PER_FRAME).fill(NaN);
  let canvas: PixelPoses['canvas'];
  list.forEach((f, t) => {
    const frame = f as Record<string, unknown>;
    const c = canvasOf(frame, `${name}, frame ${t}`);
    canvas ??= c;
    readPerson(frame, `${name}, frame ${t}`, points, t, c.width, c.height, 1);
  });
  return { format: 'ComfyUI', points, frameCount: list.length, canvas };
}

function median(values: number[]): number {
  const s = values.filter(Number.isFinite).sort((a, b) => a - b);
  if (s.length === 0) return NaN;
  return s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2;
}

export const PIXEL_UNITS_RULE =
  'origin: mid-hip of the first frame with both hips; unit: the 2D body height, median over frames of leg ' +
  '(hip-knee + knee-ankle, mean of the sides) + mid-hip-to-neck + neck-to-nose, in pixels';

/**
 * Pixels to motion units (PIXEL_UNITS_RULE): the dataset's normalisation (docs/dataset.md: origin the first
 * frame's mid-hip, unit leg + mid-hip-to-neck + neck-to-head, medians over the clip) measured on the 2D pose,
 * the nose standing in for the head joint. Only a translation and one scale, so framing the result into the
 * same canvas gives back the same pixels. Falls back to the motion's height, then 1 px, when nothing is measurable.
 */
export function motionUnitsFromPixels(points: Float32Array, frameCount: number): { frames: Float32Array; pixelsPerUnit: number } {
  const at = (t: number, j: number): [number, number] => [points[t * VALUES_PER_FRAME + j * 2], points[t * VALUES_PER_FRAME + j * 2 + 1]];
  const dist = (a: [number, number], b: [number, number]) => Math.hypot(a[0] - b[0], a[1] - b[1]);
  const mid = (a: [number, number], b: [number, number]): [number, number] => [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2];
  const J = Object.fromEntries(['nose', 'neck', 'right_hip', 'right_knee', 'right_ankle', 'left_hip', 'left_knee', 'left_ankle']
    .map((n) => [n, jointIndex(n)]));
  const legs: number[] = [], torsos: number[] = [], necks: number[] = [];
  let origin: [number, number] | null = null;
  for (let t = 0; t < frameCount; t++) {
    const hip = mid(at(t, J.right_hip), at(t, J.left_hip));
    if (!origin && Number.isFinite(hip[0]) && Number.isFinite(hip[1])) origin = hip;
    const sides = [['right_hip', 'right_knee', 'right_ankle'], ['left_hip', 'left_knee', 'left_ankle']]
      .map(([h, k, a]) => dist(at(t, J[h]), at(t, J[k])) + dist(at(t, J[k]), at(t, J[a])))
      .filter(Number.isFinite);
    if (sides.length) legs.push(sides.reduce((s, v) => s + v, 0) / sides.length);
    torsos.push(dist(hip, at(t, J.neck)));
    necks.push(dist(at(t, J.neck), at(t, J.nose)));
  }
  let unit = median(legs) + median(torsos) + median(necks);
  let minY = Infinity, maxY = -Infinity, first: [number, number] | null = null;
  for (let i = 0; i + 1 < points.length; i += 2) {
    if (!Number.isFinite(points[i]) || !Number.isFinite(points[i + 1])) continue;
    first ??= [points[i], points[i + 1]];
    minY = Math.min(minY, points[i + 1]);
    maxY = Math.max(maxY, points[i + 1]);
  }
  if (!(unit > 0)) unit = maxY > minY ? maxY - minY : 1;
  const o = origin ?? first ?? [0, 0];
  const frames = new Float32Array(points.length);
  for (let i = 0; i < points.length; i += 2) {
    frames[i] = (points[i] - o[0]) / unit;
    frames[i + 1] = (points[i + 1] - o[1]) / unit;
  }
  return { frames, pixelsPerUnit: unit };
}
