// Pose-map exports from a generated motion (fixture bundle): a PNG-frame zip and MP4/WebM videos at the
// Wan/VACE 480x832 preset (81 frames at 16 fps), read back in Node: frame count, size, codec, container.
import { readFileSync } from 'node:fs';
import { expect, test, type Page } from '@playwright/test';
import { unzipSync } from 'fflate';
import { ALL_FORMATS, BufferSource, Input } from 'mediabunny';

async function save(page: Page, button: string): Promise<{ name: string; bytes: Uint8Array }> {
  const panel = page.getByTestId('export-panel');
  const [file] = await Promise.all([page.waitForEvent('download', { timeout: 90_000 }), panel.getByRole('button', { name: button }).click()]);
  return { name: file.suggestedFilename(), bytes: new Uint8Array(readFileSync((await file.path())!)) };
}

/** Width and height from a PNG's IHDR chunk. */
function pngSize(png: Uint8Array): [number, number] {
  expect(Array.from(png.subarray(1, 4))).toEqual([0x50, 0x4e, 0x47]); // "PNG"
  const view = new DataView(png.buffer, png.byteOffset);
  return [view.getUint32(16), view.getUint32(20)];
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

  // Presets set the channels their tool's own pose frames have: UniAnimate swapped, AnimateDiff not.
  await panel.getByLabel('Preset').selectOption('unianimate');
  await expect(panel.getByLabel('Width')).toHaveValue('512');
  await expect(panel.getByLabel('Height')).toHaveValue('768');
  await expect(panel.getByLabel('Channels')).toHaveValue('bgr');
  await panel.getByLabel('Preset').selectOption('animatediff');
  await expect(panel.getByLabel('Channels')).toHaveValue('rgb');
});
