// Pose-map videos through WebCodecs, muxed by mediabunny (loaded only when an export runs).
import type { PoseMapStyle } from '../render/poseMap';
import type { FramedMotion } from './framing';
import { nextTask, poseCanvas } from './poseFrames';

export type VideoKind = 'mp4' | 'webm';
export const VIDEO_KINDS: Record<VideoKind, { label: string; codec: 'avc' | 'vp9'; codecName: string; mime: string }> = {
  mp4: { label: 'MP4 (H.264)', codec: 'avc', codecName: 'H.264', mime: 'video/mp4' },
  webm: { label: 'WebM (VP9)', codec: 'vp9', codecName: 'VP9', mime: 'video/webm' },
};

/** null when this browser can encode `kind` at this size, otherwise why not (shown next to the button). */
export async function videoUnsupportedReason(kind: VideoKind, width: number, height: number, fps: number): Promise<string | null> {
  if (typeof VideoEncoder === 'undefined') return 'this browser has no WebCodecs video encoder (it needs https or localhost)';
  if (kind === 'mp4' && (width % 2 || height % 2)) return 'H.264 needs an even width and height';
  const { canEncodeVideo, QUALITY_VERY_HIGH } = await import('mediabunny');
  const ok = await canEncodeVideo(VIDEO_KINDS[kind].codec, { width, height, frameRate: fps, quality: QUALITY_VERY_HIGH }).catch(() => false);
  return ok ? null : `this browser cannot encode ${VIDEO_KINDS[kind].codecName} at ${width}x${height}`;
}

export async function encodePoseVideo(framed: FramedMotion, style: PoseMapStyle, kind: VideoKind, onProgress?: (done: number, total: number) => void): Promise<Uint8Array<ArrayBuffer>> {
  const { BufferTarget, CanvasSource, Mp4OutputFormat, Output, QUALITY_VERY_HIGH, WebMOutputFormat } = await import('mediabunny');
  const target = new BufferTarget();
  const output = new Output({ format: kind === 'mp4' ? new Mp4OutputFormat({ fastStart: 'in-memory' }) : new WebMOutputFormat(), target });
  const { canvas, draw } = poseCanvas(framed, style);
  // Every frame a key frame would bloat the file; one a second keeps seeking in editors cheap. Very high quality
  // (a pose map is mostly black, so the files stay small: about 90 KB for 81 frames at 480x832): VP9 at high lost
  // more of the limbs' colour (e2e/pose-export.spec.ts); what is left is 4:2:0 chroma on the limbs' edges.
  const source = new CanvasSource(canvas, { codec: VIDEO_KINDS[kind].codec, quality: QUALITY_VERY_HIGH, keyFrameInterval: 1 });
  output.addVideoTrack(source, { frameRate: framed.fps });
  await output.start();
  try {
    for (let k = 0; k < framed.frameCount; k++) {
      draw(k);
      await source.add(k / framed.fps, 1 / framed.fps);
      onProgress?.(k + 1, framed.frameCount);
      if (k % 8 === 7) await nextTask();
    }
    source.close();
    await output.finalize();
  } catch (err) {
    await output.cancel(); // frees the encoder
    throw err;
  }
  if (!target.buffer) throw new Error('The video encoder produced no file');
  return new Uint8Array(target.buffer);
}
