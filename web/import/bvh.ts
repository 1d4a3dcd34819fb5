// A BVH file to 2D COCO-18 motion units in the browser, the way the dataset pipeline converts one clip for
// one view (export/motionscribe/data: bvh.py parse and forward kinematics, rigmap.py, convert.py, face.py,
// project.py): rig map, up axis to +Y, face points from the head joint, an orthographic camera on the
// subject's front in the first frame, linear resampling to the bundle's frame rate, origin the first
// frame's mid-hip, unit the body height. Every problem is a BvhError with a message naming it.
import faceConfig from '../../export/configs/data_face.json';
import { JOINT_COUNT, VALUES_PER_FRAME, jointIndex } from '../contracts/skeleton';
import { FACE_KEYS, RigMapError, chooseRigMap, type RigMap, type Up } from './rigMap';

/** How an imported BVH's coordinates relate to the bundle's motion units (shown with the imported motion). */
export const BVH_UNITS_RULE = 'as the dataset pipeline converts a clip: orthographic camera on the subject\'s front in the '
  + 'first frame, origin the first frame\'s mid-hip, unit the body height (leg + mid-hip-to-neck + neck-to-head, medians), '
  + 'resampled to the bundle\'s frame rate; face points placed from the head joint';

export class BvhError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'BvhError';
  }
}

export interface BvhSkeleton {
  names: string[];
  parents: number[];
  offsets: [number, number, number][];
  channels: string[][];
  endSite: boolean[];
}

export interface Bvh {
  skeleton: BvhSkeleton;
  /** Flat [frameCount, channelCount] channel values in file order. */
  values: Float64Array;
  frameCount: number;
  channelCount: number;
  frameTime: number;
}

export interface BvhMotion {
  /** Flat [frameCount, 18, 2] motion units. */
  frames: Float32Array;
  frameCount: number;
  fps: number;
  rig: string;
  sourceFps: number;
  sourceFrames: number;
}

const AXES: Record<string, number> = { X: 0, Y: 1, Z: 2 };
const NUMBER = /^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/;

function number(token: string | undefined, what: string): number {
  if (token === undefined) throw new BvhError(`HIERARCHY ends early (in ${what})`);
  if (!NUMBER.test(token)) throw new BvhError(`${what}: ${JSON.stringify(token.slice(0, 40))} is not a number`);
  const v = Number(token);
  if (!Number.isFinite(v)) throw new BvhError(`${what}: ${token.slice(0, 40)} is out of range`);
  return v;
}

/** Parses BVH text (ROOT/JOINT/End Site, Euler channels in any order, position channels where given). */
export function parseBvh(text: string): Bvh {
  if (typeof text !== 'string') throw new BvhError('A BVH file is text');
  const at = text.indexOf('MOTION');
  if (at < 0) throw new BvhError('No MOTION section');
  const toks = text.slice(0, at).split(/\s+/).filter((t) => t.length > 0);
  if (toks[0] !== 'HIERARCHY') throw new BvhError('The file does not start with HIERARCHY');
  const sk: BvhSkeleton = { names: [], parents: [], offsets: [], channels: [], endSite: [] };
  const stack: number[] = [];
  let pending: number | null = null;
  let i = 1;
  while (i < toks.length) {
    const t = toks[i];
    if (t === 'ROOT' || t === 'JOINT' || (t === 'End' && toks[i + 1] === 'Site')) {
      const isEnd = t === 'End';
      let name: string;
      if (isEnd) {
        if (stack.length === 0) throw new BvhError('End Site outside a joint');
        name = `${sk.names[stack[stack.length - 1]]}_End`;
      } else {
        if (toks[i + 1] === undefined) throw new BvhError(`HIERARCHY ends early (after ${t})`);
        name = toks[i + 1];
        if (t === 'JOINT' && stack.length === 0) throw new BvhError(`JOINT ${name} outside a ROOT`);
      }
      if (pending !== null) throw new BvhError(`${sk.names[pending]} has no '{'`);
      i += 2;
      sk.names.push(name);
      sk.parents.push(stack.length ? stack[stack.length - 1] : -1);
      sk.offsets.push([0, 0, 0]);
      sk.channels.push([]);
      sk.endSite.push(isEnd);
      pending = sk.names.length - 1;
    } else if (t === '{') {
      if (pending === null) throw new BvhError("Unexpected '{' in HIERARCHY");
      stack.push(pending);
      pending = null;
      i += 1;
    } else if (t === '}') {
      if (stack.length === 0) throw new BvhError("Unbalanced '}' in HIERARCHY");
      stack.pop();
      i += 1;
    } else if (t === 'OFFSET' || t === 'CHANNELS') {
      if (stack.length === 0) throw new BvhError(`${t} outside a joint`);
      const j = stack[stack.length - 1];
      if (t === 'OFFSET') {
        sk.offsets[j] = [0, 1, 2].map((k) => number(toks[i + 1 + k], `OFFSET of ${sk.names[j]}`)) as [number, number, number];
        i += 4;
      } else {
        const n = toks[i + 1];
        if (n === undefined || !/^\d$/.test(n)) throw new BvhError(`CHANNELS of ${sk.names[j]}: expected a channel count 0-9, got ${JSON.stringify((n ?? '').slice(0, 20))}`);
        const chans = toks.slice(i + 2, i + 2 + Number(n));
        if (chans.length < Number(n)) throw new BvhError(`HIERARCHY ends early (in CHANNELS of ${sk.names[j]})`);
        for (const c of chans) {
          if (c.length !== 9 || !(c[0] in AXES) || (c.slice(1) !== 'position' && c.slice(1) !== 'rotation')) {
            throw new BvhError(`Unknown channel ${JSON.stringify(c.slice(0, 20))} on ${sk.names[j]}`);
          }
        }
        sk.channels[j] = chans;
        i += 2 + Number(n);
      }
    } else {
      throw new BvhError(`Unexpected token ${JSON.stringify(t.slice(0, 40))} in HIERARCHY`);
    }
  }
  if (stack.length > 0 || pending !== null) throw new BvhError("Unclosed '{' in HIERARCHY");
  if (sk.names.length === 0) throw new BvhError('HIERARCHY has no joints');

  const motionText = text.slice(at + 'MOTION'.length);
  const m = /Frames:\s*(\d+)\s*Frame Time:\s*([-+0-9.eE]+)/.exec(motionText);
  if (!m) throw new BvhError("MOTION lacks 'Frames:' / 'Frame Time:'");
  const frameCount = Number(m[1]);
  const frameTime = number(m[2], 'Frame Time');
  if (!(frameTime > 0)) throw new BvhError(`Bad Frame Time ${m[2]}: it must be above 0`);
  if (frameCount < 1) throw new BvhError('MOTION has no frames');
  const channelCount = sk.channels.reduce((s, c) => s + c.length, 0);
  const words = motionText.slice(m.index + m[0].length).split(/\s+/).filter((w) => w.length > 0);
  const need = frameCount * channelCount;
  if (words.length < need) throw new BvhError(`MOTION has ${words.length} values, expected ${frameCount} frames x ${channelCount} channels`);
  const values = new Float64Array(need);
  for (let k = 0; k < need; k++) values[k] = number(words[k], `MOTION frame ${Math.floor(k / Math.max(1, channelCount))}`);
  return { skeleton: sk, values, frameCount, channelCount, frameTime };
}

// 3x3 matrices: row-major Float64Array(9), applied to column vectors.
type M3 = Float64Array;
type V3 = [number, number, number];

function matmul(a: M3, b: M3): M3 {
  const o = new Float64Array(9);
  for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) o[r * 3 + c] = a[r * 3] * b[c] + a[r * 3 + 1] * b[3 + c] + a[r * 3 + 2] * b[6 + c];
  return o;
}

const apply = (a: M3, v: V3): V3 => [
  a[0] * v[0] + a[1] * v[1] + a[2] * v[2], a[3] * v[0] + a[4] * v[1] + a[5] * v[2], a[6] * v[0] + a[7] * v[1] + a[8] * v[2],
];
const IDENTITY = (): M3 => Float64Array.from([1, 0, 0, 0, 1, 0, 0, 0, 1]);

function axisRotation(axis: number, degrees: number): M3 {
  const a = (degrees * Math.PI) / 180;
  const c = Math.cos(a);
  const s = Math.sin(a);
  const [i, j] = ([[1, 2], [2, 0], [0, 1]] as const)[axis];
  const o = new Float64Array(9);
  o[axis * 4] = 1;
  o[i * 4] = c;
  o[j * 4] = c;
  o[i * 3 + j] = -s;
  o[j * 3 + i] = s;
  return o;
}

/** World positions [T][J] and rotations [T][J] (End Sites included): channels multiply in file order, a
 * position channel replaces the offset on its axis (bvh.py). */
export function forwardKinematics(bvh: Bvh): { pos: V3[][]; rot: M3[][] } {
  const { skeleton: sk, values, frameCount: T, channelCount: C } = bvh;
  const starts: number[] = [];
  sk.channels.reduce((s, c) => (starts.push(s), s + c.length), 0);
  const pos: V3[][] = [];
  const rot: M3[][] = [];
  for (let t = 0; t < T; t++) {
    const wp: V3[] = [];
    const wr: M3[] = [];
    for (let j = 0; j < sk.names.length; j++) {
      let r = IDENTITY();
      const tr: V3 = [...sk.offsets[j]];
      sk.channels[j].forEach((c, k) => {
        const v = values[t * C + starts[j] + k];
        if (c.endsWith('position')) tr[AXES[c[0]]] = v;
        else r = matmul(r, axisRotation(AXES[c[0]], v));
      });
      const p = sk.parents[j];
      if (p < 0) {
        wr.push(r);
        wp.push(tr);
      } else {
        const off = apply(wr[p], tr);
        wr.push(matmul(wr[p], r));
        wp.push([wp[p][0] + off[0], wp[p][1] + off[1], wp[p][2] + off[2]]);
      }
    }
    pos.push(wp);
    rot.push(wr);
  }
  return { pos, rot };
}

const UP_TO_Y: Record<Up, number[]> = { // rotation taking a rig's up axis to +Y (body.py)
  '+y': [1, 0, 0, 0, 1, 0, 0, 0, 1],
  '-y': [1, 0, 0, 0, -1, 0, 0, 0, -1],
  '+z': [1, 0, 0, 0, 0, 1, 0, -1, 0],
  '-z': [1, 0, 0, 0, 0, -1, 0, 1, 0],
  '+x': [0, 1, 0, -1, 0, 0, 0, 0, 1],
  '-x': [0, -1, 0, 1, 0, 0, 0, 0, 1],
};

const sub = (a: V3, b: V3): V3 => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a: V3, b: V3): V3 => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scale = (a: V3, k: number): V3 => [a[0] * k, a[1] * k, a[2] * k];
const dot = (a: V3, b: V3): number => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const norm = (a: V3): number => Math.sqrt(dot(a, a));
const cross = (a: V3, b: V3): V3 => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const unit = (a: V3): V3 => scale(a, 1 / Math.max(norm(a), 1e-9));
const mid = (a: V3, b: V3): V3 => scale(add(a, b), 0.5);

function median(xs: number[]): number {
  const s = [...xs].sort((a, b) => a - b);
  const h = Math.floor(s.length / 2);
  return s.length % 2 ? s[h] : (s[h - 1] + s[h]) / 2;
}

const J = {
  neck: jointIndex('neck'), rHip: jointIndex('right_hip'), lHip: jointIndex('left_hip'),
  rShoulder: jointIndex('right_shoulder'), lShoulder: jointIndex('left_shoulder'),
  rKnee: jointIndex('right_knee'), lKnee: jointIndex('left_knee'), rAnkle: jointIndex('right_ankle'), lAnkle: jointIndex('left_ankle'),
};

/** Torso frame columns (forward, up, right) as a row-major matrix (body.body_frame). */
function bodyFrame(j: V3[]): M3 {
  const up = unit(sub(j[J.neck], mid(j[J.rHip], j[J.lHip])));
  const side = add(sub(j[J.rShoulder], j[J.lShoulder]), sub(j[J.rHip], j[J.lHip]));
  const right = unit(sub(side, scale(up, dot(side, up))));
  const fwd = cross(up, right);
  return Float64Array.from([fwd[0], up[0], right[0], fwd[1], up[1], right[1], fwd[2], up[2], right[2]]);
}

function bodyHeight(joints: V3[][], head: V3[]): number {
  const d = (a: V3, b: V3) => norm(sub(a, b));
  const leg = joints.map((j) => 0.5 * (d(j[J.rHip], j[J.rKnee]) + d(j[J.rKnee], j[J.rAnkle]) + d(j[J.lHip], j[J.lKnee]) + d(j[J.lKnee], j[J.lAnkle])));
  const torso = joints.map((j) => d(mid(j[J.rHip], j[J.lHip]), j[J.neck]));
  const neck = joints.map((j, t) => d(j[J.neck], head[t]));
  return median(leg) + median(torso) + median(neck);
}

/** Eigen-decomposition of a symmetric 3x3 matrix by cyclic Jacobi rotations: values descending, vectors as columns. */
function symmetricEigen(a: M3): { values: number[]; vectors: M3 } {
  const m = Float64Array.from(a);
  const v = IDENTITY();
  for (let sweep = 0; sweep < 50; sweep++) {
    const off = m[1] * m[1] + m[2] * m[2] + m[5] * m[5];
    if (off < 1e-30 * (m[0] * m[0] + m[4] * m[4] + m[8] * m[8] + 1e-300)) break;
    for (const [p, q] of [[0, 1], [0, 2], [1, 2]] as const) {
      const apq = m[p * 3 + q];
      if (apq === 0) continue;
      const theta = (m[q * 4] - m[p * 4]) / (2 * apq);
      const tt = Math.sign(theta || 1) / (Math.abs(theta) + Math.sqrt(theta * theta + 1));
      const c = 1 / Math.sqrt(tt * tt + 1);
      const s = tt * c;
      for (let k = 0; k < 3; k++) { // m = G^T m G with G the rotation in the (p, q) plane
        const mkp = m[k * 3 + p];
        const mkq = m[k * 3 + q];
        m[k * 3 + p] = c * mkp - s * mkq;
        m[k * 3 + q] = s * mkp + c * mkq;
      }
      for (let k = 0; k < 3; k++) {
        const mpk = m[p * 3 + k];
        const mqk = m[q * 3 + k];
        m[p * 3 + k] = c * mpk - s * mqk;
        m[q * 3 + k] = s * mpk + c * mqk;
      }
      for (let k = 0; k < 3; k++) {
        const vkp = v[k * 3 + p];
        const vkq = v[k * 3 + q];
        v[k * 3 + p] = c * vkp - s * vkq;
        v[k * 3 + q] = s * vkp + c * vkq;
      }
    }
  }
  const order = [0, 1, 2].sort((x, y) => m[y * 4] - m[x * 4]);
  const vectors = new Float64Array(9);
  order.forEach((col, k) => { for (let r = 0; r < 3; r++) vectors[r * 3 + k] = v[r * 3 + col]; });
  return { values: order.map((k) => m[k * 4]), vectors };
}

/** The rotation nearest to `a` (face.nearest_rotation: U diag(1, 1, det) V^T of its SVD). */
export function nearestRotation(a: M3): M3 {
  const ata = new Float64Array(9);
  for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) ata[r * 3 + c] = a[r] * a[c] + a[3 + r] * a[3 + c] + a[6 + r] * a[6 + c];
  const { values, vectors: v } = symmetricEigen(ata);
  if (!(values[1] > 1e-18)) throw new BvhError("The head's rotation cannot be calibrated against the torso (the torso is degenerate)");
  const col = (k: number): V3 => [v[k], v[3 + k], v[6 + k]];
  const v0 = col(0);
  const v1 = col(1);
  const v2 = cross(v0, v1); // V made a rotation; then U = [A v0 / s0, A v1 / s1, u0 x u1] gives R = U V^T
  const u0 = unit(apply(a, v0));
  const u1 = unit(apply(a, v1));
  const u2 = cross(u0, u1);
  const o = new Float64Array(9);
  for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) o[r * 3 + c] = u0[r] * v0[c] + u1[r] * v1[c] + u2[r] * v2[c];
  return o;
}

function resample(x: V3[][], fpsIn: number, fpsOut: number, maxFrames: number): V3[][] {
  const T = x.length;
  if (Math.abs(fpsIn - fpsOut) < 1e-6 || T < 2) return x;
  const n = Math.floor((T - 1) * fpsOut / fpsIn + 1e-3) + 1;
  if (n > maxFrames) throw new BvhError(`The clip is ${n} frames at ${fpsOut} fps; at most ${maxFrames} are accepted`);
  const out: V3[][] = [];
  for (let k = 0; k < n; k++) {
    const src = k * (fpsIn / fpsOut);
    const i0 = Math.min(Math.floor(src), T - 1);
    const i1 = Math.min(i0 + 1, T - 1);
    const w = src - i0;
    out.push(x[i0].map((a, j) => { const b = x[i1][j]; return [(1 - w) * a[0] + w * b[0], (1 - w) * a[1] + w * b[1], (1 - w) * a[2] + w * b[2]]; }));
  }
  return out;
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
  if (Math.floor((bvh.frameCount - 1) * fps / sourceFps + 1e-3) + 1 > maxFrames) {
    throw new BvhError(`The clip is ${bvh.frameCount} frames at ${sourceFps.toFixed(3)} fps, more than ${maxFrames} at ${fps} fps`);
  }
  let chosen;
  try {
    chosen = chooseRigMap(bvh.skeleton.names, bvh.skeleton.endSite, rigMaps);
  } catch (err) {
    if (err instanceof RigMapError) throw new BvhError(err.message);
    throw err;
  }
  const { rig, found } = chosen;
  const { pos, rot } = forwardKinematics(bvh);
  const a = Float64Array.from(UP_TO_Y[rig.up]);
  const at = (key: string) => found.get(key)!;
  const world = pos.map((frame) => frame.map((p) => apply(a, p)));
  const joints: V3[][] = world.map((w) => {
    const j: V3[] = Array.from({ length: JOINT_COUNT }, () => [0, 0, 0] as V3);
    for (const key of ['neck', 'right_shoulder', 'right_elbow', 'right_wrist', 'left_shoulder', 'left_elbow', 'left_wrist',
      'right_hip', 'right_knee', 'right_ankle', 'left_hip', 'left_knee', 'left_ankle']) j[jointIndex(key)] = w[at(key)];
    return j;
  });
  const head = world.map((w) => w[at('head')]);
  const height = bodyHeight(joints, head);
  if (!(height > 1e-9) || !Number.isFinite(height)) throw new BvhError(`The body height is ${height}: the mapped joints do not span a body`);
  // head frame calibrated once per clip: the mean rotation taking the head's axes to the torso's (face.py)
  const headRot = rot.map((r) => matmul(a, r[at('head')]));
  const torso = joints.map(bodyFrame);
  const sum = new Float64Array(9);
  headRot.forEach((h, t) => {
    for (let i = 0; i < 3; i++) for (let k = 0; k < 3; k++) {
      sum[i * 3 + k] += h[i] * torso[t][k] + h[3 + i] * torso[t][3 + k] + h[6 + i] * torso[t][6 + k];
    }
  });
  const calib = nearestRotation(sum.map((v) => v / headRot.length));
  const offsets = rig.faceOffsets ?? (faceConfig.face_offsets as Record<string, number[]>);
  joints.forEach((j, t) => {
    const frame = matmul(headRot[t], calib);
    for (const key of FACE_KEYS) {
      const idx = found.get(key);
      j[jointIndex(key)] = idx !== undefined ? world[t][idx] : add(head[t], scale(apply(frame, offsets[key] as V3), height));
    }
  });
  // camera on the subject's front in the first frame, right side on image left (project.py, yaw 0)
  const j0 = joints[0];
  const side = add(sub(j0[J.rShoulder], j0[J.lShoulder]), sub(j0[J.rHip], j0[J.lHip]));
  side[1] = 0;
  if (norm(side) < 1e-9) throw new BvhError("Cannot find the subject's front: shoulders and hips are vertical in the first frame");
  const right = scale(side, 1 / norm(side));
  const front = cross([0, 1, 0], right);
  const imageX = cross([0, 1, 0], front);
  const out = resample(joints, sourceFps, fps, maxFrames);
  const origin = mid(out[0][J.rHip], out[0][J.lHip]);
  const frames = new Float32Array(out.length * VALUES_PER_FRAME);
  out.forEach((j, t) => j.forEach((p, k) => {
    const rel = scale(sub(p, origin), 1 / height);
    frames[t * VALUES_PER_FRAME + k * 2] = dot(rel, imageX);
    frames[t * VALUES_PER_FRAME + k * 2 + 1] = -rel[1];
  }));
  if (!frames.every(Number.isFinite)) throw new BvhError("The motion's coordinates are not finite (the file's numbers overflow)");
  return { frames, frameCount: out.length, fps, rig: rig.name, sourceFps, sourceFrames: bvh.frameCount };
}
