// Span and part editing under the generated player: pick token steps and body parts, regenerate only those
// with the masked generator (everything else keeps its tokens), undo/redo, and see which frames changed.
import { useState } from 'react';
import type { Manifest } from '../contracts/manifest';
import { VALUES_PER_FRAME } from '../contracts/skeleton';
import type { GenerateRequest, GenerateResult } from '../engine/api';
import type { EngineClient } from '../worker/client';
import {
  canRedo, canUndo, changedFrames, current, editableMask, newStack, partNames, push, redo, undo, type EditStack,
} from './editing';
import { describeError } from './errors';

/** What an edit starts from: a masked generator's result and the request that made it. */
export interface EditSource { result: GenerateResult; request: GenerateRequest }

interface EditState { result: GenerateResult; changed: { first: number; last: number } | null }

interface Props {
  /** null: the motion on screen cannot be edited (not from a masked generator). Give the panel a new key per source. */
  source: EditSource | null;
  client: EngineClient | null;
  manifest: Manifest | null;
  /** Shows an edit's (or an undo's) result in the player. */
  onResult: (result: GenerateResult, message: string) => void;
  onError: (message: string) => void;
}

export const EDIT_UNAVAILABLE = 'Editing needs a motion made by the masked generator.';

export function EditPanel({ source, client, manifest, onResult, onError }: Props) {
  const [stack, setStack] = useState<EditStack<EditState> | null>(() => (source ? newStack({ result: source.result, changed: null }) : null));
  const timeSteps = source ? source.result.tokens.length / source.result.columns : 0;
  const [start, setStart] = useState(0);
  const [end, setEnd] = useState(timeSteps);
  const [columns, setColumns] = useState<number[]>([]);
  const [text, setText] = useState(source?.request.text ?? '');
  const [seed, setSeed] = useState((source?.request.seed ?? 0) + 1);
  const [busy, setBusy] = useState(false);

  const spec = source && manifest?.generators.find((g) => g.id === source.result.generator);
  const tokenizer = spec && manifest?.tokenizers.find((t) => t.id === spec.tokenizer);
  if (!source || !stack || !spec || spec.kind !== 'masked' || !tokenizer) {
    return (
      <section className="edit-panel disabled" data-testid="edit-panel" aria-disabled="true">
        <h2>Edit a span or body part</h2>
        <p className="muted" data-testid="edit-unavailable">{EDIT_UNAVAILABLE}</p>
      </section>
    );
  }

  const state = current(stack);
  const { result } = state;
  const C = result.columns;
  const names = partNames(tokenizer.joint_groups, C);
  const downsample = tokenizer.downsample;
  const fps = result.fps;
  const lo = Math.min(start, end);
  const hi = Math.max(start, end);
  const mask = editableMask(timeSteps, C, { start: lo, end: hi, columns });
  const empty = !mask.some((v) => v === 1);
  const pct = (frame: number) => `${(100 * frame) / result.frameCount}%`;

  async function regenerate() {
    if (!client || !source) return;
    setBusy(true);
    try {
      const request: GenerateRequest = {
        ...source.request, text, seed, tokenCount: timeSteps, inpaint: { tokens: result.tokens.slice(), editable: mask },
      };
      const next = await client.generate(request);
      const changed = changedFrames(result.frames, next.frames, VALUES_PER_FRAME);
      setStack((s) => (s ? push(s, { result: next, changed }) : s));
      onResult(next, `Edited steps ${lo}-${hi - 1} (${columns.length ? columns.map((c) => names[c]).join(', ') : 'all parts'}), seed ${seed}: `
        + (changed ? `frames ${changed.first}-${changed.last} changed.` : 'no frame changed.'));
    } catch (err) {
      onError(describeError(err, 'generate'));
    } finally {
      setBusy(false);
    }
  }

  function move(next: EditStack<EditState>, verb: string) {
    setStack(next);
    onResult(current(next).result, `${verb}: edit ${next.index} of ${next.states.length - 1}.`);
  }

  const changed = state.changed;
  return (
    <section className="edit-panel" data-testid="edit-panel" data-tokens={Array.from(result.tokens).join(',')}
      data-columns={C} data-edit-index={stack.index}>
      <h2>Edit a span or body part</h2>
      <div className="edit-timeline" data-testid="edit-timeline" aria-hidden="true">
        <div className="edit-selection" style={{ left: pct(lo * downsample), width: pct((hi - lo) * downsample) }} />
        {changed && (
          <div className="edit-changed" data-testid="edit-changed-band"
            style={{ left: pct(changed.first), width: pct(changed.last - changed.first + 1) }} />
        )}
      </div>
      <p className="muted" data-testid="edit-changed">
        {changed ? `frames ${changed.first}-${changed.last} changed` : stack.index > 0 ? 'no frame changed' : 'no edits yet'}
      </p>
      <div className="row">
        <label className="field">
          <span>From step {lo} ({((lo * downsample) / fps).toFixed(2)} s)</span>
          <input type="range" min={0} max={timeSteps} step={1} value={start} aria-label="Edit from step"
            onChange={(e) => setStart(Number(e.target.value))} />
        </label>
        <label className="field">
          <span>To step {hi} ({((hi * downsample) / fps).toFixed(2)} s)</span>
          <input type="range" min={0} max={timeSteps} step={1} value={end} aria-label="Edit to step"
            onChange={(e) => setEnd(Number(e.target.value))} />
        </label>
      </div>
      <fieldset className="field">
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
        <button type="button" onClick={regenerate} disabled={busy || empty || !client || !text.trim()}>Resample selection</button>
        <button type="button" onClick={() => move(undo(stack), 'Undone')} disabled={busy || !canUndo(stack)}>Undo</button>
        <button type="button" onClick={() => move(redo(stack), 'Redone')} disabled={busy || !canRedo(stack)}>Redo</button>
      </div>
    </section>
  );
}
