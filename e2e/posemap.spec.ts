// Pose maps against committed goldens (tests/fixtures/posemap/): the player's pose-map view at ControlNet's
// 512x512, and the PNG-frame export at a resized preset (MimicMotion 576x1024, drawn at 512x896 and resized).
// tests/python/test_posemap_controlnet.py redraws the same keypoints with controlnet_aux's draw_bodypose.
// POSEMAP_GOLDENS=1 rewrites the goldens from the app's current output instead of comparing.
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { expect, test, type Page } from '@playwright/test';
import { strFromU8, unzipSync } from 'fflate';
import { save } from './downloads';

const ROOT = path.join(import.meta.dirname, '..');
const DIR = path.join(ROOT, 'tests/fixtures/posemap');
const CLIP_INDEX = 5;
const REWRITE = process.env.POSEMAP_GOLDENS === '1';

type Points = ([number, number] | null)[];
interface Golden { clip: string; width: number; height: number; frames: { frame: number; file: string; points: Points }[] }

const clip = () => JSON.parse(readFileSync(path.join(ROOT, 'public/data/clips.json'), 'utf8'))[CLIP_INDEX];

async function ready(page: Page) {
  await page.goto('/?models=fixtures');
  await expect(page.getByTestId('status').filter({ hasText: 'Ready' })).toBeVisible();
}

/** Pixels that differ between two PNGs (decoded in the page), and how many are lit in the first. */
async function comparePngs(page: Page, now: Buffer, golden: Buffer) {
  return page.evaluate(async ([a, b]) => {
    // From bytes, not a data: URL, which the app's Content Security Policy (img-src 'self') refuses.
    const decode = async (b64: string) => {
      const bytes = Uint8Array.from(atob(b64), (ch) => ch.charCodeAt(0));
      const img = await createImageBitmap(new Blob([bytes], { type: 'image/png' }));
      const ctx = new OffscreenCanvas(img.width, img.height).getContext('2d')!;
      ctx.drawImage(img, 0, 0);
      return { size: `${img.width}x${img.height}`, data: ctx.getImageData(0, 0, img.width, img.height).data };
    };
    const [x, y] = [await decode(a), await decode(b)];
    if (x.size !== y.size) return { size: `${x.size} vs ${y.size}`, differing: -1, lit: 0 };
    let differing = 0, lit = 0;
    for (let i = 0; i < x.data.length; i += 4) {
      if (x.data[i] !== y.data[i] || x.data[i + 1] !== y.data[i + 1] || x.data[i + 2] !== y.data[i + 2]) differing += 1;
      if (x.data[i] + x.data[i + 1] + x.data[i + 2] > 0) lit += 1;
    }
    return { size: x.size, differing, lit };
  }, [now.toString('base64'), golden.toString('base64')]);
}

/** Writes (POSEMAP_GOLDENS=1) or checks one golden set: the frames' PNGs and their keypoints. */
async function goldenSet(page: Page, dir: string, golden: Golden, pngs: Map<string, Buffer>) {
  if (REWRITE) {
    mkdirSync(dir, { recursive: true });
    for (const [file, png] of pngs) writeFileSync(path.join(dir, file), png);
    writeFileSync(path.join(dir, 'keypoints.json'), `${JSON.stringify(golden, null, 1)}\n`);
    return;
  }
  for (const [file, png] of pngs) {
    const diff = await comparePngs(page, png, readFileSync(path.join(dir, file)));
    expect(diff.size).toBe(`${golden.width}x${golden.height}`);
    expect(diff.lit, `${file} draws a body`).toBeGreaterThan(2000);
    expect(diff.differing, `${file}: pixels that differ from the golden`).toBeLessThanOrEqual(10);
  }
  expect(JSON.parse(readFileSync(path.join(dir, 'keypoints.json'), 'utf8'))).toEqual(golden);
}

test('the pose-map view draws the committed ControlNet goldens', async ({ page }) => {
  const c = clip();
  await ready(page);
  await page.getByLabel('Dataset clip to compare').selectOption(c.id);
  const player = page.getByTestId('clip-player');
  await player.getByRole('button', { name: 'Pause' }).click();
  await player.getByRole('button', { name: 'Pose map' }).click();
  const canvas = player.locator('canvas[data-view="posemap"]');
  await expect(canvas).toBeVisible();

  const golden: Golden = { clip: c.id, width: 512, height: 512, frames: [] };
  const pngs = new Map<string, Buffer>();
  for (const k of [0, 17, 34]) {
    await player.getByLabel('Frame').fill(String(k));
    await expect(canvas).toHaveAttribute('data-frame', String(k));
    const file = `frame_${String(k).padStart(3, '0')}.png`;
    // The keypoints the view drew (the ControlNet 512 framing of the clip, PoseMapCanvas).
    const flat: (number | null)[] = JSON.parse((await canvas.getAttribute('data-keypoints'))!);
    golden.frames.push({ frame: k, file, points: Array.from({ length: 18 }, (_, j) => (flat[j * 2] === null ? null : [flat[j * 2]!, flat[j * 2 + 1]!])) });
    const png = await canvas.evaluate((el) => (el as HTMLCanvasElement).toDataURL('image/png'));
    pngs.set(file, Buffer.from(png.split(',')[1], 'base64'));
  }
  await goldenSet(page, DIR, golden, pngs);
});

test('the PNG-frame export at a resized preset matches its committed goldens', async ({ page }) => {
  const c = clip();
  await ready(page);
  // A dataset clip opened as a motion file (the clips.json entry format), so the export starts from known data.
  await page.getByLabel('Open a motion or keypoint file').setInputFiles({
    name: 'clip.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify({ fps: c.fps, frames: c.frames })),
  });
  const panel = page.getByTestId('export-panel');
  await panel.getByLabel('Preset').selectOption('mimicmotion');
  const download = async (button: string) => unzipSync(new Uint8Array((await save(page, button, { scope: panel })).bytes));
  const frames = await download('PNG frames (zip)');
  const keypoints = await download('ControlNet JSON (zip)');
  const pngNames = Object.keys(frames).sort(), jsonNames = Object.keys(keypoints).sort();
  expect(pngNames.length).toBe(jsonNames.length);

  const golden: Golden = { clip: c.id, width: 576, height: 1024, frames: [] };
  const pngs = new Map<string, Buffer>();
  for (const k of [0, Math.floor(pngNames.length / 2), pngNames.length - 1]) {
    const doc = JSON.parse(strFromU8(keypoints[jsonNames[k]]));
    expect([doc.canvas_width, doc.canvas_height]).toEqual([576, 1024]);
    const flat: number[] = doc.people[0].pose_keypoints_2d;
    const file = `frame_${String(k).padStart(3, '0')}.png`;
    golden.frames.push({ frame: k, file, points: Array.from({ length: 18 }, (_, j) => (flat[j * 3 + 2] === 1 ? [flat[j * 3], flat[j * 3 + 1]] : null)) });
    pngs.set(file, Buffer.from(frames[pngNames[k]]));
  }
  await goldenSet(page, path.join(DIR, 'mimicmotion'), golden, pngs);
});
