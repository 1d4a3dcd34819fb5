// Renders one COCO-18 frame OpenPose-style: black background, coloured limbs, coloured joint dots.
import { JOINT_COLORS, JOINT_COUNT, LIMB_COLORS, LIMBS, VALUES_PER_FRAME, rgbCss } from '../contracts/skeleton';
import { toCanvas, type Transform } from './fit';
import type { Motion } from './motion';

export interface DrawStyle { limbWidth: number; jointRadius: number; limbAlpha: number }

export function drawFrame(ctx: CanvasRenderingContext2D, motion: Motion, frame: number, t: Transform | null, style: DrawStyle): void {
  const { width, height } = ctx.canvas;
  ctx.fillStyle = '#000';
  ctx.fillRect(0, 0, width, height);
  if (!t || frame < 0 || frame >= motion.frameCount) return;
  const base = frame * VALUES_PER_FRAME;
  const points: ([number, number] | null)[] = [];
  for (let j = 0; j < JOINT_COUNT; j++) {
    const x = motion.frames[base + j * 2], y = motion.frames[base + j * 2 + 1];
    points.push(Number.isFinite(x) && Number.isFinite(y) ? toCanvas(t, x, y) : null);
  }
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
