// Framing a motion for export: canvas size, frame rate, where the body sits, whether it travels.
// Pure: a Motion in, canvas-pixel keypoints out; renderers and keypoint writers both start from here.
import { JOINT_COUNT, VALUES_PER_FRAME, jointIndex } from '../contracts/skeleton';
import type { Motion } from '../app/motion';
import type { PoseMapStyle } from '../render/poseMap';

export interface Framing {
  width: number;
  height: number;
  fps: number;
  /** Fraction of the canvas's shorter side left free on every side. */
  margin: number;
  /** 'center': the motion's box in the middle; 'ground': centred across, its lowest point on the ground line (the bottom margin). */
  anchor: 'center' | 'ground';
  /** false: the root (mid-hip) keeps its first-frame x, so a walk stays in place; vertical motion (jumps) is kept. */
  keepTravel: boolean;
  scale: number /* 1 = fit the whole motion inside the margins */;
  /** Exact output length: cut, or hold the last pose. Unset: the motion's own duration at `fps`. */
  frames?: number;
}

export interface FramedMotion {
  width: number; height: number; fps: number; frameCount: number;
  /** [frameCount, 18, 2] canvas pixels, x right, y down */
  points: Float32Array;
  /** [frameCount, 18]: 1 where the joint is present and inside the canvas */
  visible: Uint8Array;
}

const BASE: Omit<Framing, 'width' | 'height' | 'fps'> = { margin: 0.08, anchor: 'ground', keepTravel: true, scale: 1 };
const preset = (label: string, width: number, height: number, fps: number, frames?: number, style?: Partial<PoseMapStyle>) =>
  ({ label, framing: { ...BASE, width, height, fps, ...(frames ? { frames } : {}) }, ...(frames ? { frames } : {}), ...(style ? { style } : {}) });

/** Sizes and rates as each tool's code and docs use them (docs/pose-export.md); width x height. */
export const PRESETS: Record<string, { label: string; framing: Framing; frames?: number; /** how that tool's own pose frames are drawn */ style?: Partial<PoseMapStyle> }> = {
  'controlnet-512': preset('ControlNet 512x512', 512, 512, 20),
  'controlnet-768x512': preset('ControlNet 768x512', 768, 512, 20),
  animatediff: preset('AnimateDiff 512x512, 8 fps', 512, 512, 8),
  mimicmotion: preset('MimicMotion 576x1024, 15 fps', 576, 1024, 15),
  'animate-anyone': preset('Moore-AnimateAnyone 512x784', 512, 784, 20),
  // run_align_pose.py draws at H=768, W=512 and saves with cv2.imwrite, so its frames have red and blue swapped.
  unianimate: preset('UniAnimate 512x768 (BGR)', 512, 768, 20, undefined, { channels: 'bgr' }),
  // VACE's pose annotator reverses its drawing's channels ([..., ::-1]) before imageio writes the video.
  'wan-480': preset('Wan/VACE 480x832, 16 fps, 81 frames (BGR)', 480, 832, 16, 81, { channels: 'bgr' }),
  'wan-720': preset('Wan/VACE 720x1280, 16 fps, 81 frames (BGR)', 720, 1280, 16, 81, { channels: 'bgr' }),
};

const R_HIP = jointIndex('right_hip');
const L_HIP = jointIndex('left_hip');
const NECK = jointIndex('neck');

/** Frames resampled to `fps` by linear interpolation in time: frame k sits at k / fps seconds. */
export function resample(frames: Float32Array, frameCount: number, fromFps: number, toFps: number, count?: number): Float32Array {
  const duration = frameCount > 1 ? (frameCount - 1) / fromFps : 0;
  const n = count ?? Math.floor(duration * toFps + 1e-9) + 1;
  const out = new Float32Array(n * VALUES_PER_FRAME);
  for (let k = 0; k < n; k++) {
    const src = Math.min((k / toFps) * fromFps, frameCount - 1);
    const a = Math.floor(src), b = Math.min(a + 1, frameCount - 1), f = src - a;
    for (let v = 0; v < VALUES_PER_FRAME; v++) {
      const va = frames[a * VALUES_PER_FRAME + v], vb = frames[b * VALUES_PER_FRAME + v];
      // A joint missing on one side takes the nearer sample (NaN if that one is missing).
      out[k * VALUES_PER_FRAME + v] = Number.isFinite(va) && Number.isFinite(vb) ? va + (vb - va) * f : f < 0.5 ? va : vb;
    }
  }
  return out;
}

function rootX(frames: Float32Array, t: number): number {
  const base = t * VALUES_PER_FRAME;
  const r = frames[base + R_HIP * 2], l = frames[base + L_HIP * 2];
  if (Number.isFinite(r) && Number.isFinite(l)) return (r + l) / 2;
  if (Number.isFinite(r)) return r;
  if (Number.isFinite(l)) return l;
  return frames[base + NECK * 2];
}

/** Removes the root's horizontal travel in place: every frame shifted so its root sits at the first known root x. */
function removeTravel(frames: Float32Array, frameCount: number): void {
  let origin = NaN;
  for (let t = 0; t < frameCount && !Number.isFinite(origin); t++) origin = rootX(frames, t);
  if (!Number.isFinite(origin)) return;
  let last = origin;
  for (let t = 0; t < frameCount; t++) {
    const x = rootX(frames, t);
    if (Number.isFinite(x)) last = x;
    const dx = last - origin;
    for (let j = 0; j < JOINT_COUNT; j++) frames[t * VALUES_PER_FRAME + j * 2] -= dx;
  }
}

export function frameMotion(motion: Motion, framing: Framing): FramedMotion {
  const { width, height, fps } = framing;
  if (!(width > 0 && height > 0 && fps > 0)) throw new Error(`Bad framing ${width}x${height} at ${fps} fps`);
  const frames = resample(motion.frames, motion.frameCount, motion.fps, fps, framing.frames);
  const frameCount = frames.length / VALUES_PER_FRAME;
  if (motion.yAxis === 'up') for (let i = 1; i < frames.length; i += 2) frames[i] = -frames[i];
  if (!framing.keepTravel) removeTravel(frames, frameCount);

  let minX = Infinity, minY = Infinity, maxX = -Infinity, maxY = -Infinity;
  for (let i = 0; i < frames.length; i += 2) {
    const x = frames[i], y = frames[i + 1];
    if (!Number.isFinite(x) || !Number.isFinite(y)) continue;
    minX = Math.min(minX, x); maxX = Math.max(maxX, x);
    minY = Math.min(minY, y); maxY = Math.max(maxY, y);
  }
  const points = new Float32Array(frames.length).fill(NaN);
  const visible = new Uint8Array(frameCount * JOINT_COUNT);
  if (minX === Infinity) return { width, height, fps, frameCount, points, visible };

  const m = framing.margin * Math.min(width, height);
  const boxW = Math.max(maxX - minX, 1e-6), boxH = Math.max(maxY - minY, 1e-6);
  const s = Math.min((width - 2 * m) / boxW, (height - 2 * m) / boxH) * framing.scale;
  const cx = (minX + maxX) / 2, cy = (minY + maxY) / 2;
  const ox = width / 2 - cx * s;
  const oy = framing.anchor === 'ground' ? height - m - maxY * s : height / 2 - cy * s;
  for (let i = 0; i < frames.length; i += 2) {
    const x = frames[i], y = frames[i + 1];
    if (!Number.isFinite(x) || !Number.isFinite(y)) continue;
    const px = ox + x * s, py = oy + y * s;
    points[i] = px;
    points[i + 1] = py;
    if (px >= 0 && px < width && py >= 0 && py < height) visible[i / 2] = 1;
  }
  return { width, height, fps, frameCount, points, visible };
}
