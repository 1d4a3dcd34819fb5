// A ControlNet OpenPose pose map: controlnet_aux open_pose/util.py draw_bodypose, drawn at 512 px on the
// short side (sides rounded to multiples of 64, as its resize_image does) and resized to the output size.
// Pure: keypoints in, pixels out; the player's pose-map view and every image/video export use this.
import { JOINT_COLORS, JOINT_COUNT, LIMBS, LIMB_COLORS } from '../contracts/skeleton';
import { blankImage, ellipse2Poly, fillCircle, fillConvexPoly, resizeLinear, type Rgb, type RgbImage } from './cvRaster';

export interface PoseMapStyle {
  /** Limb width multiplier (comfyui_controlnet_aux's stick scaling, for SDXL ControlNets); 1 = ControlNet's 4 px. */
  stickScale: number;
  /** 'bgr' swaps red and blue, for pipelines that save OpenCV frames without converting. */
  channels: 'rgb' | 'bgr';
}

export const CONTROLNET_STYLE: PoseMapStyle = { stickScale: 1, channels: 'rgb' };
const STICK_WIDTH = 4;
const JOINT_RADIUS = 4;
const DETECT_RESOLUTION = 512;

/** The canvas draw_bodypose draws on for an output of width x height (controlnet_aux util.resize_image). */
export function drawingSize(width: number, height: number): [number, number] {
  const k = DETECT_RESOLUTION / Math.min(width, height);
  const round64 = (v: number) => Math.max(64, Math.round(v / 64) * 64); // np.round: half to even never arises at these sizes
  return [round64(width * k), round64(height * k)];
}

const dim = (c: Rgb): Rgb => [Math.trunc(c[0] * 0.6), Math.trunc(c[1] * 0.6), Math.trunc(c[2] * 0.6)];

/**
 * draw_bodypose on a black canvas. `points` holds 18 (x, y) in canvas pixels of `img`'s own size
 * scaled from the output size; a non-finite joint is absent (ControlNet's None), as are its limbs.
 */
export function drawBodypose(img: RgbImage, xs: readonly number[], ys: readonly number[], stickScale = 1): void {
  const present = (j: number) => Number.isFinite(xs[j]) && Number.isFinite(ys[j]);
  LIMBS.forEach(([a, b], i) => {
    if (!present(a) || !present(b)) return;
    const mx = (xs[a] + xs[b]) / 2, my = (ys[a] + ys[b]) / 2;
    const length = Math.sqrt((ys[a] - ys[b]) ** 2 + (xs[a] - xs[b]) ** 2);
    const angle = Math.atan2(ys[a] - ys[b], xs[a] - xs[b]) * (180 / Math.PI);
    const poly = ellipse2Poly(Math.trunc(mx), Math.trunc(my), Math.trunc(length / 2), STICK_WIDTH * stickScale, Math.trunc(angle), 0, 360, 1);
    fillConvexPoly(img, poly, dim(LIMB_COLORS[i]));
  });
  for (let j = 0; j < JOINT_COUNT; j++) {
    if (present(j)) fillCircle(img, Math.trunc(xs[j]), Math.trunc(ys[j]), JOINT_RADIUS, JOINT_COLORS[j]);
  }
}

/**
 * One pose map of width x height as RGBA bytes (for ImageData / video frames). `points` is one frame's
 * [18, 2] in output pixels (FramedMotion.points), NaN where a joint is missing.
 */
export function renderPoseMap(points: ArrayLike<number>, width: number, height: number, style: PoseMapStyle = CONTROLNET_STYLE): Uint8ClampedArray<ArrayBuffer> {
  const [dw, dh] = drawingSize(width, height);
  const img = blankImage(dw, dh);
  const xs: number[] = [], ys: number[] = [];
  for (let j = 0; j < JOINT_COUNT; j++) {
    // As controlnet_aux: keypoints normalised to the output, then multiplied by the drawing canvas size.
    xs.push((points[j * 2] / width) * dw);
    ys.push((points[j * 2 + 1] / height) * dh);
  }
  drawBodypose(img, xs, ys, Math.max(1, Math.round(style.stickScale)));
  const out = resizeLinear(img, width, height);
  const rgba = new Uint8ClampedArray(width * height * 4);
  const [r, b] = style.channels === 'bgr' ? [2, 0] : [0, 2];
  for (let i = 0, o = 0; i < out.data.length; i += 3, o += 4) {
    rgba[o] = out.data[i + r];
    rgba[o + 1] = out.data[i + 1];
    rgba[o + 2] = out.data[i + b];
    rgba[o + 3] = 255;
  }
  return rgba;
}
