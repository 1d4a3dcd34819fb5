// Per-frame keypoint files for the tools that read poses (layouts in shared POSE-FORMATS.md): OpenPose
// --write_json, ControlNet / sd-webui-openpose-editor JSON, and ComfyUI's POSE_KEYPOINT list. All of them take
// canvas pixels (ComfyUI: pixels / canvas size), COCO-18 order, and `0, 0, 0` for a joint that is not drawn.
import { JOINT_COUNT } from '../contracts/skeleton';
import type { FramedMotion } from './framing';

export interface NamedFile { name: string; text: string }

/** Pixels to 3 decimals: far below a pixel, and the files stay readable. */
const px = (v: number) => Math.round(v * 1000) / 1000;
/** Normalised coordinates to 6 decimals: 0.01 px on an 8K canvas. */
const unit = (v: number) => Math.round(v * 1e6) / 1e6;

/** Flat [x, y, c] x 18 of frame `t`; `scale` maps pixels to the file's units. */
function triplets(f: FramedMotion, t: number, round: (v: number) => number, sx = 1, sy = 1): number[] {
  const out: number[] = [];
  for (let j = 0; j < JOINT_COUNT; j++) {
    if (f.visible[t * JOINT_COUNT + j]) {
      const i = (t * JOINT_COUNT + j) * 2;
      out.push(round(f.points[i] * sx), round(f.points[i + 1] * sy), 1);
    } else {
      out.push(0, 0, 0);
    }
  }
  return out;
}

const frameNumber = (t: number) => String(t).padStart(12, '0');

/** OpenPose --write_json: `<name>_<12-digit frame>_keypoints.json`, one person, fields in OpenPose's order. */
export function openPoseFiles(f: FramedMotion, name: string): NamedFile[] {
  return Array.from({ length: f.frameCount }, (_, t) => ({
    name: `${name}_${frameNumber(t)}_keypoints.json`,
    text: JSON.stringify({
      version: 1.3,
      people: [{
        person_id: [-1], pose_keypoints_2d: triplets(f, t, px),
        face_keypoints_2d: [], hand_left_keypoints_2d: [], hand_right_keypoints_2d: [],
        pose_keypoints_3d: [], face_keypoints_3d: [], hand_left_keypoints_3d: [], hand_right_keypoints_3d: [],
      }],
    }),
  }));
}

function poseDict(f: FramedMotion, t: number, normalised: boolean) {
  return {
    pose_keypoints_2d: normalised ? triplets(f, t, unit, 1 / f.width, 1 / f.height) : triplets(f, t, px),
    face_keypoints_2d: null, hand_left_keypoints_2d: null, hand_right_keypoints_2d: null,
  };
}

/** ControlNet / openpose-editor JSON, one pose per file: `<name>_<12-digit frame>.json`, pixels. */
export function controlNetFiles(f: FramedMotion, name: string): NamedFile[] {
  return Array.from({ length: f.frameCount }, (_, t) => ({
    name: `${name}_${frameNumber(t)}.json`,
    text: JSON.stringify({ canvas_width: f.width, canvas_height: f.height, people: [poseDict(f, t, false)], animals: [] }),
  }));
}

/** ComfyUI POSE_KEYPOINT as "Save Pose Keypoints" writes it: one list of per-frame dicts, normalised to [0, 1]. */
export function comfyUiFile(f: FramedMotion, name: string): NamedFile {
  const frames = Array.from({ length: f.frameCount }, (_, t) => ({
    people: [poseDict(f, t, true)], canvas_height: f.height, canvas_width: f.width,
  }));
  return { name: `${name}_00001.json`, text: JSON.stringify(frames) };
}
