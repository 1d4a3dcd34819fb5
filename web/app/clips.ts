// Optional real dataset clips (public/data/clips.json, written by the data scripts) to play beside output.
import { motionFromNested, type Motion } from './motion';

export interface Clip { id: string; caption: string; content?: string; style?: string; fps: number; frames: (number | null)[][][] }

export async function loadClips(): Promise<Clip[]> {
  const url = new URL(`${import.meta.env.BASE_URL}data/clips.json`, window.location.origin).href;
  const response = await fetch(url);
  // The file is optional; a dev server's HTML fallback for a missing file counts as absent.
  if (!response.ok || !(response.headers.get('content-type') ?? '').includes('json')) return [];
  const clips = (await response.json()) as Clip[];
  return Array.isArray(clips) ? clips.filter((c) => typeof c?.id === 'string' && Array.isArray(c.frames)) : [];
}

export function clipMotion(clip: Clip): Motion {
  return motionFromNested(clip.frames, clip.fps);
}
