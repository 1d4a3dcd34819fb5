// Reconstruction (the 2CM-GPT paper's Figure 3, live): a dataset clip or an uploaded motion file through one
// of the bundle's tokenizers, original and reconstruction side by side, with the MPJPE.
import { useState, type ChangeEvent } from 'react';
import type { Manifest } from '../contracts/manifest';
import type { EngineClient } from '../worker/client';
import { ClipPicker } from './ClipPicker';
import { clipMotion, type Clip } from './clips';
import { ComparePlayer } from './ComparePlayer';
import { download } from './download';
import { describeError } from './errors';
import { makeMotion, type Motion } from './motion';
import { motionFileText, readMotionFiles, takeChosenFiles } from './motionFile';

interface Source { motion: Motion; label: string }

interface Reconstruction {
  original: Motion;
  reconstruction: Motion;
  source: string;
  tokenizer: string;
  mpjpe: number;
  mpjpePx: number;
  tokenCount: number;
  columns: number;
  droppedFrames: number;
  downsample: number;
}

type Message = { kind: 'idle' | 'busy' | 'error'; text: string };

export interface ReconstructPanelProps {
  client: EngineClient | null;
  manifest: Manifest | null;
  clips: Clip[];
}

function clipSource(clips: Clip[], id: string): Source | null {
  const clip = clips.find((c) => c.id === id);
  return clip ? { motion: clipMotion(clip), label: clip.caption || clip.id } : null;
}

export function ReconstructPanel({ client, manifest, clips }: ReconstructPanelProps) {
  const [sourceKind, setSourceKind] = useState<'clip' | 'file'>('clip');
  const [clipId, setClipId] = useState('');
  const [uploaded, setUploaded] = useState<Source | null>(null);
  const [tokenizer, setTokenizer] = useState('');
  const [busy, setBusy] = useState(false);
  const [result, setResult] = useState<Reconstruction | null>(null);
  const [message, setMessage] = useState<Message>({ kind: 'idle', text: '' });

  const tokenizers = manifest?.tokenizers ?? [];
  const tokenizerId = tokenizers.some((t) => t.id === tokenizer) ? tokenizer : (tokenizers[0]?.id ?? '');
  let source: Source | null = null;
  let sourceError: string | null = null;
  try {
    source = sourceKind === 'clip' ? clipSource(clips, clipId) : uploaded;
  } catch (err) {
    sourceError = `Clip "${clipId}" is malformed: ${(err as Error).message}`;
  }

  async function upload(event: ChangeEvent<HTMLInputElement>) {
    const chosen = takeChosenFiles(event.target);
    if (!chosen || !manifest) return;
    const { files, label: name } = chosen;
    try {
      // Keypoint files carry no frame rate: read at the bundle's, the rate the tokenizers need.
      const parsed = await readMotionFiles(files, manifest.motion.fps);
      setUploaded({ motion: parsed.motion, label: parsed.caption ?? parsed.id ?? name });
      setSourceKind('file');
      setMessage({ kind: 'idle', text: `Loaded ${name}: ${parsed.motion.frameCount} frames at ${parsed.motion.fps} fps (${parsed.format}).` });
    } catch (err) {
      // The previous source and reconstruction stay; only the message changes.
      setMessage({ kind: 'error', text: `Could not use "${name}": ${(err as Error).message}` });
    }
  }

  async function reconstruct() {
    if (!client || !manifest || !source || !tokenizerId) return;
    setBusy(true);
    setMessage({ kind: 'busy', text: `Reconstructing with ${tokenizerId}…` });
    try {
      const r = await client.reconstruct({ frames: source.motion.frames, fps: source.motion.fps, tokenizer: tokenizerId });
      const yAxis = manifest.motion.normalisation.y_axis;
      setResult({
        original: makeMotion(r.original, r.fps, yAxis), reconstruction: makeMotion(r.motion, r.fps, yAxis),
        source: source.label, tokenizer: r.tokenizer, mpjpe: r.mpjpe, mpjpePx: r.mpjpePx,
        tokenCount: r.tokens.length, columns: r.columns, droppedFrames: r.droppedFrames,
        downsample: r.frameCount / (r.tokens.length / r.columns),
      });
      setMessage({ kind: 'idle', text: `Reconstructed ${r.frameCount} frames in ${r.timings.total_ms.toFixed(0)} ms.` });
    } catch (err) {
      setMessage({ kind: 'error', text: describeError(err, 'reconstruct') });
    } finally {
      setBusy(false);
    }
  }

  function saveReconstruction() {
    if (!result) return;
    download(motionFileText(result.reconstruction, `${result.source} (reconstructed by ${result.tokenizer})`),
      `reconstruction-${result.tokenizer}.json`, 'application/json');
  }

  const unit = manifest?.motion.normalisation.unit ?? 'motion units';
  return (
    <section className="reconstruct" aria-labelledby="reconstruct-title" data-testid="reconstruct-panel">
      <h2 id="reconstruct-title">Reconstruct</h2>
      <p className="muted">Encode a motion into tokens and decode it again, to see what a tokenizer keeps.</p>
      <div className="row">
        <fieldset className="field">
          <legend>Source</legend>
          <label className="inline-choice">
            <input type="radio" name="reconstruct-source" checked={sourceKind === 'clip'} onChange={() => setSourceKind('clip')} /> dataset clip
          </label>
          <label className="inline-choice">
            <input type="radio" name="reconstruct-source" checked={sourceKind === 'file'} disabled={!uploaded}
              onChange={() => setSourceKind('file')} /> uploaded file{uploaded ? ` (${uploaded.label})` : ''}
          </label>
        </fieldset>
        <label className="field">
          <span>Tokenizer</span>
          <select value={tokenizerId} disabled={tokenizers.length === 0} onChange={(e) => setTokenizer(e.target.value)}>
            {tokenizers.map((t) => (
              <option key={t.id} value={t.id}>{t.id} ({t.kind}, {t.codebook_size} codes{t.columns > 1 ? `, ${t.columns} columns` : ''})</option>
            ))}
          </select>
        </label>
        <label className="field">
          <span>Upload a motion file (JSON)</span>
          <input type="file" multiple accept=".json,.zip,application/json,application/zip" disabled={!manifest} onChange={upload} />
        </label>
      </div>
      {sourceKind === 'clip' && (
        clips.length > 0
          ? <ClipPicker clips={clips} selected={clipId} onSelect={setClipId} label="Clip to reconstruct" />
          : <p className="muted">No dataset clips are available here; upload a motion file instead.</p>
      )}
      <p className="muted small">
        File format: a motion file the app exported, {'{"fps": 20, "frames": [[[x, y] × 18] × T]}'} (one entry of data/clips.json,
        or just the frames) in this bundle's motion units (x right, y down), or OpenPose / ControlNet / ComfyUI keypoints
        (mapped to motion units as contracts/README.md says), COCO-18 joint order. The tokenizer needs every joint in every frame.
      </p>
      {sourceError && <p className="error" role="alert">{sourceError}</p>}
      <div className="row">
        <button type="button" className="primary" disabled={!client || !manifest || !source || !tokenizerId || busy} onClick={reconstruct}>
          {busy ? 'Reconstructing…' : 'Reconstruct'}
        </button>
      </div>
      {message.kind === 'error'
        ? <p className="error" role="alert" data-testid="reconstruct-error">{message.text}</p>
        : <p className={`status ${message.kind}`} role="status" data-testid="reconstruct-status">{message.text}</p>}
      {result && (
        <>
          <p className="mpjpe" data-testid="mpjpe">
            MPJPE <strong>{result.mpjpe.toFixed(4)}</strong> <abbr title={`motion units: ${unit}`}>units</abbr> ·{' '}
            <strong>{result.mpjpePx.toFixed(1)} px</strong> at a 512-px frame
            <span className="muted"> · {result.tokenizer}, {result.tokenCount / result.columns} time steps × {result.columns} column{result.columns === 1 ? '' : 's'}
              {result.droppedFrames > 0 ? `, last ${result.droppedFrames} frame${result.droppedFrames === 1 ? '' : 's'} left out (length a multiple of ${result.downsample})` : ''}</span>
          </p>
          <ComparePlayer
            left={{ motion: result.original, title: 'Original', caption: result.source, testId: 'original-player' }}
            right={{ motion: result.reconstruction, title: 'Reconstruction', caption: result.tokenizer, testId: 'reconstruction-player' }}
          />
          <button type="button" onClick={saveReconstruction}>Download the reconstruction (JSON)</button>
        </>
      )}
    </section>
  );
}
