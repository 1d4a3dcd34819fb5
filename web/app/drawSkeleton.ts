// Renders one COCO-18 frame OpenPose-style: black background, coloured limbs, coloured joint dots; optionally
// an onion-skin trail of earlier frames (faded, behind) and the joints' names.
import { JOINT_COLORS, JOINT_COUNT, JOINT_NAMES, LIMB_COLORS, LIMBS, VALUES_PER_FRAME, rgbCss } from '../contracts/skeleton';
import { toCanvas, type Transform } from './fit';
import type { Motion } from './motion';

export interface DrawStyle { limbWidth: number; jointRadius: number; limbAlpha: number }

/** The player's style for a drawing `pixels` across: limbs and joints in proportion (4 px at 400 px). */
export function playerStyle(pixels: number): DrawStyle {
  return { limbWidth: (4 * pixels) / 400, jointRadius: (4 * pixels) / 400, limbAlpha: 0.75 };
}

export interface TrailFrame { frame: number; alpha: number }

export interface DrawOptions {
  /** Earlier frames drawn faded behind the current one, oldest first (see onionFrames). */
  trail?: readonly TrailFrame[];
  /** Write each joint's COCO-18 name beside it, at this font size in canvas pixels. */
  labelSize?: number;
}

/**
 * The onion-skin frames behind `frame`: `count` earlier frames `step` apart, oldest (faintest) first. Frames
 * before the first are left out (the trail does not wrap to the end of the motion).
 */
export function onionFrames(frame: number, frameCount: number, count = 4, step = 2, maxAlpha = 0.45): TrailFrame[] {
  const out: TrailFrame[] = [];
  for (let k = count; k >= 1; k--) {
    const f = frame - k * step;
    if (f < 0 || f >= frameCount) continue;
    out.push({ frame: f, alpha: (maxAlpha * (count + 1 - k)) / count });
  }
  return out;
}

function framePoints(motion: Motion, frame: number, t: Transform): ([number, number] | null)[] {
  const base = frame * VALUES_PER_FRAME;
  const points: ([number, number] | null)[] = [];
  for (let j = 0; j < JOINT_COUNT; j++) {
    const x = motion.frames[base + j * 2], y = motion.frames[base + j * 2 + 1];
    points.push(Number.isFinite(x) && Number.isFinite(y) ? toCanvas(t, x, y) : null);
  }
  return points;
}

function drawPose(ctx: CanvasRenderingContext2D, points: ([number, number] | null)[], style: DrawStyle): void {
  ctx.lineCap = 'round';
  ctx.lineWidth = style.limbWidth;
  LIMBS.forEach(([a, b], i) => {
    const pa = points[a], pb = points[b];
    if (!pa || !pb) return;
    ctx.strokeStyle = rgbCss(LIMB_COLORS[i], style.limbAlpha);
    ctx.beginPath();
    ctx.moveTo(pa[0], pa[1]);
    ctx.lineTo(pb[0], pb[1]);
    ctx.stroke();
  });
  points.forEach((p, j) => {
    if (!p) return;
    ctx.fillStyle = rgbCss(JOINT_COLORS[j]);
    ctx.beginPath();
    ctx.arc(p[0], p[1], style.jointRadius, 0, Math.PI * 2);
    ctx.fill();
  });
}

export function drawFrame(
  ctx: CanvasRenderingContext2D, motion: Motion, frame: number, t: Transform | null, style: DrawStyle, options: DrawOptions = {},
): void {
  const { width, height } = ctx.canvas;
  ctx.fillStyle = '#000';
  ctx.fillRect(0, 0, width, height);
  if (!t || frame < 0 || frame >= motion.frameCount) return;
  for (const { frame: f, alpha } of options.trail ?? []) {
    if (f < 0 || f >= motion.frameCount || f === frame) continue;
    ctx.globalAlpha = alpha;
    drawPose(ctx, framePoints(motion, f, t), style);
  }
  ctx.globalAlpha = 1;
  const points = framePoints(motion, frame, t);
  drawPose(ctx, points, style);
  if (options.labelSize) {
    ctx.font = `${options.labelSize}px system-ui, sans-serif`;
    ctx.textBaseline = 'middle';
    ctx.fillStyle = '#fff';
    ctx.strokeStyle = '#000';
    ctx.lineWidth = options.labelSize / 4;
    ctx.lineJoin = 'round';
    // Each name on the outer side of its joint (left of the body's middle: to the left), so names cross fewer limbs.
    const xs = points.filter((p): p is [number, number] => p !== null).map((p) => p[0]);
    const middle = xs.reduce((a, b) => a + b, 0) / Math.max(1, xs.length);
    const gap = style.jointRadius + options.labelSize / 4;
    points.forEach((p, j) => {
      if (!p) return;
      const left = p[0] < middle;
      ctx.textAlign = left ? 'right' : 'left';
      const x = left ? p[0] - gap : p[0] + gap;
      ctx.strokeText(JOINT_NAMES[j], x, p[1]);
      ctx.fillText(JOINT_NAMES[j], x, p[1]);
    });
    ctx.textAlign = 'start';
  }
}
