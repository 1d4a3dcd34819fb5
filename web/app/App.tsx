// MotionScribe: text in, an animated COCO-18 skeleton out, all in the browser.
import { useEffect, useState, type ChangeEvent } from 'react';
import { secondsForTokenCount, tokenTiming } from '../engine/duration';
import { NO_GENERATOR_MESSAGE } from '../engine/messages';
import { BundleInfo } from './BundleInfo';
import { OtherBundles } from './OtherBundles';
import { ClipPicker } from './ClipPicker';
import { EditPanel, type EditSource } from './EditPanel';
import { ChainPanel } from './ChainPanel';
import type { ChainRequest, GenerateResult } from '../engine/api';
import { clipMotion, loadClips, type Clip } from './clips';
import { describeError } from './errors';
import { ExportPanel } from './ExportPanel';
import { PRESETS, type Framing } from '../export/framing';
import type { EditProvenance, Provenance } from '../export/motionJson';
import { HistoryPanel, withEntry, type HistoryEntry } from './HistoryPanel';
import { KeypointExports } from './KeypointExports';
import { makeMotion, motionDigest, type Motion } from './motion';
import { readMotionFiles, takeChosenFiles } from './motionFile';
import { bundleUnits, chainPrompt, chainProvenance, generationProvenance, withEdits } from './provenance';
import { formatShareUrl, parseShareUrl } from './shareUrl';
import { Player } from './Player';
import { PromptForm } from './PromptForm';
import { ReconstructPanel } from './ReconstructPanel';
import { isReload, readDraft, sameForm, samplingFields, saveDraft, toRequest, type FormValues } from './settings';
import { StatusLine, type Status } from './StatusLine';
import { UnderstoodAs } from './UnderstoodAs';
import { useEngine } from './useEngine';

const INITIAL: FormValues = { text: '', generator: '', duration: 'auto', seconds: 4, seed: 42, style: '', ...samplingFields() };

interface Generated {
  motion: Motion;
  summary: string;
  /** File name stem for downloads. */
  name: string;
  provenance: Provenance;
  units?: string;
  /** The link that regenerates it (generated motions only). */
  shareUrl?: string;
  historyId?: number;
  /** Title of the generator that made it (from the result's generator id, not the form's current choice). */
  generatorTitle?: string;
  /** A masked generator's result and request, which the edit panel regenerates spans and parts of. */
  edit?: EditSource;
  /** The edit panel's key: a new one (a new generation or a restore) starts a new undo history. */
  editKey?: number;
  /** The edits on screen (the edit panel's undo position), recorded in the exported provenance. */
  edits?: EditProvenance[];
}

let editKeys = 0;

/** The manifest title of the generator a result names, or the id itself when the manifest has no such one. */
function generatorTitle(generators: readonly { id: string; title: string }[], id: string): string {
  return generators.find((g) => g.id === id)?.title ?? id;
}


export function App() {
  const { client, bundle } = useEngine(window.location.search);
  const [values, setValues] = useState<FormValues>(INITIAL);
  const [status, setStatus] = useState<Status>({ kind: 'busy', message: 'Starting…' });
  const [busy, setBusy] = useState(false);
  const [generated, setGenerated] = useState<Generated | null>(null);
  const [clips, setClips] = useState<Clip[]>([]);
  const [clipId, setClipId] = useState('');
  const [shared] = useState(() => parseShareUrl(window.location.search));
  const [draft] = useState(() => (isReload() ? readDraft() : null));
  const [autoRun, setAutoRun] = useState(false);
  const [history, setHistory] = useState<HistoryEntry[]>([]);
  // The export panel's framing, kept here because keypoint files (no frame rate of their own) open at its rate.
  const [exportFraming, setExportFraming] = useState<Framing>(PRESETS['controlnet-512'].framing);

  useEffect(() => {
    if (bundle.state === 'loading') setStatus({ kind: 'busy', message: bundle.message });
    else if (bundle.state === 'failed') setStatus({ kind: 'error', message: bundle.message });
    else {
      const first = bundle.manifest.generators.at(0);
      if (first) {
        // A share link (shareUrl.ts) fills the form over the generator's defaults and regenerates its motion.
        const wanted = shared.values.generator;
        const gen = bundle.manifest.generators.find((g) => g.id === wanted) ?? first;
        const problems = [...shared.problems];
        if (wanted && gen.id !== wanted) problems.push(`This bundle has no generator "${wanted}"; using ${gen.title}`);
        // A reload keeps the form as it was (a generation it cut short included), unless that is the link's own form.
        const linked = { ...INITIAL, ...samplingFields(gen.defaults), ...shared.values, generator: gen.id };
        if (draft && bundle.manifest.generators.some((g) => g.id === draft.generator) && !sameForm(draft, linked)) {
          setValues((v) => (v.generator ? v : draft));
          setStatus({ kind: 'idle', message: 'Ready. The prompt and settings you had before the reload are back; press Generate.' });
          return;
        }
        setValues((v) => (v.generator ? v : { ...v, ...samplingFields(gen.defaults), ...shared.values, generator: gen.id }));
        if (problems.length) {
          setStatus({ kind: 'error', message: `This link cannot be reproduced as it is: ${problems.join('. ')}. Check the settings and press Generate.` });
        } else if (shared.values.text) {
          setAutoRun(true);
        } else {
          setStatus({ kind: 'idle', message: 'Ready. Describe a motion and press Generate.' });
        }
      } else {
        setStatus({ kind: 'idle', message: 'Ready. This bundle has tokenizers only: reconstruct a motion below.' });
      }
    }
  }, [bundle, shared, draft]);

  useEffect(() => saveDraft(values), [values]);

  useEffect(() => {
    loadClips().then(setClips, () => setClips([]));
  }, []);

  const manifest = bundle.state === 'ready' ? bundle.manifest : null;
  const spec = manifest?.generators.find((g) => g.id === values.generator);
  const maxSeconds = manifest && spec ? secondsForTokenCount(spec.max_tokens, tokenTiming(manifest, spec)) : 10;
  const noGenerator = manifest !== null && manifest.generators.length === 0;

  useEffect(() => {
    if (!autoRun || !client || !spec || busy) return;
    setAutoRun(false);
    void generate();
  });

  async function generate() {
    if (!client || !manifest || !spec) return;
    setBusy(true);
    setStatus({ kind: 'busy', message: 'Encoding the text…' });
    try {
      const request = toRequest(values, spec);
      const result = await client.generate(request, (p) => {
        if (p.stage === 'generate') setStatus({ kind: 'busy', message: `Generating: ${p.done} / ${p.total}` });
        else if (p.stage === 'decode') setStatus({ kind: 'busy', message: 'Decoding the motion…' });
      });
      const motion = makeMotion(result.frames, result.fps, manifest.motion.normalisation.y_axis);
      const t = result.timings;
      const summary = `${result.frameCount} frames (${(result.frameCount / result.fps).toFixed(1)} s), seed ${result.seed}`;
      const provenance = generationProvenance(request, result, spec, manifest);
      const shareUrl = formatShareUrl(window.location.href, values, spec.kind === 'masked');
      window.history.replaceState(null, '', shareUrl);
      const madeBy = generatorTitle(manifest.generators, result.generator);
      const entry: HistoryEntry = {
        id: (history[0]?.id ?? 0) + 1, prompt: values.text, generatorTitle: madeBy, seed: result.seed, motion,
        values, summary, provenance, shareUrl, edit: { result, request },
      };
      setHistory((h) => withEntry(h, entry));
      setGenerated({ motion, summary, name: `motionscribe-${result.seed}`, provenance, shareUrl, historyId: entry.id, generatorTitle: madeBy,
        edit: entry.edit, editKey: ++editKeys });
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

  /** A chain or composition from the chain panel, shown, kept in history and exported like any generation. */
  function showChain(result: GenerateResult, request: ChainRequest) {
    const made = manifest?.generators.find((g) => g.id === result.generator);
    if (!manifest || !made) return;
    const motion = makeMotion(result.frames, result.fps, manifest.motion.normalisation.y_axis);
    const n = request.segments.length;
    const summary = `${result.frameCount} frames (${(result.frameCount / result.fps).toFixed(1)} s), ${n} segment${n === 1 ? '' : 's'}, seed ${result.seed}`;
    const provenance = chainProvenance(request, result, made, manifest);
    const madeBy = generatorTitle(manifest.generators, result.generator);
    const prompt = chainPrompt(request);
    const edit: EditSource = { result, request: { ...toRequest(values, made), text: prompt } };
    // No share link: a link regenerates a plain prompt, not a chain.
    const entry: HistoryEntry = {
      id: (history[0]?.id ?? 0) + 1, prompt, generatorTitle: madeBy, seed: result.seed, motion, values, summary, provenance,
      shareUrl: window.location.href, edit,
    };
    setHistory((h) => withEntry(h, entry));
    setGenerated({ motion, summary, name: `motionscribe-chain-${result.seed}`, provenance, historyId: entry.id, generatorTitle: madeBy, edit, editKey: ++editKeys });
    setStatus({ kind: 'idle', message: `Generated a chain: ${summary} in ${result.timings.total_ms.toFixed(0)} ms.` });
  }

  function restore(entry: HistoryEntry) {
    setValues(entry.values);
    window.history.replaceState(null, '', entry.shareUrl);
    setGenerated({
      motion: entry.motion, summary: entry.summary, name: `motionscribe-${entry.seed}`, provenance: entry.provenance,
      shareUrl: entry.provenance.chain ? undefined : entry.shareUrl, historyId: entry.id, generatorTitle: entry.generatorTitle, edit: entry.edit, editKey: ++editKeys,
    });
    setStatus({ kind: 'idle', message: `Restored "${entry.prompt}" (${entry.generatorTitle}, seed ${entry.seed}).` });
  }

  async function openFile(event: ChangeEvent<HTMLInputElement>) {
    const chosen = takeChosenFiles(event.target);
    if (!chosen || !manifest) return;
    const { files, label } = chosen;
    try {
      const file = await readMotionFiles(files, manifest.motion.fps, exportFraming.fps);
      const stem = files[0].name.replace(/(\.motion)?\.(json|zip|bvh)$/i, '');
      setGenerated({
        motion: file.motion, summary: `${file.format} from ${label}, ${file.motion.frameCount} frames at ${file.motion.fps} fps`,
        name: stem, units: file.units, editKey: ++editKeys,
        provenance: file.provenance ?? { source: 'imported', created: new Date().toISOString(), imported_from: `${label} (${file.format})` },
      });
      setStatus({ kind: 'idle', message: `Opened ${label}: ${file.format}, ${file.motion.frameCount} frames at ${file.motion.fps} fps.` });
    } catch (err) {
      // The motion on screen stays; only the message changes.
      setStatus({ kind: 'error', message: `Could not open ${label}: ${(err as Error).message}` });
    }
  }

  async function copyLink(url: string) {
    try {
      await navigator.clipboard.writeText(url);
      setStatus({ kind: 'idle', message: 'Link copied: it regenerates this motion (same bundle, prompt, seed and settings).' });
    } catch {
      setStatus({ kind: 'error', message: `Could not copy to the clipboard; the link is ${url}` });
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
      {manifest && bundle.state === 'ready' && <BundleInfo manifest={manifest} runtime={bundle} />}
      {bundle.state === 'failed' && <OtherBundles failedId={new URLSearchParams(window.location.search).get('models')} />}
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
      <UnderstoodAs client={client} ready={bundle.state === 'ready'} text={values.text}
        onPick={(text) => setValues((v) => ({ ...v, text }))}
        style={values.style} onStyle={(style) => setValues((v) => ({ ...v, style }))} />
      <StatusLine
        status={status}
        onDismiss={() => setStatus({ kind: 'idle', message: manifest ? 'Ready.' : 'No model bundle loaded.' })}
      />
      {manifest && !noGenerator && (
        <ChainPanel values={values} spec={spec} manifest={manifest} client={client} busy={busy} setBusy={setBusy}
          onStatus={setStatus} onGenerated={showChain} />
      )}
      <ClipPicker clips={clips} selected={clipId} onSelect={setClipId} />
      {clipError && <p className="error" role="alert">{clipError}</p>}
      <section className="players">
        <div className="generated" data-testid="generated" data-digest={generated ? motionDigest(generated.motion) : undefined}>
          <Player motion={generated?.motion ?? null} title="Generated"
            caption={generated ? (generated.generatorTitle ? `${generated.generatorTitle} · ${generated.summary}` : generated.summary) : undefined}
            testId="generated-player" />
          <div className="row">
            <label className="field">
              <span>Open a motion or keypoint file (JSON or zip)</span>
              <input type="file" multiple accept=".json,.zip,.bvh,application/json,application/zip" disabled={!manifest} onChange={openFile} />
            </label>
            {generated?.shareUrl && <button type="button" onClick={() => copyLink(generated.shareUrl!)}>Copy link</button>}
          </div>
          {generated && manifest && (
            <EditPanel key={generated.editKey ?? 0} source={generated.edit ?? null} client={client} manifest={manifest}
              imported={generated.edit ? undefined : { motion: generated.motion, prompt: generated.provenance.prompt }}
              onResult={(result, message, edits) => {
                setGenerated((g) => g && { ...g, motion: makeMotion(result.frames, result.fps, manifest.motion.normalisation.y_axis), edits });
                setStatus({ kind: 'idle', message });
              }}
              onError={(message) => setStatus({ kind: 'error', message })} />
          )}
        </div>
        {clip && clipView && (
          <Player motion={clipView} title="Dataset clip" caption={clip.caption} testId="clip-player" />
        )}
      </section>
      {generated && (
        <ExportPanel motion={generated.motion} name={generated.name} extraExports={(framing, stem) => (
          <KeypointExports motion={generated.motion} framing={framing} name={generated.name} stem={stem} onFraming={setExportFraming}
            provenance={withEdits(generated.provenance, generated.edits)} units={generated.units ?? (manifest ? bundleUnits(manifest) : undefined)} caption={generated.provenance.prompt} />
        )} />
      )}
      <HistoryPanel entries={history} current={generated?.historyId ?? null} onRestore={restore} />
      <ReconstructPanel client={client} manifest={manifest} clips={clips} />
    </main>
  );
}
