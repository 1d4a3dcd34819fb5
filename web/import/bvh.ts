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
/** Source frames read at most (about 28 minutes at 120 fps): the importer holds a few numbers per frame and joint. */
export const MAX_SOURCE_FRAMES = 200_000;
/** The Python reader's limits (export/motionscribe/data/bvh.py, held equal by tests/web/bvh.test.ts): numbers
 * beyond ±1e9 overflow forward kinematics, and a frame time outside 0.1 ms to 60 s is no capture. */
export const MAX_MAGNITUDE = 1e9;
export const MIN_FRAME_TIME = 1e-4;
export const MAX_FRAME_TIME = 60;
const NUMBER = /^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/;

function number(token: string | undefined, what: string): number {
  if (token === undefined) throw new BvhError(`HIERARCHY ends early (in ${what})`);
  if (!NUMBER.test(token)) throw new BvhError(`${what}: ${JSON.stringify(token.slice(0, 40))} is not a number`);
  const v = Number(token);
  if (!(Math.abs(v) <= MAX_MAGNITUDE)) throw new BvhError(`${what}: ${token.slice(0, 40)} is beyond ±${MAX_MAGNITUDE.toExponential()}`);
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
  if (!(frameTime >= MIN_FRAME_TIME && frameTime <= MAX_FRAME_TIME)) {
    throw new BvhError(`Bad Frame Time ${m[2].slice(0, 20)}: seconds per frame must be ${MIN_FRAME_TIME} to ${MAX_FRAME_TIME}`);
  }
  if (frameCount < 1) throw new BvhError('MOTION has no frames');
  if (frameCount > MAX_SOURCE_FRAMES) throw new BvhError(`MOTION has ${m[1].slice(0, 12)} frames; at most ${MAX_SOURCE_FRAMES} are read`);
  const channelCount = sk.channels.reduce((s, c) => s + c.length, 0);
  const need = frameCount * channelCount;
  const values = new Float64Array(need);
  const word = /\S+/g;
  word.lastIndex = m.index + m[0].length;
  for (let k = 0; k < need; k++) {
    const w = word.exec(motionText);
    if (!w) throw new BvhError(`MOTION has ${k} values, expected ${frameCount} frames x ${channelCount} channels`);
    values[k] = number(w[0], `MOTION frame ${Math.floor(k / channelCount)}`);
  }
  return { skeleton: sk, values, frameCount, channelCount, frameTime };
}

// 3x3 matrices: row-major, applied to column vectors. The per-frame work runs on flat Float64Arrays with no
// allocation per joint, so a long capture converts in seconds.
type M3 = Float64Array;
type V3 = [number, number, number];

/** o = a @ b for 3x3 blocks at offsets (o must not alias a or b). */
function matmulInto(o: Float64Array, oi: number, a: Float64Array, ai: number, b: Float64Array, bi: number): void {
  for (let r = 0; r < 3; r++) {
    for (let c = 0; c < 3; c++) {
      o[oi + r * 3 + c] = a[ai + r * 3] * b[bi + c] + a[ai + r * 3 + 1] * b[bi + 3 + c] + a[ai + r * 3 + 2] * b[bi + 6 + c];
    }
  }
}

const apply = (a: ArrayLike<number>, v: ArrayLike<number>, ai = 0): V3 => [
  a[ai] * v[0] + a[ai + 1] * v[1] + a[ai + 2] * v[2], a[ai + 3] * v[0] + a[ai + 4] * v[1] + a[ai + 5] * v[2],
  a[ai + 6] * v[0] + a[ai + 7] * v[1] + a[ai + 8] * v[2],
];
const IDENTITY = (): M3 => Float64Array.from([1, 0, 0, 0, 1, 0, 0, 0, 1]);

/** Writes the rotation about one axis (right-handed, degrees) into `o` (bvh.axis_rotation). */
function axisRotationInto(o: Float64Array, axis: number, degrees: number): void {
  const a = (degrees * Math.PI) / 180;
  const c = Math.cos(a);
  const s = Math.sin(a);
  const [i, j] = AXIS_PLANES[axis];
  o.fill(0);
  o[axis * 4] = 1;
  o[i * 4] = c;
  o[j * 4] = c;
  o[i * 3 + j] = -s;
  o[j * 3 + i] = s;
}
const AXIS_PLANES = [[1, 2], [2, 0], [0, 1]] as const;

/** Forward kinematics (bvh.py: channels multiply in file order, a position channel replaces the offset on its
 * axis) keeping the world positions of the joints in `keep` [T, K, 3] and the world rotation of `rotOf` [T, 9]. */
export function forwardKinematics(bvh: Bvh, keep: readonly number[], rotOf: number): { pos: Float64Array; rot: Float64Array } {
  const { skeleton: sk, values, frameCount: T, channelCount: C } = bvh;
  const nJ = sk.names.length;
  const starts: number[] = [];
  sk.channels.reduce((s, c) => (starts.push(s), s + c.length), 0);
  const kinds = sk.channels.map((cs) => cs.map((c) => ({ axis: AXES[c[0]], position: c.endsWith('position') })));
  const worldRot = new Float64Array(nJ * 9);
  const worldPos = new Float64Array(nJ * 3);
  const local = new Float64Array(9);
  const step = new Float64Array(9);
  const tmp = new Float64Array(9);
  const pos = new Float64Array(T * keep.length * 3);
  const rot = new Float64Array(T * 9);
  for (let t = 0; t < T; t++) {
    for (let j = 0; j < nJ; j++) {
      local.set(IDENTITY_9);
      const tr: V3 = [sk.offsets[j][0], sk.offsets[j][1], sk.offsets[j][2]];
      const ks = kinds[j];
      for (let k = 0; k < ks.length; k++) {
        const v = values[t * C + starts[j] + k];
        if (ks[k].position) {
          tr[ks[k].axis] = v;
        } else {
          axisRotationInto(step, ks[k].axis, v);
          matmulInto(tmp, 0, local, 0, step, 0);
          local.set(tmp);
        }
      }
      const p = sk.parents[j];
      if (p < 0) {
        worldRot.set(local, j * 9);
        worldPos.set(tr, j * 3);
      } else {
        const off = apply(worldRot, tr, p * 9);
        matmulInto(worldRot, j * 9, worldRot, p * 9, local, 0);
        worldPos[j * 3] = worldPos[p * 3] + off[0];
        worldPos[j * 3 + 1] = worldPos[p * 3 + 1] + off[1];
        worldPos[j * 3 + 2] = worldPos[p * 3 + 2] + off[2];
      }
    }
    keep.forEach((j, k) => pos.set(worldPos.subarray(j * 3, j * 3 + 3), (t * keep.length + k) * 3));
    rot.set(worldRot.subarray(rotOf * 9, rotOf * 9 + 9), t * 9);
  }
  return { pos, rot };
}
const IDENTITY_9 = IDENTITY();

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
