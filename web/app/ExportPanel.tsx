// Pose maps for other tools: a preset (or hand-set framing), then PNG frames or a video to download.
// Other exports of the same framed motion (keypoint files) go in through `extraExports`.
import { useEffect, useState, type ReactNode } from 'react';
import { PRESETS, frameMotion, type Framing } from '../export/framing';
import { pngFramesZip } from '../export/pngFrames';
import { VIDEO_KINDS, encodePoseVideo, videoUnsupportedReason, type VideoKind } from '../export/video';
import { CONTROLNET_STYLE, type PoseMapStyle } from '../render/poseMap';
import { download } from './download';
import type { Motion } from './motion';

export interface ExportPanelProps {
  motion: Motion;
  /** File name stem, e.g. "motionscribe-seed42". */
  name: string;
  /** More download buttons for the same framing (the keypoint-JSON exports). */
  extraExports?: (framing: Framing, stem: string) => ReactNode;
}

const DEFAULT_PRESET = 'controlnet-512';

function NumberField({ label, value, onChange, min, max, step = 1 }: { label: string; value: number; onChange: (v: number) => void; min: number; max: number; step?: number }) {
  return (
    <label className="field">
      {label}
      <input type="number" value={value} min={min} max={max} step={step}
        onChange={(e) => { const v = e.target.valueAsNumber; if (Number.isFinite(v)) onChange(Math.min(max, Math.max(min, v))); }} />
    </label>
  );
}

export function ExportPanel({ motion, name, extraExports }: ExportPanelProps) {
  const [presetId, setPresetId] = useState(DEFAULT_PRESET);
  const [framing, setFraming] = useState<Framing>(PRESETS[DEFAULT_PRESET].framing);
  const [style, setStyle] = useState<PoseMapStyle>(CONTROLNET_STYLE);
  const [busy, setBusy] = useState(false);
  const [message, setMessage] = useState<{ kind: 'idle' | 'busy' | 'error'; text: string }>({ kind: 'idle', text: '' });
  const [unsupported, setUnsupported] = useState<Record<VideoKind, string | null>>({ mp4: null, webm: null });

  const { width, height, fps } = framing;
  useEffect(() => {
    let live = true;
    Promise.all((Object.keys(VIDEO_KINDS) as VideoKind[]).map(async (k) => [k, await videoUnsupportedReason(k, width, height, fps)] as const))
      .then((r) => live && setUnsupported(Object.fromEntries(r) as Record<VideoKind, string | null>));
    return () => { live = false; };
  }, [width, height, fps]);

  function choosePreset(id: string) {
    setPresetId(id);
    setFraming(PRESETS[id].framing);
    setStyle((s) => ({ ...s, channels: 'rgb', ...PRESETS[id].style }));
  }
  const set = (patch: Partial<Framing>) => setFraming((f) => ({ ...f, ...patch }));
  const stem = `${name}_${presetId}_${width}x${height}`;

  async function run(what: string, job: (progress: (done: number, total: number) => void) => Promise<void>) {
    setBusy(true);
    setMessage({ kind: 'busy', text: `${what}…` });
    try {
      await job((done, total) => setMessage({ kind: 'busy', text: `${what}: frame ${done} / ${total}` }));
      setMessage({ kind: 'idle', text: `${what}: done.` });
    } catch (err) {
      setMessage({ kind: 'error', text: `${what} failed: ${err instanceof Error ? err.message : String(err)}` });
    } finally {
      setBusy(false);
    }
  }

  const exportPng = () => run('PNG frames', async (progress) => {
    download(await pngFramesZip(frameMotion(motion, framing), style, stem, progress), `${stem}_frames.zip`, 'application/zip');
  });
  const exportVideo = (kind: VideoKind) => run(VIDEO_KINDS[kind].label, async (progress) => {
    download(await encodePoseVideo(frameMotion(motion, framing), style, kind, progress), `${stem}.${kind}`, VIDEO_KINDS[kind].mime);
  });

  return (
    <section className="export-panel" data-testid="export-panel" aria-label="Export">
      <h2>Export pose maps</h2>
      <div className="row">
        <label className="field">
          Preset
          <select value={presetId} onChange={(e) => choosePreset(e.target.value)}>
            {Object.entries(PRESETS).map(([id, p]) => <option key={id} value={id}>{p.label}</option>)}
          </select>
        </label>
        <NumberField label="Width" value={width} min={16} max={4096} onChange={(v) => set({ width: Math.round(v) })} />
        <NumberField label="Height" value={height} min={16} max={4096} onChange={(v) => set({ height: Math.round(v) })} />
        <NumberField label="FPS" value={fps} min={1} max={60} onChange={(v) => set({ fps: v })} />
        <NumberField label="Frames (0 = all)" value={framing.frames ?? 0} min={0} max={10_000}
          onChange={(v) => set({ frames: v > 0 ? Math.round(v) : undefined })} />
      </div>
      <div className="row">
        <NumberField label="Margin" value={framing.margin} min={0} max={0.45} step={0.01} onChange={(v) => set({ margin: v })} />
        <NumberField label="Scale" value={framing.scale} min={0.1} max={4} step={0.05} onChange={(v) => set({ scale: v })} />
        <label className="field">
          Anchor
          <select value={framing.anchor} onChange={(e) => set({ anchor: e.target.value as Framing['anchor'] })}>
            <option value="ground">Feet on the ground line</option>
            <option value="center">Centre</option>
          </select>
        </label>
        <label className="inline-choice">
          <input type="checkbox" checked={framing.keepTravel} onChange={(e) => set({ keepTravel: e.target.checked })} />
          Keep travel
        </label>
        <NumberField label="Stick scale" value={style.stickScale} min={1} max={7} onChange={(v) => setStyle((s) => ({ ...s, stickScale: Math.round(v) }))} />
        <label className="field">
          Channels
          <select value={style.channels} onChange={(e) => setStyle((s) => ({ ...s, channels: e.target.value as PoseMapStyle['channels'] }))}>
            <option value="rgb">RGB (controlnet_aux)</option>
            <option value="bgr">BGR (red and blue swapped)</option>
          </select>
        </label>
      </div>
      <div className="row">
        <button type="button" disabled={busy} onClick={exportPng}>PNG frames (zip)</button>
        {(Object.keys(VIDEO_KINDS) as VideoKind[]).map((kind) => (
          <button key={kind} type="button" disabled={busy || unsupported[kind] !== null} onClick={() => exportVideo(kind)}
            title={unsupported[kind] ?? undefined}>
            {VIDEO_KINDS[kind].label}
          </button>
        ))}
      </div>
      {(Object.keys(VIDEO_KINDS) as VideoKind[]).map((kind) => unsupported[kind] && (
        <p key={kind} className="unavailable" data-testid={`unsupported-${kind}`}>{VIDEO_KINDS[kind].label} is off: {unsupported[kind]}.</p>
      ))}
      {/* Keypoint-JSON exports of the same framing. */}
      {extraExports?.(framing, stem)}
      <p className={message.kind === 'error' ? 'error' : 'status'} data-testid="export-status" role={message.kind === 'error' ? 'alert' : 'status'}>{message.text}</p>
    </section>
  );
}
