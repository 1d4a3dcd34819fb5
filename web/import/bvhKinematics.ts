// The 3D math of the BVH import: forward kinematics (bvh.py), the nearest rotation (face.py) and small
// vector helpers, on flat row-major 3x3 blocks.
import { AXES, BvhError, type Bvh } from './bvhParse';

// 3x3 matrices: row-major, applied to column vectors. The per-frame work runs on flat Float64Arrays with no
// allocation per joint, so a long capture converts in seconds.
export type M3 = Float64Array;
export type V3 = [number, number, number];

/** o = a @ b for 3x3 blocks at offsets (o must not alias a or b). */
export function matmulInto(o: Float64Array, oi: number, a: Float64Array, ai: number, b: Float64Array, bi: number): void {
  for (let r = 0; r < 3; r++) {
    for (let c = 0; c < 3; c++) {
      o[oi + r * 3 + c] = a[ai + r * 3] * b[bi + c] + a[ai + r * 3 + 1] * b[bi + 3 + c] + a[ai + r * 3 + 2] * b[bi + 6 + c];
    }
  }
}

export const apply = (a: ArrayLike<number>, v: ArrayLike<number>, ai = 0): V3 => [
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

export const sub = (a: V3, b: V3): V3 => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
export const add = (a: V3, b: V3): V3 => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
export const scale = (a: V3, k: number): V3 => [a[0] * k, a[1] * k, a[2] * k];
export const dot = (a: V3, b: V3): number => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
export const norm = (a: V3): number => Math.sqrt(dot(a, a));
export const cross = (a: V3, b: V3): V3 => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
export const unit = (a: V3): V3 => scale(a, 1 / Math.max(norm(a), 1e-9));
export const mid = (a: V3, b: V3): V3 => scale(add(a, b), 0.5);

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
