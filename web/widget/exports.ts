// The element's export(format, options): the app's export formats (web/export/*), returned as a File.
import type { Motion } from '../app/motion';
import { PRESETS, frameMotion, type Framing } from '../export/framing';
import { comfyUiFile, controlNetFiles, openPoseFiles } from '../export/keypoints';
import { motionDocument, type Provenance } from '../export/motionJson';
import { zipFiles } from '../export/zip';
import { CONTROLNET_STYLE, type PoseMapStyle } from '../render/poseMap';

export const EXPORT_FORMATS = ['motion-json', 'openpose', 'controlnet', 'comfyui', 'png-frames', 'mp4', 'webm'] as const;
export type ExportFormat = (typeof EXPORT_FORMATS)[number];

export interface ExportOptions extends Partial<Framing>, Partial<PoseMapStyle> {
  /** A framing preset id of web/export/framing.ts (default "controlnet-512"); the other fields override it. */
  preset?: string;
  /** File name stem; default "motionscribe-<seed>". */
  name?: string;
  onProgress?: (done: number, total: number) => void;
}

export interface ExportSource { motion: Motion; seed: number; provenance?: Provenance; units?: string; caption?: string }

/** The preset's framing and pose-map style with the options' fields over them. */
export function exportFraming(options: ExportOptions): { framing: Framing; style: PoseMapStyle; presetId: string } {
  const presetId = options.preset ?? 'controlnet-512';
  const preset = PRESETS[presetId];
  if (!preset) throw new Error(`export: there is no preset "${presetId}" (there are ${Object.keys(PRESETS).join(', ')})`);
  const pick = <T extends object>(base: T): T => {
    const out = { ...base } as Record<string, unknown>;
    for (const key of Object.keys(base)) if ((options as Record<string, unknown>)[key] !== undefined) out[key] = (options as Record<string, unknown>)[key];
    return out as T;
  };
  const framing = pick<Framing>({ ...preset.framing, frames: preset.framing.frames });
  const style = pick<PoseMapStyle>({ ...CONTROLNET_STYLE, ...preset.style });
  for (const key of ['width', 'height', 'fps', 'scale'] as const) {
    if (!(Number.isFinite(framing[key]) && framing[key] > 0)) throw new Error(`export: ${key} must be a number above 0, got ${framing[key]}`);
  }
  return { framing, style, presetId };
}

export async function exportMotion(source: ExportSource, format: string, options: ExportOptions = {}): Promise<File> {
  if (!(EXPORT_FORMATS as readonly string[]).includes(format)) {
    throw new Error(`export: unknown format "${format}" (use ${EXPORT_FORMATS.join(', ')})`);
  }
  const name = options.name ?? `motionscribe-${source.seed}`;
  if (format === 'motion-json') {
    const doc = motionDocument(source.motion, { units: source.units, caption: source.caption, provenance: source.provenance });
    return new File([JSON.stringify(doc)], `${name}.motion.json`, { type: 'application/json' });
  }
  const { framing, style, presetId } = exportFraming(options);
  const framed = frameMotion(source.motion, framing);
  const stem = `${name}_${presetId}_${framing.width}x${framing.height}`;
  const zip = (bytes: Uint8Array, suffix: string) => new File([bytes as Uint8Array<ArrayBuffer>], `${stem}_${suffix}.zip`, { type: 'application/zip' });
  switch (format as Exclude<ExportFormat, 'motion-json'>) {
    case 'openpose': return zip(zipFiles(openPoseFiles(framed, name)), 'openpose');
    case 'controlnet': return zip(zipFiles(controlNetFiles(framed, name)), 'controlnet');
    case 'comfyui': {
      const file = comfyUiFile(framed, `${stem}_pose_keypoint`);
      return new File([file.text], file.name, { type: 'application/json' });
    }
    case 'png-frames': {
      const { pngFramesZip } = await import('../export/pngFrames');
      return zip(await pngFramesZip(framed, style, stem, options.onProgress), 'frames');
    }
    case 'mp4':
    case 'webm': {
      const { VIDEO_KINDS, encodePoseVideo, videoUnsupportedReason } = await import('../export/video');
      const why = await videoUnsupportedReason(format as 'mp4' | 'webm', framing.width, framing.height, framing.fps);
      if (why) throw new Error(`export: ${VIDEO_KINDS[format as 'mp4' | 'webm'].label} is off: ${why}`);
      const bytes = await encodePoseVideo(framed, style, format as 'mp4' | 'webm', options.onProgress);
      return new File([bytes], `${stem}.${format}`, { type: VIDEO_KINDS[format as 'mp4' | 'webm'].mime });
    }
  }
}
