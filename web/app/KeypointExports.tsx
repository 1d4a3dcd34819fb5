// Downloads of a motion as data: our motion file (motion units + provenance) and the keypoint formats other
// tools read (canvas pixels of the export framing).
import { useEffect } from 'react';
import type { Motion } from './motion';
import { download } from './download';
import { frameMotion, type Framing } from '../export/framing';
import { comfyUiFile, controlNetFiles, openPoseFiles } from '../export/keypoints';
import { motionDocument, type Provenance } from '../export/motionJson';
import { zipFiles } from '../export/zip';

export interface KeypointExportsProps {
  motion: Motion;
  framing: Framing;
  /** File name stem, e.g. "motionscribe-42"; keypoint files add the canvas size unless `stem` is given. */
  name: string;
  stem?: string;
  /** Told the framing in use, so imports of keypoint files (which carry no frame rate) read them at its rate. */
  onFraming?: (framing: Framing) => void;
  provenance?: Provenance;
  units?: string;
  caption?: string;
}

export function KeypointExports({ motion, framing, name, stem: fixedStem, onFraming, provenance, units, caption }: KeypointExportsProps) {
  useEffect(() => onFraming?.(framing), [framing, onFraming]);
  const framed = () => frameMotion(motion, framing);
  const stem = fixedStem ?? `${name}_${framing.width}x${framing.height}`;
  return (
    <div className="row keypoint-exports" data-testid="keypoint-exports">
      <button type="button" onClick={() => download(JSON.stringify(motionDocument(motion, { units, caption, provenance })), `${name}.motion.json`, 'application/json')}>
        Motion JSON
      </button>
      <button type="button" onClick={() => download(zipFiles(openPoseFiles(framed(), name)) as Uint8Array<ArrayBuffer>, `${stem}_openpose.zip`, 'application/zip')}>
        OpenPose JSON (zip)
      </button>
      <button type="button" onClick={() => download(zipFiles(controlNetFiles(framed(), name)) as Uint8Array<ArrayBuffer>, `${stem}_controlnet.zip`, 'application/zip')}>
        ControlNet JSON (zip)
      </button>
      <button type="button" onClick={() => { const f = comfyUiFile(framed(), `${stem}_pose_keypoint`); download(f.text, f.name, 'application/json'); }}>
        ComfyUI POSE_KEYPOINT
      </button>
    </div>
  );
}
