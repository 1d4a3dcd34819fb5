// A BVH file to 2D COCO-18 motion units in the browser, the way the dataset pipeline converts one clip for
// one view (export/motionscribe/data: bvh.py parse and forward kinematics, rigmap.py, convert.py, face.py,
// project.py): rig map, up axis to +Y, face points from the head joint, an orthographic camera on the
// subject's front in the first frame, linear resampling to the bundle's frame rate, origin the first
// frame's mid-hip, unit the body height. Every problem is a BvhError with a message naming it.
import faceConfig from '../../export/configs/data_face.json';
import { JOINT_COUNT, VALUES_PER_FRAME, jointIndex } from '../contracts/skeleton';
import {
  type M3, type V3, add, apply, cross, dot, forwardKinematics, matmulInto, mid, nearestRotation, norm, scale, sub, unit,
} from './bvhKinematics';
import { BvhError, parseBvh } from './bvhParse';
import { FACE_KEYS, RigMapError, chooseRigMap, type RigMap, type Up } from './rigMap';

export { forwardKinematics, nearestRotation } from './bvhKinematics';
export {
  BvhError, MAX_FRAME_TIME, MAX_MAGNITUDE, MAX_SOURCE_FRAMES, MIN_FRAME_TIME, parseBvh, type Bvh, type BvhSkeleton,
} from './bvhParse';

/** How an imported BVH's coordinates relate to the bundle's motion units (shown with the imported motion). */
export const BVH_UNITS_RULE = 'as the dataset pipeline converts a clip: orthographic camera on the subject\'s front in the '
  + 'first frame, origin the first frame\'s mid-hip, unit the body height (leg + mid-hip-to-neck + neck-to-head, medians), '
  + 'resampled to the bundle\'s frame rate; face points placed from the head joint';

export interface BvhMotion {
  /** Flat [frameCount, 18, 2] motion units. */
  frames: Float32Array;
  frameCount: number;
  fps: number;
  rig: string;
  sourceFps: number;
  sourceFrames: number;
}

const UP_TO_Y: Record<Up, number[]> = { // rotation taking a rig's up axis to +Y (body.py)
  '+y': [1, 0, 0, 0, 1, 0, 0, 0, 1],
  '-y': [1, 0, 0, 0, -1, 0, 0, 0, -1],
  '+z': [1, 0, 0, 0, 0, 1, 0, -1, 0],
  '-z': [1, 0, 0, 0, 0, -1, 0, 1, 0],
  '+x': [0, 1, 0, -1, 0, 0, 0, 0, 1],
  '-x': [0, -1, 0, 1, 0, 0, 0, 0, 1],
};

function median(xs: Float64Array): number {
  const s = Float64Array.from(xs).sort();
  const h = Math.floor(s.length / 2);
  return s.length % 2 ? s[h] : (s[h - 1] + s[h]) / 2;
}

/** Flat [T, 18, 3] COCO-18 joints in the canonical world (Y up). */
class Joints3D {
  constructor(readonly data: Float64Array, readonly frames: number) {}
  at(t: number, j: number): V3 {
    const i = (t * JOINT_COUNT + j) * 3;
    return [this.data[i], this.data[i + 1], this.data[i + 2]];
  }
  set(t: number, j: number, v: V3): void {
    this.data.set(v, (t * JOINT_COUNT + j) * 3);
  }
}

const J = {
  neck: jointIndex('neck'), rHip: jointIndex('right_hip'), lHip: jointIndex('left_hip'),
  rShoulder: jointIndex('right_shoulder'), lShoulder: jointIndex('left_shoulder'),
  rKnee: jointIndex('right_knee'), lKnee: jointIndex('left_knee'), rAnkle: jointIndex('right_ankle'), lAnkle: jointIndex('left_ankle'),
};
const BODY_KEYS = ['neck', 'right_shoulder', 'right_elbow', 'right_wrist', 'left_shoulder', 'left_elbow', 'left_wrist',
  'right_hip', 'right_knee', 'right_ankle', 'left_hip', 'left_knee', 'left_ankle'] as const;

/** Torso frame columns (forward, up, right) as a row-major matrix (body.body_frame). */
function bodyFrame(j: Joints3D, t: number): M3 {
  const up = unit(sub(j.at(t, J.neck), mid(j.at(t, J.rHip), j.at(t, J.lHip))));
  const side = add(sub(j.at(t, J.rShoulder), j.at(t, J.lShoulder)), sub(j.at(t, J.rHip), j.at(t, J.lHip)));
  const right = unit(sub(side, scale(up, dot(side, up))));
  const fwd = cross(up, right);
  return Float64Array.from([fwd[0], up[0], right[0], fwd[1], up[1], right[1], fwd[2], up[2], right[2]]);
}

function bodyHeight(j: Joints3D, head: (t: number) => V3): number {
  const d = (a: V3, b: V3) => norm(sub(a, b));
  const T = j.frames;
  const leg = new Float64Array(T);
  const torso = new Float64Array(T);
  const neck = new Float64Array(T);
  for (let t = 0; t < T; t++) {
    leg[t] = 0.5 * (d(j.at(t, J.rHip), j.at(t, J.rKnee)) + d(j.at(t, J.rKnee), j.at(t, J.rAnkle))
      + d(j.at(t, J.lHip), j.at(t, J.lKnee)) + d(j.at(t, J.lKnee), j.at(t, J.lAnkle)));
    torso[t] = d(mid(j.at(t, J.rHip), j.at(t, J.lHip)), j.at(t, J.neck));
    neck[t] = d(j.at(t, J.neck), head(t));
  }
  return median(leg) + median(torso) + median(neck);
}

/** project.resample: linear, keeping the first frame and every output time inside the clip. */
function resample(x: Joints3D, fpsIn: number, fpsOut: number): Joints3D {
  const T = x.frames;
  if (Math.abs(fpsIn - fpsOut) < 1e-6 || T < 2) return x;
  const n = Math.floor((T - 1) * fpsOut / fpsIn + 1e-3) + 1;
  const per = JOINT_COUNT * 3;
  const out = new Float64Array(n * per);
  for (let k = 0; k < n; k++) {
    const src = k * (fpsIn / fpsOut);
    const i0 = Math.min(Math.floor(src), T - 1);
    const i1 = Math.min(i0 + 1, T - 1);
    const w = src - i0;
    for (let e = 0; e < per; e++) out[k * per + e] = (1 - w) * x.data[i0 * per + e] + w * x.data[i1 * per + e];
  }
  return new Joints3D(out, n);
}

export interface BvhOptions {
  /** Output frame rate (the bundle's). */
  fps: number;
  maxFrames?: number;
  rigMaps?: readonly RigMap[];
}

/** BVH text to motion units at `fps`, as the dataset pipeline converts a clip for its subject-front view. */
export function bvhToMotion(text: string, { fps, maxFrames = 12_000, rigMaps }: BvhOptions): BvhMotion {
  const bvh = parseBvh(text);
  const sourceFps = 1 / bvh.frameTime;
  const T = bvh.frameCount;
  const outFrames = Math.abs(sourceFps - fps) < 1e-6 || T < 2 ? T : Math.floor((T - 1) * fps / sourceFps + 1e-3) + 1;
  if (outFrames > maxFrames) {
    throw new BvhError(`The clip is ${T} frames at ${Number(sourceFps.toPrecision(6))} fps, ${outFrames} at ${fps} fps: more than the ${maxFrames} accepted`);
  }
  let chosen;
  try {
    chosen = chooseRigMap(bvh.skeleton.names, bvh.skeleton.endSite, rigMaps);
  } catch (err) {
    if (err instanceof RigMapError) throw new BvhError(err.message);
    throw err;
  }
  const { rig, found } = chosen;
  // the joints the conversion reads: body, head, and face joints where the rig maps them
  const keys = [...BODY_KEYS, 'head', ...FACE_KEYS.filter((k) => found.has(k))];
  const slot = new Map(keys.map((k, i) => [k, i]));
  const { pos, rot } = forwardKinematics(bvh, keys.map((k) => found.get(k)!), found.get('head')!);
  const a = Float64Array.from(UP_TO_Y[rig.up]);
  const K = keys.length;
  const world = (t: number, key: string): V3 => apply(a, pos.subarray((t * K + slot.get(key)!) * 3));
  const joints = new Joints3D(new Float64Array(T * JOINT_COUNT * 3), T);
  for (let t = 0; t < T; t++) for (const key of BODY_KEYS) joints.set(t, jointIndex(key), world(t, key));
  const head = (t: number) => world(t, 'head');
  const height = bodyHeight(joints, head);
  if (!(height > 1e-9) || !Number.isFinite(height)) throw new BvhError(`The body height is ${height}: the mapped joints do not span a body`);
  // the head frame, calibrated once per clip: the mean rotation taking the head's axes to the torso's (face.py)
  const headRot = new Float64Array(T * 9);
  const sum = new Float64Array(9);
  for (let t = 0; t < T; t++) {
    matmulInto(headRot, t * 9, a, 0, rot, t * 9);
    const torso = bodyFrame(joints, t);
    const h = headRot.subarray(t * 9, t * 9 + 9);
    for (let i = 0; i < 3; i++) for (let k = 0; k < 3; k++) {
      sum[i * 3 + k] += h[i] * torso[k] + h[3 + i] * torso[3 + k] + h[6 + i] * torso[6 + k];
    }
  }
  const calib = nearestRotation(sum.map((v) => v / T));
  const offsets = rig.faceOffsets ?? (faceConfig.face_offsets as Record<string, number[]>);
  const frame = new Float64Array(9);
  for (let t = 0; t < T; t++) {
    matmulInto(frame, 0, headRot, t * 9, calib, 0);
    const h = head(t);
    for (const key of FACE_KEYS) {
      joints.set(t, jointIndex(key), slot.has(key) ? world(t, key) : add(h, scale(apply(frame, offsets[key]), height)));
    }
  }
  // camera on the subject's front in the first frame, right side on image left (project.py, yaw 0)
  const side = add(sub(joints.at(0, J.rShoulder), joints.at(0, J.lShoulder)), sub(joints.at(0, J.rHip), joints.at(0, J.lHip)));
  side[1] = 0;
  if (norm(side) < 1e-9) throw new BvhError("Cannot find the subject's front: shoulders and hips are vertical in the first frame");
  const right = scale(side, 1 / norm(side));
  const front = cross([0, 1, 0], right);
  const imageX = cross([0, 1, 0], front);
  const out = resample(joints, sourceFps, fps);
  const origin = mid(out.at(0, J.rHip), out.at(0, J.lHip));
  const frames = new Float32Array(out.frames * VALUES_PER_FRAME);
  for (let t = 0; t < out.frames; t++) {
    for (let k = 0; k < JOINT_COUNT; k++) {
      const rel = scale(sub(out.at(t, k), origin), 1 / height);
      frames[t * VALUES_PER_FRAME + k * 2] = dot(rel, imageX);
      frames[t * VALUES_PER_FRAME + k * 2 + 1] = -rel[1];
    }
  }
  if (!frames.every(Number.isFinite)) throw new BvhError("The motion's coordinates are not finite (the file's numbers overflow)");
  return { frames, frameCount: out.frames, fps, rig: rig.name, sourceFps, sourceFrames: T };
}
