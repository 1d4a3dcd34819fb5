// The player's pose-map view against committed goldens (tests/fixtures/posemap/). The same PNGs and keypoints
// are what tests/python/test_posemap_controlnet.py redraws with controlnet_aux's draw_bodypose.
// POSEMAP_GOLDENS=1 rewrites the goldens from the app's current output instead of comparing.
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { expect, test } from '@playwright/test';

const DIR = path.join(import.meta.dirname, '../tests/fixtures/posemap');
const CLIP_INDEX = 5;
const FRAMES = [0, 17, 34];
const REWRITE = process.env.POSEMAP_GOLDENS === '1';

test('the pose-map view draws the committed ControlNet goldens', async ({ page }) => {
  const clips = JSON.parse(readFileSync(path.join(import.meta.dirname, '../public/data/clips.json'), 'utf8'));
  const clip = clips[CLIP_INDEX];
  await page.goto('/?models=fixtures');
  await expect(page.getByTestId('status').filter({ hasText: 'Ready' })).toBeVisible();
  await page.getByLabel('Dataset clip to compare').selectOption(clip.id);
  const player = page.getByTestId('clip-player');
  await player.getByRole('button', { name: 'Pause' }).click();
  await player.getByRole('button', { name: 'Pose map' }).click();
  const canvas = player.locator('canvas[data-view="posemap"]');
  await expect(canvas).toBeVisible();

  const golden: { clip: string; width: number; height: number; frames: { frame: number; file: string; points: ([number, number] | null)[] }[] } =
    { clip: clip.id, width: 512, height: 512, frames: [] };
  if (REWRITE) mkdirSync(DIR, { recursive: true });

  for (const k of FRAMES) {
    await player.getByLabel('Frame').fill(String(k));
    await expect(canvas).toHaveAttribute('data-frame', String(k));
    const file = `frame_${String(k).padStart(3, '0')}.png`;
    // The keypoints the view drew (the ControlNet 512 framing of the clip, PoseMapCanvas).
    const flat: (number | null)[] = JSON.parse((await canvas.getAttribute('data-keypoints'))!);
    const points = Array.from({ length: 18 }, (_, j) => (flat[j * 2] === null ? null : [flat[j * 2]!, flat[j * 2 + 1]!] as [number, number]));
    golden.frames.push({ frame: k, file, points });
    if (REWRITE) {
      const png = await canvas.evaluate((el) => (el as HTMLCanvasElement).toDataURL('image/png'));
      writeFileSync(path.join(DIR, file), Buffer.from(png.split(',')[1], 'base64'));
      continue;
    }
    const committed = `data:image/png;base64,${readFileSync(path.join(DIR, file)).toString('base64')}`;
    const diff = await canvas.evaluate(async (el, url) => {
      const c = el as HTMLCanvasElement;
      const now = c.getContext('2d')!.getImageData(0, 0, c.width, c.height).data;
      const img = new Image();
      img.src = url;
      await img.decode();
      const ref = new OffscreenCanvas(img.width, img.height).getContext('2d')!;
      ref.drawImage(img, 0, 0);
      const then = ref.getImageData(0, 0, img.width, img.height).data;
      if (img.width !== c.width || img.height !== c.height) return { size: `${img.width}x${img.height}`, differing: -1, lit: 0 };
      let differing = 0, lit = 0;
      for (let i = 0; i < now.length; i += 4) {
        if (now[i] !== then[i] || now[i + 1] !== then[i + 1] || now[i + 2] !== then[i + 2]) differing += 1;
        if (now[i] + now[i + 1] + now[i + 2] > 0) lit += 1;
      }
      return { size: `${c.width}x${c.height}`, differing, lit };
    }, committed);
    expect(diff.size).toBe('512x512');
    expect(diff.lit, `${file} draws a body`).toBeGreaterThan(2000);
    expect(diff.differing, `${file}: pixels that differ from the golden`).toBeLessThanOrEqual(10);
  }
  const keypointsFile = path.join(DIR, 'keypoints.json');
  if (REWRITE) writeFileSync(keypointsFile, `${JSON.stringify(golden, null, 1)}\n`);
  else expect(JSON.parse(readFileSync(keypointsFile, 'utf8'))).toEqual(golden);
});
