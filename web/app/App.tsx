// MotionScribe: text in, an animated COCO-18 skeleton out, all in the browser.
import { useEffect, useState } from 'react';
import { secondsForTokenCount, tokenTiming } from '../engine/duration';
import { NO_GENERATOR_MESSAGE } from '../engine/messages';
import { BundleInfo } from './BundleInfo';
import { ClipPicker } from './ClipPicker';
import { clipMotion, loadClips, type Clip } from './clips';
import { describeError } from './errors';
import { makeMotion, type Motion } from './motion';
import { Player } from './Player';
import { PromptForm } from './PromptForm';
import { ReconstructPanel } from './ReconstructPanel';
import { samplingFields, toRequest, type FormValues } from './settings';
import { StatusLine, type Status } from './StatusLine';
import { useEngine } from './useEngine';

const INITIAL: FormValues = { text: '', generator: '', duration: 'auto', seconds: 4, seed: 42, ...samplingFields() };

interface Generated { motion: Motion; summary: string }

export function App() {
  const { client, bundle } = useEngine(window.location.search);
  const [values, setValues] = useState<FormValues>(INITIAL);
  const [status, setStatus] = useState<Status>({ kind: 'busy', message: 'Starting…' });
  const [busy, setBusy] = useState(false);
  const [generated, setGenerated] = useState<Generated | null>(null);
  const [clips, setClips] = useState<Clip[]>([]);
  const [clipId, setClipId] = useState('');

  useEffect(() => {
    if (bundle.state === 'loading') setStatus({ kind: 'busy', message: bundle.message });
    else if (bundle.state === 'failed') setStatus({ kind: 'error', message: bundle.message });
    else {
      const first = bundle.manifest.generators.at(0);
      if (first) {
        setValues((v) => (v.generator ? v : { ...v, generator: first.id, ...samplingFields(first.defaults) }));
        setStatus({ kind: 'idle', message: 'Ready. Describe a motion and press Generate.' });
      } else {
        setStatus({ kind: 'idle', message: 'Ready. This bundle has tokenizers only: reconstruct a motion below.' });
      }
    }
  }, [bundle]);

  useEffect(() => {
    loadClips().then(setClips, () => setClips([]));
  }, []);

  const manifest = bundle.state === 'ready' ? bundle.manifest : null;
  const spec = manifest?.generators.find((g) => g.id === values.generator);
  const maxSeconds = manifest && spec ? secondsForTokenCount(spec.max_tokens, tokenTiming(manifest, spec)) : 10;
  const noGenerator = manifest !== null && manifest.generators.length === 0;

  async function generate() {
    if (!client || !manifest || !spec) return;
    setBusy(true);
    setStatus({ kind: 'busy', message: 'Encoding the text…' });
    try {
      const result = await client.generate(toRequest(values, spec), (p) => {
        if (p.stage === 'generate') setStatus({ kind: 'busy', message: `Generating: ${p.done} / ${p.total}` });
        else if (p.stage === 'decode') setStatus({ kind: 'busy', message: 'Decoding the motion…' });
      });
      const motion = makeMotion(result.frames, result.fps, manifest.motion.normalisation.y_axis);
      const t = result.timings;
      const summary = `${result.frameCount} frames (${(result.frameCount / result.fps).toFixed(1)} s), seed ${result.seed}`;
      setGenerated({ motion, summary });
      setStatus({
        kind: 'idle',
        message: `Generated ${summary} in ${t.total_ms.toFixed(0)} ms (text ${t.text_ms.toFixed(0)}, tokens ${t.generate_ms.toFixed(0)}, decode ${t.decode_ms.toFixed(0)}).`,
      });
    } catch (err) {
      // The text and the last good animation stay; only the message changes.
      setStatus({ kind: 'error', message: describeError(err, 'generate') });
    } finally {
      setBusy(false);
    }
  }

  const clip = clips.find((c) => c.id === clipId);
  let clipView: Motion | null = null;
  let clipError: string | null = null;
  try {
    clipView = clip ? clipMotion(clip) : null;
  } catch (err) {
    clipError = `Clip "${clip?.id}" is malformed: ${(err as Error).message}`;
  }

  return (
    <main className="app">
      <header>
        <h1>MotionScribe</h1>
        <p className="muted">Type a sentence, get an animated COCO-18 skeleton. Everything runs in this tab.</p>
      </header>
      {manifest && bundle.state === 'ready' && <BundleInfo manifest={manifest} threads={bundle.threads} />}
      <PromptForm
        values={values}
        onChange={setValues}
        generators={manifest?.generators ?? []}
        maxSeconds={maxSeconds}
        canGenerate={manifest !== null && client !== null && !noGenerator}
        unavailable={noGenerator ? NO_GENERATOR_MESSAGE : undefined}
        busy={busy}
        onGenerate={generate}
      />
      <StatusLine
        status={status}
        onDismiss={() => setStatus({ kind: 'idle', message: manifest ? 'Ready.' : 'No model bundle loaded.' })}
      />
      <ClipPicker clips={clips} selected={clipId} onSelect={setClipId} />
      {clipError && <p className="error" role="alert">{clipError}</p>}
      <section className="players">
        <Player motion={generated?.motion ?? null} title="Generated" caption={generated?.summary} testId="generated-player" />
        {clip && clipView && (
          <Player motion={clipView} title="Dataset clip" caption={clip.caption} testId="clip-player" />
        )}
      </section>
      <ReconstructPanel client={client} manifest={manifest} clips={clips} />
    </main>
  );
}
