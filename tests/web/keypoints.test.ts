// Keypoint exports (OpenPose, ControlNet, ComfyUI) in the layouts their readers expect, and each one read back
// through the app's import path: framed the same way, the import gives the exported pixels again.
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { unzipSync, strFromU8 } from 'fflate';
import { describe, expect, it } from 'vitest';
import { motionFromNested, type Motion } from '../../web/app/motion';
import { MotionFileError, readMotionFiles } from '../../web/app/motionFile';
import { JOINT_COUNT, VALUES_PER_FRAME } from '../../web/contracts/skeleton';
import { comfyUiFile, controlNetFiles, openPoseFiles, type NamedFile } from '../../web/export/keypoints';
import { zipFiles } from '../../web/export/zip';
import { motionUnitsFromPixels } from '../../web/import/keypoints';
import { PRESETS, frameMotion, type FramedMotion } from '../../web/export/framing';

const clips = JSON.parse(readFileSync(path.resolve(__dirname, '../../public/data/clips.json'), 'utf8'));
const clip: Motion = motionFromNested(clips[0].frames, clips[0].fps);
const W = 768, H = 512;
/** The export framing (ground anchor, travel kept) at this canvas and the motion's own rate. */
const frameFor = (m: Motion, width: number, height: number) =>
  frameMotion(m, { ...PRESETS['controlnet-768x512'].framing, width, height, fps: m.fps });

const asFile = (f: NamedFile) => new File([f.text], f.name, { type: 'application/json' });
const asZip = (files: NamedFile[], name: string) => new File([zipFiles(files) as Uint8Array<ArrayBuffer>], name, { type: 'application/zip' });

/** Largest pixel distance between two framings, and whether they hide the same joints. */
function compare(a: FramedMotion, b: FramedMotion) {
  expect(b.frameCount).toBe(a.frameCount);
  expect(Array.from(b.visible)).toEqual(Array.from(a.visible));
  let worst = 0;
  for (let i = 0; i < a.visible.length; i++) {
    if (!a.visible[i]) continue;
    worst = Math.max(worst, Math.hypot(a.points[i * 2] - b.points[i * 2], a.points[i * 2 + 1] - b.points[i * 2 + 1]));
  }
  return worst;
}

describe('keypoint exports', () => {
  const framed = frameFor(clip, W, H);
  // One joint off the canvas, so the hidden-joint rule shows.
  framed.visible[3 * JOINT_COUNT + 4] = 0;

  it('OpenPose --write_json: one file per frame, 12-digit frame numbers, OpenPose field order, 0,0,0 for a hidden joint', () => {
    const files = openPoseFiles(framed, 'walk');
    expect(files).toHaveLength(clip.frameCount);
    expect(files[3].name).toBe('walk_000000000003_keypoints.json');
    const json = JSON.parse(files[3].text);
    expect(Object.keys(json)).toEqual(['version', 'people']);
    expect(json.version).toBe(1.3);
    expect(Object.keys(json.people[0])).toEqual(['person_id', 'pose_keypoints_2d', 'face_keypoints_2d', 'hand_left_keypoints_2d',
      'hand_right_keypoints_2d', 'pose_keypoints_3d', 'face_keypoints_3d', 'hand_left_keypoints_3d', 'hand_right_keypoints_3d']);
    expect(json.people[0].person_id).toEqual([-1]);
    const kp: number[] = json.people[0].pose_keypoints_2d;
    expect(kp).toHaveLength(54);
    expect(kp.slice(12, 15)).toEqual([0, 0, 0]);
    const i = (3 * JOINT_COUNT + 1) * 2; // neck, in pixels
    expect(kp[3]).toBeCloseTo(framed.points[i], 3);
    expect(kp[4]).toBeCloseTo(framed.points[i + 1], 3);
    expect(kp[5]).toBe(1);
  });

  it('ControlNet: canvas size, pixels, confidence exactly 1 for drawn joints, null face and hands, no animals', () => {
    const json = JSON.parse(controlNetFiles(framed, 'walk')[3].text);
    expect(Object.keys(json)).toEqual(['canvas_width', 'canvas_height', 'people', 'animals']);
    expect([json.canvas_width, json.canvas_height, json.animals]).toEqual([W, H, []]);
    expect(json.people[0]).toMatchObject({ face_keypoints_2d: null, hand_left_keypoints_2d: null, hand_right_keypoints_2d: null });
    const kp: number[] = json.people[0].pose_keypoints_2d;
    expect(kp.slice(12, 15)).toEqual([0, 0, 0]);
    const confidences = kp.filter((_, k) => k % 3 === 2);
    expect(confidences.filter((c) => c === 1)).toHaveLength(17);
    expect(Math.max(...kp.filter((_, k) => k % 3 === 0))).toBeGreaterThan(1); // pixels, not normalised
  });

  it('ComfyUI POSE_KEYPOINT: one list of per-frame dicts, coordinates in [0, 1]', () => {
    const file = comfyUiFile(framed, 'walk');
    expect(file.name).toBe('walk_00001.json');
    const list = JSON.parse(file.text);
    expect(list).toHaveLength(clip.frameCount);
    expect(Object.keys(list[0])).toEqual(['people', 'canvas_height', 'canvas_width']);
    const kp: number[] = list[3].people[0].pose_keypoints_2d;
    expect(kp.every((v) => v >= 0 && v <= 1)).toBe(true);
    const i = (3 * JOINT_COUNT + 1) * 2;
    expect(kp[3] * W).toBeCloseTo(framed.points[i], 2);
  });
});

describe('keypoint files back in', () => {
  const framed = frameFor(clip, W, H);

  const cases: [string, () => File[]][] = [
    ['an OpenPose zip', () => [asZip(openPoseFiles(framed, 'walk'), 'walk_openpose.zip')]],
    ['a set of OpenPose files, chosen in any order', () => openPoseFiles(framed, 'walk').map(asFile).reverse()],
    ['a ControlNet zip', () => [asZip(controlNetFiles(framed, 'walk'), 'walk_controlnet.zip')]],
    ['a ComfyUI list', () => [asFile(comfyUiFile(framed, 'walk'))]],
  ];
  for (const [what, files] of cases) {
    it(`${what} gives the same pixels again when framed the same way (within 0.5 px)`, async () => {
      const back = await readMotionFiles(files(), 20);
      expect(back.format).toMatch(/keypoints/);
      expect(back.units).toMatch(/mid-hip/);
      expect(compare(framed, frameFor(back.motion, W, H))).toBeLessThan(0.5);
    });
  }

  it('reads keypoint files at the export rate, so a resampled export comes back at its own speed', async () => {
    const framing = { ...PRESETS.animatediff.framing };
    const at8 = frameMotion(clip, framing);
    expect(at8.frameCount).toBeLessThan(clip.frameCount);
    const back = await readMotionFiles([asZip(openPoseFiles(at8, 'walk'), 'walk.zip')], 20, framing.fps);
    expect(back.motion.fps).toBe(8);
    expect(compare(at8, frameMotion(back.motion, framing))).toBeLessThan(0.5);
  });

  it('maps pixels to motion units close to the dataset normalisation (origin first mid-hip, unit body height)', () => {
    const { frames } = motionUnitsFromPixels(framed.points, framed.frameCount);
    let worst = 0;
    for (let i = 0; i < frames.length; i++) worst = Math.max(worst, Math.abs(frames[i] - clip.frames[i]));
    expect(frames[8 * 2] + frames[11 * 2]).toBeCloseTo(0, 5); // first frame's mid-hip at the origin
    expect(worst).toBeLessThan(0.05); // 0.02 on this front-view walk
  });

  it('keeps missing and off-canvas joints missing', async () => {
    const f = frameFor(clip, W, H);
    f.visible[5 * JOINT_COUNT] = 0;
    const back = await readMotionFiles([asZip(controlNetFiles(f, 'walk'), 'x.zip')], 20);
    expect(Number.isNaN(back.motion.frames[5 * VALUES_PER_FRAME])).toBe(true);
    expect(Number.isFinite(back.motion.frames[5 * VALUES_PER_FRAME + 2])).toBe(true);
  });

  const bad: [string, () => File[], RegExp][] = [
    ['BODY_25', () => [new File([JSON.stringify({ version: 1.3, people: [{ pose_keypoints_2d: new Array(75).fill(1) }] })], 'a.json')], /BODY_25/],
    ['two formats at once', () => [asFile(openPoseFiles(framed, 'a')[0]), asFile(controlNetFiles(framed, 'b')[1])], /one format at a time/],
    ['two canvas sizes', () => [asFile(controlNetFiles(framed, 'a')[0]), asFile(controlNetFiles(frameFor(clip, 512, 512), 'a')[1])], /canvas 512x512/],
    ['a zip without JSON', () => [new File([zipFiles([{ name: 'x.txt', text: 'hi' }]) as Uint8Array<ArrayBuffer>], 'x.zip')], /no \.json files/],
    ['a broken zip', () => [new File(['not a zip'], 'x.zip')], /not a readable zip/],
    ['broken JSON in a set', () => [asFile(openPoseFiles(framed, 'a')[0]), new File(['{'], 'a_000000000001_keypoints.json')], /a_000000000001_keypoints.json is not valid JSON/],
    ['a set of motion files', () => [new File(['[]'], 'a.json'), new File(['[]'], 'b.json')], /one keypoint file per frame/],
  ];
  for (const [what, files, message] of bad) {
    it(`refuses ${what} with a message saying why`, async () => {
      const err = await readMotionFiles(files(), 20).catch((e) => e);
      expect(err).toBeInstanceOf(MotionFileError);
      expect(err.message).toMatch(message);
    });
  }

  it('zips entries under their own names', () => {
    const files = openPoseFiles(framed, 'walk').slice(0, 3);
    const entries = unzipSync(zipFiles(files));
    expect(Object.keys(entries)).toEqual(files.map((f) => f.name));
    expect(strFromU8(entries[files[1].name])).toBe(files[1].text);
    expect(() => zipFiles([files[0], files[0]])).toThrow(/both named/);
  });
});
