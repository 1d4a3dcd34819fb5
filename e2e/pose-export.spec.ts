// Pose-map exports from a generated motion (fixture bundle): a PNG-frame zip and MP4/WebM videos at the
// Wan/VACE 480x832 preset (81 frames at 16 fps), read back in Node: frame count, size, codec, container; then
// decoded in the page (WebCodecs through mediabunny) and compared with the PNG of the same frame: the videos must
// carry the same limbs, in colours a pose detector or ControlNet still tells apart.
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { expect, test, type Page } from '@playwright/test';
import { unzipSync } from 'fflate';
import { ALL_FORMATS, BufferSource, Input } from 'mediabunny';
import { save as saveFile } from './downloads';

/** An export of the export panel, its bytes as a Uint8Array (what fflate and mediabunny read). */
async function save(page: Page, button: string): Promise<{ name: string; bytes: Uint8Array }> {
  const file = await saveFile(page, button, { scope: page.getByTestId('export-panel'), timeout: 90_000 });
  return { name: file.name, bytes: new Uint8Array(file.bytes) };
}

/** Width and height from a PNG's IHDR chunk. */
function pngSize(png: Uint8Array): [number, number] {
  expect(Array.from(png.subarray(1, 4))).toEqual([0x50, 0x4e, 0x47]); // "PNG"
  const view = new DataView(png.buffer, png.byteOffset);
  return [view.getUint32(16), view.getUint32(20)];
}

const ROOT = path.join(import.meta.dirname, '..');
const MEDIABUNNY = readFileSync(path.join(ROOT, 'node_modules/mediabunny/dist/bundles/mediabunny.min.mjs'));
const COCO18: { colors: number[][]; limbs: unknown[] } = JSON.parse(readFileSync(path.join(ROOT, 'contracts/coco18.json'), 'utf8'));

interface Agreement { coreAgree: number[]; coreCounts: number[]; frames: number[]; iou: number[]; limbAgree: number[]; limbPixels: number[]; limbDistance: number[] }

/**
 * Decodes frames `frames` of `video` in the page and compares each with its PNG: lit-pixel IoU (lit = max
 * channel > 60) per frame, and per limb colour (over all the frames) the share of the PNG's pixels of exactly
 * that colour whose video pixel is nearest that colour among the limb palette and black, with their mean RGB
 * distance to it; and that share for the pixels inside the limb only (all 8 neighbours the same colour).
 */
async function agreement(page: Page, video: Uint8Array, pngs: Uint8Array[], frames: number[], fps: number, palette: number[][]): Promise<Agreement> {
  const files = new Map<string, Uint8Array>([['mediabunny.mjs', MEDIABUNNY], ['video', video], ...pngs.map((b, i) => [`${i}.png`, b] as [string, Uint8Array])]);
  await page.route('**/__pose-check/*', (route) => {
    const body = files.get(route.request().url().split('/__pose-check/')[1]);
    return body ? route.fulfill({ body: Buffer.from(body), contentType: route.request().url().endsWith('.mjs') ? 'text/javascript' : 'application/octet-stream' }) : route.abort();
  });
  try {
    return await page.evaluate(async ({ frames, fps, palette }) => {
      const url = '/__pose-check/mediabunny.mjs';
      const mb = await import(/* @vite-ignore */ url);
      const input = new mb.Input({ source: new mb.BufferSource(await (await fetch('/__pose-check/video')).arrayBuffer()), formats: mb.ALL_FORMATS });
      const track = await input.getPrimaryVideoTrack();
      const w: number = track.displayWidth, h: number = track.displayHeight;
      const ctx = new OffscreenCanvas(w, h).getContext('2d', { willReadFrequently: true })!;
      const candidates = [...palette, [0, 0, 0]];
      const counts = palette.map(() => 0), agree = palette.map(() => 0), distance = palette.map(() => 0);
      const coreCounts = palette.map(() => 0), coreAgree = palette.map(() => 0);
      const iou: number[] = [];
      const sink = new mb.VideoSampleSink(track);
      let i = 0;
      for await (const sample of sink.samplesAtTimestamps(frames.map((f) => (f + 0.5) / fps))) {
        if (!sample) throw new Error(`no video frame at ${frames[i]}`);
        ctx.clearRect(0, 0, w, h);
        sample.draw(ctx, 0, 0, w, h);
        sample.close();
        const got = ctx.getImageData(0, 0, w, h).data;
        const bitmap = await createImageBitmap(await (await fetch(`/__pose-check/${i}.png`)).blob());
        ctx.clearRect(0, 0, w, h);
        ctx.drawImage(bitmap, 0, 0);
        const want = ctx.getImageData(0, 0, w, h).data;
        let both = 0, either = 0;
        for (let p = 0; p < want.length; p += 4) {
          const litWant = Math.max(want[p], want[p + 1], want[p + 2]) > 60, litGot = Math.max(got[p], got[p + 1], got[p + 2]) > 60;
          if (litWant && litGot) both++;
          if (litWant || litGot) either++;
          const limb = palette.findIndex((c) => c[0] === want[p] && c[1] === want[p + 1] && c[2] === want[p + 2]);
          if (limb < 0) continue;
          const d2 = (c: number[]) => (c[0] - got[p]) ** 2 + (c[1] - got[p + 1]) ** 2 + (c[2] - got[p + 2]) ** 2;
          let best = 0;
          for (let c = 1; c < candidates.length; c++) if (d2(candidates[c]) < d2(candidates[best])) best = c;
          counts[limb]++;
          if (best === limb) agree[limb]++;
          const x = (p / 4) % w, y = Math.floor(p / 4 / w);
          let core = x > 0 && y > 0 && x < w - 1 && y < h - 1;
          for (let dy = -1; core && dy <= 1; dy++) for (let dx = -1; dx <= 1; dx++) {
            const q = p + (dy * w + dx) * 4;
            if (want[q] !== want[p] || want[q + 1] !== want[p + 1] || want[q + 2] !== want[p + 2]) core = false;
          }
          if (core) { coreCounts[limb]++; if (best === limb) coreAgree[limb]++; }
          distance[limb] += Math.sqrt(d2(palette[limb]));
        }
        iou.push(either ? both / either : 1);
        i++;
      }
      return { frames, iou, coreAgree: coreAgree.map((a, l) => (coreCounts[l] ? a / coreCounts[l] : 1)), coreCounts, limbPixels: counts, limbAgree: agree.map((a, l) => (counts[l] ? a / counts[l] : 1)), limbDistance: distance.map((d, l) => (counts[l] ? d / counts[l] : 0)) };
    }, { frames, fps, palette });
  } finally {
    await page.unroute('**/__pose-check/*');
  }
}

async function readVideo(bytes: Uint8Array) {
  const input = new Input({ source: new BufferSource(bytes), formats: ALL_FORMATS });
  const track = await input.getPrimaryVideoTrack();
  if (!track) throw new Error('no video track');
  return {
    format: (await input.getFormat()).name,
    codec: track.codec,
    size: [track.displayWidth, track.displayHeight],
    frames: (await track.computePacketStats()).packetCount,
    duration: await input.computeDuration(),
  };
}

test('a generated motion exports as PNG frames, MP4 (H.264) and WebM (VP9) at the Wan preset', async ({ page }) => {
  await page.goto('/?models=fixtures');
  await expect(page.getByTestId('status').filter({ hasText: 'Ready' })).toBeVisible();
  await page.getByLabel('Describe a motion').fill('a person walks forward and waves');
  await page.getByRole('button', { name: 'Generate' }).click();
  await expect(page.getByTestId('status').filter({ hasText: 'Generated' })).toBeVisible({ timeout: 90_000 });

  const panel = page.getByTestId('export-panel');
  await panel.getByLabel('Preset').selectOption('wan-480');
  await expect(panel.getByLabel('Frames (0 = all)')).toHaveValue('81');
  await expect(panel.getByLabel('Channels')).toHaveValue('bgr');
  // Chromium here encodes both; a browser that cannot would show why instead of a live button.
  await expect(panel.getByRole('button', { name: 'MP4 (H.264)' })).toBeEnabled();
  await expect(panel.getByRole('button', { name: 'WebM (VP9)' })).toBeEnabled();

  const zip = await save(page, 'PNG frames (zip)');
  expect(zip.name).toMatch(/_wan-480_480x832_frames\.zip$/);
  const entries = unzipSync(zip.bytes);
  const names = Object.keys(entries).sort();
  expect(names).toHaveLength(81);
  expect(names[0]).toMatch(/_00000\.png$/);
  expect(names[80]).toMatch(/_00080\.png$/);
  for (const n of [names[0], names[40], names[80]]) {
    expect(pngSize(entries[n])).toEqual([480, 832]);
    expect(entries[n].length, `${n} is more than a black frame`).toBeGreaterThan(2000);
  }

  const mp4 = await save(page, 'MP4 (H.264)');
  expect(mp4.name).toMatch(/\.mp4$/);
  expect(new TextDecoder().decode(mp4.bytes.subarray(4, 8))).toBe('ftyp');
  expect(await readVideo(mp4.bytes)).toMatchObject({ format: 'MP4', codec: 'avc', size: [480, 832], frames: 81 });

  const webm = await save(page, 'WebM (VP9)');
  expect(webm.name).toMatch(/\.webm$/);
  expect(Array.from(webm.bytes.subarray(0, 4))).toEqual([0x1a, 0x45, 0xdf, 0xa3]); // EBML
  const v = await readVideo(webm.bytes);
  expect(v).toMatchObject({ format: 'WebM', codec: 'vp9', size: [480, 832], frames: 81 });
  expect(v.duration).toBeCloseTo(81 / 16, 1);
  await expect(panel.getByTestId('export-status')).toContainText('done');

  // Decoded video pixels against the PNG of the same frame (first, middle, last). The limb colours are ControlNet's
  // at 60%, red and blue swapped as the preset's BGR channels draw them.
  const palette = COCO18.colors.slice(0, COCO18.limbs.length).map(([r, g, b]) => [b, g, r].map((c) => Math.trunc(c * 0.6)));
  const frames = [0, 40, 80];
  const pngs = frames.map((f) => entries[names[f]]);
  for (const [codec, file] of [['H.264', mp4], ['VP9', webm]] as const) {
    const a = await agreement(page, file.bytes, pngs, frames, 16, palette);
    const fmt = (xs: number[], d = 3) => xs.map((x) => x.toFixed(d)).join(' ');
    console.log(`${codec} (${file.bytes.length} bytes): lit-pixel IoU (frames ${frames.join(', ')}) ${fmt(a.iou)}; `
      + `limb colour kept, per limb: ${fmt(a.limbAgree)} (min ${Math.min(...a.limbAgree).toFixed(3)}); inside the limb (not on its `
      + `edge) min ${Math.min(...a.coreAgree).toFixed(3)}; mean RGB distance ${fmt(a.limbDistance, 1)} (max ${Math.max(...a.limbDistance).toFixed(1)})`);
    for (const [f, v] of a.iou.entries()) expect(v, `${codec} frame ${frames[f]} lit-pixel IoU`).toBeGreaterThanOrEqual(0.9);
    for (const [l, v] of a.limbAgree.entries()) {
      expect(a.limbPixels[l], `limb ${l} is drawn in the checked frames`).toBeGreaterThan(0);
      // Measured 0.91 at the lowest (the torso's long diagonal): the misses are all on the limb's 1-pixel edge,
      // where 4:2:0 chroma mixes in the black around it; inside the limb every pixel keeps its colour.
      expect(v, `${codec} limb ${l} keeps its colour`).toBeGreaterThanOrEqual(0.88);
      expect(a.coreAgree[l], `${codec} limb ${l} keeps its colour inside`).toBeGreaterThanOrEqual(0.99);
      // Neighbouring palette colours are 51 levels apart in one channel.
      expect(a.limbDistance[l], `${codec} limb ${l} mean colour distance`).toBeLessThan(25);
    }
  }

  // Presets set the channels their tool's own pose frames have: UniAnimate swapped, AnimateDiff not.
  await panel.getByLabel('Preset').selectOption('unianimate');
  await expect(panel.getByLabel('Width')).toHaveValue('512');
  await expect(panel.getByLabel('Height')).toHaveValue('768');
  await expect(panel.getByLabel('Channels')).toHaveValue('bgr');
  await panel.getByLabel('Preset').selectOption('animatediff');
  await expect(panel.getByLabel('Channels')).toHaveValue('rgb');
});
