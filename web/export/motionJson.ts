// Our own motion file (contracts/motion.schema.json): frames in motion units plus the provenance that
// reproduces them (prompt, generator, seed, every sampling setting, bundle). motionFile.ts reads it back.
import { JOINT_COUNT, VALUES_PER_FRAME } from '../contracts/skeleton';
import type { Motion } from '../app/motion';

export const MOTION_FORMAT = 'motionscribe.motion';

export interface Provenance {
  source: 'generated' | 'imported';
  created: string;
  app?: string;
  imported_from?: string;
  prompt?: string;
  generator?: { id: string; title?: string; kind?: 'autoregressive' | 'masked' };
  seed?: number;
  /** A style-menu style and, for a single prompt, the text the generator read instead of it. */
  style?: { id: string; conditioning?: string };
  duration?: 'auto' | number;
  token_count?: number;
  sampling?: { temperature: number; top_k: number; top_p: number; guidance_scale: number; steps?: number };
  bundle?: { id: string; title: string; code_version?: string; created?: string };
  /** A chained or composed generation: each segment's prompts, duration, seeds and frames, and the seams. */
  chain?: ChainProvenance;
  /** Edits made after the generation (or the import), in order: what the motion's tokens went through. */
  edits?: EditProvenance[];
}

export interface EditProvenance {
  /** encode: an imported motion as tokens; resample: a span x parts; resample_from: all steps from start_step; continue: new steps at the end. */
  kind: 'encode' | 'resample' | 'resample_from' | 'continue';
  /** Time steps of the token map after the edit. */
  token_count: number;
  tokenizer?: string;
  prompt?: string;
  seed?: number;
  start_step?: number;
  end_step?: number;
  parts?: string[];
}

export interface ChainProvenance {
  segments: {
    prompt: string; duration: 'auto' | number; seed: number; start_frame: number; end_frame: number;
    part?: { prompt: string; parts: string[]; seed: number };
  }[];
  seams: { start_frame: number; end_frame: number; seed: number }[];
}

export interface MotionDocument {
  format: typeof MOTION_FORMAT;
  format_version: 1;
  fps: number;
  y_axis: 'down' | 'up';
  units?: string;
  caption?: string;
  frames: ([number, number] | null)[][];
  provenance?: Provenance;
}

/** 9 significant digits give back the exact float32 on reading (Math.fround of the parsed double). */
const f32 = (v: number) => Number(v.toPrecision(9));

export function motionDocument(motion: Motion, extra: { units?: string; caption?: string; provenance?: Provenance } = {}): MotionDocument {
  const frames: ([number, number] | null)[][] = [];
  for (let t = 0; t < motion.frameCount; t++) {
    const joints: ([number, number] | null)[] = [];
    for (let j = 0; j < JOINT_COUNT; j++) {
      const x = motion.frames[t * VALUES_PER_FRAME + j * 2], y = motion.frames[t * VALUES_PER_FRAME + j * 2 + 1];
      joints.push(Number.isFinite(x) && Number.isFinite(y) ? [f32(x), f32(y)] : null);
    }
    frames.push(joints);
  }
  return {
    format: MOTION_FORMAT, format_version: 1, fps: motion.fps, y_axis: motion.yAxis,
    ...(extra.units !== undefined && { units: extra.units }),
    ...(extra.caption !== undefined && { caption: extra.caption }),
    frames,
    ...(extra.provenance && { provenance: extra.provenance }),
  };
}
