// The COCO-18 layout, read straight from the shared contract so Python and TypeScript cannot drift.
import coco18 from '../../contracts/coco18.json';

export type Rgb = readonly [number, number, number];

export const JOINT_NAMES: readonly string[] = coco18.joints;
export const JOINT_COUNT = coco18.joints.length;
/** Numbers per frame of a flat [T, 18, 2] motion: x and y of every joint. */
export const VALUES_PER_FRAME = JOINT_COUNT * 2;
export const LIMBS: readonly (readonly [number, number])[] = coco18.limbs.map(([a, b]) => [a, b] as const);
export const JOINT_COLORS: readonly Rgb[] = coco18.colors.map(([r, g, b]) => [r, g, b] as const);
/** Limb i is drawn in colors[i] (ControlNet's draw_bodypose, see coco18.json colors_note). */
export const LIMB_COLORS: readonly Rgb[] = JOINT_COLORS.slice(0, LIMBS.length);
export const MIRROR: readonly number[] = coco18.mirror;

export function jointIndex(name: string): number {
  const i = JOINT_NAMES.indexOf(name);
  if (i < 0) throw new Error(`Unknown COCO-18 joint "${name}"`);
  return i;
}

export function rgbCss([r, g, b]: Rgb, alpha = 1): string {
  return alpha === 1 ? `rgb(${r}, ${g}, ${b})` : `rgba(${r}, ${g}, ${b}, ${alpha})`;
}
