// Editing under the generated player: pick token steps and body parts and regenerate only those with the
// masked generator (everything else keeps its tokens); continue a motion or regenerate it from a step (the
// autoregressive generator by its prefix, the masked one by inpainting the tail); undo/redo over all of it,
// with the frames each edit changed. An imported motion is encoded with the masked generator's tokenizer first.
import { useState } from 'react';
import type { GeneratorSpec, Manifest } from '../contracts/manifest';
import { VALUES_PER_FRAME } from '../contracts/skeleton';
import type { GenerateRequest, GenerateResult } from '../engine/api';
import type { EditProvenance } from '../export/motionJson';
import { resolveSampling } from '../engine/samplingSettings';
import type { EngineClient } from '../worker/client';
import { CompositionTimeline } from './CompositionTimeline';
import { COMPOSITING } from '../contracts/editing';
import {
  canRedo, canUndo, changedFrames, current, editableMask, editedFrames, extendedMap, newStack, partNames, push, redo, stepsFor, undo, type EditStack,
} from './editing';
import { describeError } from './errors';
import type { Motion } from './motion';

/** What an edit starts from: a generator's result and the request that made it. */
export interface EditSource { result: GenerateResult; request: GenerateRequest }

interface EditState extends EditSource {
  changed: { first: number; last: number } | null;
  /** How this state was made from the one before (none for the generation itself). */
  edit?: EditProvenance;
}

interface Props {
  /** The motion on screen when it was generated (null: imported, or nothing). Give the panel a new key per source. */
  source: EditSource | null;
  /** An imported motion, editable once encoded, and the prompt it came with. */
  imported?: { motion: Motion; prompt?: string };
  client: EngineClient | null;
  manifest: Manifest | null;
  /** Shows an edit's (or an undo's) result in the player, with the edits that led to it. */
  onResult: (result: GenerateResult, message: string, edits: EditProvenance[]) => void;
  onError: (message: string) => void;
}

export const EDIT_UNAVAILABLE = 'Span and part editing need a motion made by the masked generator.';
const NO_MOTION = 'Generate a motion, or open one, to edit it.';

/** The edits from the stack's start to its current state. */
function editsOf(stack: EditStack<EditState>): EditProvenance[] {
  return stack.states.slice(0, stack.index + 1).flatMap((s) => (s.edit ? [s.edit] : []));
}

/** Why a masked edit of `steps` steps cannot run: the generator regenerates at most max_tokens steps at a time. */
function windowProblem(spec: GeneratorSpec, steps: number): string | null {
  return steps > spec.max_tokens ? `${spec.title} regenerates at most ${spec.max_tokens} steps at a time; this would be ${steps}.` : null;
}

export function EditPanel({ source, imported, client, manifest, onResult, onError }: Props) {
  const [stack, setStack] = useState<EditStack<EditState> | null>(() => (source ? newStack({ ...source, changed: null }) : null));
  const state = stack && current(stack);
  const timeSteps = state ? state.result.tokens.length / state.result.columns : 0;
  const [start, setStart] = useState(0);
  const [end, setEnd] = useState(timeSteps);
  const [columns, setColumns] = useState<number[]>([]);
  const [text, setText] = useState(source?.request.text ?? imported?.prompt ?? '');
  const [seed, setSeed] = useState((source?.request.seed ?? 0) + 1);
  const [extraSeconds, setExtraSeconds] = useState(2);
  const [busy, setBusy] = useState(false);
  const [jointCompositing, setJointCompositing] = useState(COMPOSITING.default);

  const encoder = manifest?.generators.find((g) => g.kind === 'masked');
  if (!state || !stack) {
    const canEncode = Boolean(imported && encoder && client);
    return (
      <section className="edit-panel disabled" data-testid="edit-panel" aria-disabled={canEncode ? undefined : 'true'}>
        <h2>Edit</h2>
        <p className="muted" data-testid="edit-unavailable">
          {imported ? (encoder ? `An opened motion is edited as ${encoder.title} tokens: encode it first (the player then shows the decoded motion).`
            : 'This bundle has no masked generator to edit an opened motion with.') : NO_MOTION}
        </p>
        {imported && (
          <div className="row">
            <button type="button" disabled={!canEncode || busy} onClick={encodeImported}>{busy ? 'Encoding…' : `Encode for editing (${encoder?.tokenizer ?? 'no tokenizer'})`}</button>
          </div>
        )}
      </section>
    );
  }

  async function encodeImported() {
    if (!client || !manifest || !encoder || !imported) return;
    setBusy(true);
    try {
      const r = await client.reconstruct({ frames: imported.motion.frames, fps: imported.motion.fps, tokenizer: encoder.tokenizer });
      const steps = r.tokens.length / r.columns;
      const defaults = resolveSampling(encoder.defaults);
      const result: GenerateResult = {
        frames: r.motion, frameCount: r.frameCount, fps: r.fps, tokens: r.tokens, columns: r.columns, generator: encoder.id, seed: 0,
        timings: { text_ms: 0, generate_ms: r.timings.encode_ms, decode_ms: r.timings.decode_ms, total_ms: r.timings.total_ms },
      };
      const request: GenerateRequest = {
        text, generator: encoder.id, seconds: r.frameCount / r.fps, seed: 0,
        temperature: defaults.temperature, topK: defaults.topK, topP: defaults.topP, guidance: defaults.guidance, steps: defaults.steps,
      };
      const encoded = newStack<EditState>({ result, request, changed: null, edit: { kind: 'encode', tokenizer: r.tokenizer, token_count: steps } });
      setStack(encoded);
      setEnd(steps);
      onResult(result, `Encoded the opened motion as ${steps} steps of ${r.tokenizer} tokens (MPJPE ${r.mpjpe.toFixed(4)} units`
        + `${r.droppedFrames ? `, last ${r.droppedFrames} frames left out` : ''}); the player shows the decoded motion, which edits start from.`, editsOf(encoded));
    } catch (err) {
      onError(describeError(err, 'reconstruct'));
    } finally {
      setBusy(false);
    }
  }

  const { result, request } = state;
  const spec = manifest?.generators.find((g) => g.id === result.generator);
  const tokenizer = spec && manifest?.tokenizers.find((t) => t.id === spec.tokenizer);
  if (!spec || !tokenizer) return null;
  const masked = spec.kind === 'masked';
  const C = result.columns;
  const names = partNames(tokenizer.joint_groups, C);
  const downsample = tokenizer.downsample;
  const fps = result.fps;
  const lo = Math.min(start, end, timeSteps);
  const hi = Math.min(Math.max(start, end), timeSteps);
  const mask = editableMask(timeSteps, C, { start: lo, end: hi, columns });
  const empty = !mask.some((v) => v === 1);
  const pct = (frame: number) => `${(100 * frame) / result.frameCount}%`;
  const extra = Number.isFinite(extraSeconds) && extraSeconds > 0 ? stepsFor(extraSeconds, fps, downsample) : 0;
  // Masked edits of a map past max_tokens (a chain) run in a max_tokens window; the AR writes whole motions of at most max_tokens.
  const continueProblem = extra === 0 ? 'Give a positive number of seconds to continue by.'
    : masked ? windowProblem(spec, extra)
      : timeSteps + extra > spec.max_tokens ? `Continuing by ${extra} steps would make ${timeSteps + extra}; ${spec.title} writes at most ${spec.max_tokens}.` : null;
  const fromProblem = lo < 1 ? 'Move "From step" past 0 to keep some tokens.' : lo >= timeSteps ? 'Move "From step" before the end.'
    : masked ? windowProblem(spec, timeSteps - lo) : null;
  const spanProblem = !masked ? EDIT_UNAVAILABLE : empty ? 'Select at least one step.' : windowProblem(spec, hi - lo);

  /** `edited`: the body parts the edit regenerates (every column's name for a span, a tail or a continuation). */
  async function run(next: GenerateRequest, edit: Omit<EditProvenance, 'token_count' | 'prompt' | 'seed'>, edited: readonly string[],
    describe: (changed: ReturnType<typeof changedFrames>) => string) {
    if (!client || !stack) return;
    setBusy(true);
    try {
      const made = await client.generate(next);
      // The segments of a chain stay where they were: every edit here keeps the steps before it.
      const shown: GenerateResult = {
        ...made, ...editedFrames(result, made.frames, edited, jointCompositing), ...(result.composition && { composition: result.composition }),
      };
      const changed = changedFrames(result.frames, shown.frames, VALUES_PER_FRAME);
      const pushed = push(stack, { result: shown, request: next, changed, edit: { ...edit, prompt: text, seed, token_count: shown.tokens.length / C } });
      setStack(pushed);
      onResult(shown, describe(changed), editsOf(pushed));
    } catch (err) {
      onError(describeError(err, 'generate'));
    } finally {
      setBusy(false);
    }
  }
  const framesText = (changed: ReturnType<typeof changedFrames>) => (changed ? `frames ${changed.first}-${changed.last} changed.` : 'no frame changed.');
  const base = { ...request, text, seed, prefix: undefined, inpaint: undefined };

  function resampleSpan() {
    const parts = columns.length ? columns.map((c) => names[c]) : names;
    void run({ ...base, tokenCount: undefined, inpaint: { tokens: result.tokens.slice(), editable: mask } },
      { kind: 'resample', start_step: lo, end_step: hi, parts }, parts,
      (changed) => `Edited steps ${lo}-${hi - 1} (${columns.length ? parts.join(', ') : 'all parts'}), seed ${seed}: ${framesText(changed)}`);
  }

  function regenerateFrom() {
    const next: GenerateRequest = masked
      ? { ...base, tokenCount: undefined, inpaint: { tokens: result.tokens.slice(), editable: editableMask(timeSteps, C, { start: lo, end: timeSteps, columns: [] }) } }
      // Autoregressive: the first lo codes written as they are, the rest drawn; a fixed length stays that length.
      : { ...base, prefix: result.tokens.slice(0, lo), tokenCount: request.seconds === 'auto' && request.tokenCount === undefined ? undefined : timeSteps };
    void run(next, { kind: 'resample_from', start_step: lo }, names, (changed) => `Regenerated from step ${lo} (the first ${lo} tokens kept), seed ${seed}: ${framesText(changed)}`);
  }

  function continueMotion() {
    const next: GenerateRequest = masked
      ? { ...base, tokenCount: undefined, inpaint: extendedMap(result.tokens, C, extra) }
      : { ...base, prefix: result.tokens.slice(), tokenCount: timeSteps + extra };
    void run(next, { kind: 'continue', start_step: timeSteps, end_step: timeSteps + extra }, names, () => `Continued by ${extra} steps (${(extra * downsample / fps).toFixed(1)} s); every earlier token kept, seed ${seed}.`);
  }

  function move(next: EditStack<EditState>, verb: string) {
    setStack(next);
    onResult(current(next).result, `${verb}: edit ${next.index} of ${next.states.length - 1}.`, editsOf(next));
  }

  const changed = state.changed;
  return (
    <section className="edit-panel" data-testid="edit-panel" data-tokens={Array.from(result.tokens).join(',')}
      data-columns={C} data-edit-index={stack.index} data-generator-kind={spec.kind}>
      <h2>Edit</h2>
      {result.composition && (
        <CompositionTimeline composition={result.composition} columnNames={names} frameCount={result.frameCount}
          onSelect={masked ? (from, to, cols) => { setStart(from); setEnd(to); setColumns([...cols]); } : undefined} />
      )}
      <div className="edit-timeline" data-testid="edit-timeline" aria-hidden="true">
        <div className="edit-selection" style={{ left: pct(lo * downsample), width: pct(((masked ? hi : timeSteps) - lo) * downsample) }} />
        {changed && (
          <div className="edit-changed" data-testid="edit-changed-band"
            style={{ left: pct(changed.first), width: pct(changed.last - changed.first + 1) }} />
        )}
      </div>
      <p className="muted" data-testid="edit-changed">
        {changed ? `frames ${changed.first}-${changed.last} changed` : stack.index > 0 ? 'no frame changed' : 'no edits yet'}
      </p>
      {!masked && <p className="muted" data-testid="edit-unavailable">{EDIT_UNAVAILABLE}</p>}
      <div className="row">
        <label className="field">
          <span>From step {lo} ({((lo * downsample) / fps).toFixed(2)} s)</span>
          <input type="range" min={0} max={timeSteps} step={1} value={Math.min(start, timeSteps)} aria-label="Edit from step"
            onChange={(e) => setStart(Number(e.target.value))} />
        </label>
        <label className="field">
          <span>To step {hi} ({((hi * downsample) / fps).toFixed(2)} s)</span>
          <input type="range" min={0} max={timeSteps} step={1} value={Math.min(end, timeSteps)} aria-label="Edit to step" disabled={!masked}
            title={masked ? undefined : EDIT_UNAVAILABLE} onChange={(e) => setEnd(Number(e.target.value))} />
        </label>
      </div>
      <fieldset className="field" disabled={!masked} title={masked ? undefined : 'One autoregressive token covers the whole body.'}>
        <legend>Body parts (none ticked: all)</legend>
        <div className="row">
          {names.map((name, c) => (
            <label key={c}>
              <input type="checkbox" checked={columns.includes(c)}
                onChange={(e) => setColumns((cols) => (e.target.checked ? [...cols, c].sort((a, b) => a - b) : cols.filter((x) => x !== c)))} />
              {' '}{name}
            </label>
          ))}
        </div>
        <label title="The decoder mixes the columns, so regenerating one part's tokens moves the others' joints a little. Ticked: the joints outside the edited parts stay exactly where they were and the edited parts are re-attached to them (contracts/README.md, Joint compositing). Unticked: the whole motion as decoded.">
          <input type="checkbox" checked={jointCompositing} data-testid="edit-joint-compositing"
            onChange={(e) => setJointCompositing(e.target.checked)} />
          {' '}Joint compositing: keep the other parts' joints
        </label>
      </fieldset>
      <div className="row">
        <label className="field wide">
          <span>Prompt for the edit</span>
          <input type="text" value={text} aria-label="Edit prompt" onChange={(e) => setText(e.target.value)} />
        </label>
        <label className="field">
          <span>Edit variant</span>
          <input type="number" value={seed} aria-label="Edit variant" onChange={(e) => setSeed(Math.trunc(Number(e.target.value)) || 0)} />
        </label>
      </div>
      <div className="row">
        <button type="button" onClick={resampleSpan} disabled={busy || spanProblem !== null || !client || !text.trim()}
          title={spanProblem ?? undefined}>Resample selection</button>
        <button type="button" onClick={regenerateFrom} disabled={busy || fromProblem !== null || !client || !text.trim()}
          title={fromProblem ?? `Keep steps 0-${lo - 1}, write the rest again`}>Resample from step {lo}</button>
        <label className="field">
          <span>Continue by (s)</span>
          <input type="number" min={0.2} step={0.2} value={Number.isFinite(extraSeconds) ? extraSeconds : ''} aria-label="Continue by (s)"
            onChange={(e) => setExtraSeconds(e.target.valueAsNumber)} />
        </label>
        <button type="button" onClick={continueMotion} disabled={busy || continueProblem !== null || !client || !text.trim()}
          title={continueProblem ?? undefined}>Continue</button>
        <button type="button" onClick={() => move(undo(stack), 'Undone')} disabled={busy || !canUndo(stack)}>Undo</button>
        <button type="button" onClick={() => move(redo(stack), 'Redone')} disabled={busy || !canRedo(stack)}>Redo</button>
      </div>
      {(spanProblem || fromProblem || continueProblem) && (
        <ul className="muted small edit-reasons" data-testid="edit-reasons">
          {spanProblem && <li>Resample selection: {spanProblem}</li>}
          {fromProblem && <li>Resample from step {lo}: {fromProblem}</li>}
          {continueProblem && <li>Continue: {continueProblem}</li>}
        </ul>
      )}
    </section>
  );
}
