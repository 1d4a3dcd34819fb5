// Chain and compose: the prompt as the segments the contract's split rules make ("walk forward, then wave
// with the right hand, then bow"; "walk while waving the right hand"), editable (prompt, part prompt, body
// parts, duration; add, remove, reorder), generated as one chain by the masked generator.
import { useEffect, useState } from 'react';
import type { GeneratorSpec, Manifest } from '../contracts/manifest';
import { columnPartNames } from '../contracts/editing';
import type { ChainRequest, GenerateProgress, GenerateResult } from '../engine/api';
import type { EngineClient } from '../worker/client';
import { chainRequest, draftReadings, draftsFromPrompt, draftsProblem, draftTexts, move, withPartText, type SegmentDraft } from './chain';
import { describeError } from './errors';
import { supportsAuto, toRequest, type FormValues } from './settings';
import type { Status } from './StatusLine';
import { useStyleReadings } from './useStyleReadings';

export const CHAIN_UNAVAILABLE = 'Chaining and composing need the masked generator: choose it above.';

interface Props {
  values: FormValues;
  spec: GeneratorSpec | undefined;
  manifest: Manifest | null;
  client: EngineClient | null;
  busy: boolean;
  setBusy: (busy: boolean) => void;
  onStatus: (status: Status) => void;
  onGenerated: (result: GenerateResult, request: ChainRequest) => void;
}

export function ChainPanel({ values, spec, manifest, client, busy, setBusy, onStatus, onGenerated }: Props) {
  const seconds = (): number | 'auto' => (values.duration === 'auto' && spec && supportsAuto(spec) ? 'auto' : values.seconds);
  const [drafts, setDrafts] = useState<SegmentDraft[]>(() => draftsFromPrompt(values.text, seconds()));
  // The list follows the prompt: typing in it re-splits (edits to the list are for the prompt on screen).
  useEffect(() => setDrafts(draftsFromPrompt(values.text, seconds())), [values.text]);
  // Folded until the prompt chains or composes (or the user opens it), so a plain prompt keeps the player near the form.
  const [open, setOpen] = useState(false);
  const chained = drafts.length > 1 || drafts.some((d) => d.part.trim() !== '');
  useEffect(() => {
    if (chained) setOpen(true);
  }, [chained]);

  const masked = spec?.kind === 'masked';
  const tokenizer = spec && manifest?.tokenizers.find((t) => t.id === spec.tokenizer);
  const names = masked && tokenizer ? columnPartNames(tokenizer.joint_groups, tokenizer.columns) : [];
  const canAuto = spec !== undefined && supportsAuto(spec);
  const problem = draftsProblem(drafts);
  // With a style picked, each row shows the style caption the generator will read instead of its prompt.
  const readings = draftReadings(drafts, values.style, useStyleReadings(client, draftTexts(drafts), values.style));
  const update = (i: number, next: SegmentDraft) => setDrafts((ds) => ds.map((d, j) => (j === i ? next : d)));

  async function generate() {
    if (!client || !spec || !masked || problem) return;
    const { text: _text, seconds: _seconds, ...sampling } = toRequest(values, spec);
    const request = chainRequest(drafts, sampling);
    setBusy(true);
    onStatus({ kind: 'busy', message: `Generating a chain of ${drafts.length} segment${drafts.length === 1 ? '' : 's'}…` });
    try {
      const result = await client.chain(request, (p: GenerateProgress) => {
        if (p.stage === 'generate') onStatus({ kind: 'busy', message: `Generating the chain: ${p.done} / ${p.total}` });
        else if (p.stage === 'decode') onStatus({ kind: 'busy', message: 'Decoding the motion…' });
      });
      onGenerated(result, request);
    } catch (err) {
      onStatus({ kind: 'error', message: describeError(err, 'generate') });
    } finally {
      setBusy(false);
    }
  }

  return (
    <details className={`chain-panel${masked ? '' : ' disabled'}`} data-testid="chain-panel" open={open}
      onToggle={(e) => setOpen(e.currentTarget.open)}>
      <summary><h2>Chain and compose</h2> <span className="muted small">{drafts.length} segment{drafts.length === 1 ? '' : 's'}</span></summary>
      <p className="muted small">
        The prompt splits into segments at "then", "after that", "next", commas and numbered steps, and a segment into
        a base and a body-part prompt at "while"; edit them here. Each segment is generated, then the seams between
        them are in-betweened. (Generate above makes one motion from the whole prompt.)
      </p>
      {!masked && <p className="unavailable" data-testid="chain-unavailable">{CHAIN_UNAVAILABLE}</p>}
      <ol className="chain-segments">
        {drafts.map((d, i) => (
          <li key={i} className="chain-segment" data-testid="chain-segment">
            <div className="row">
              <label className="field grow">
                <span>Segment {i + 1}</span>
                <input type="text" value={d.text} aria-label={`Segment ${i + 1} prompt`} onChange={(e) => update(i, { ...d, text: e.target.value })} />
              </label>
              <label className="field grow">
                <span>while (body-part prompt, optional)</span>
                <input type="text" value={d.part} aria-label={`Segment ${i + 1} part prompt`} placeholder="e.g. waving the right hand"
                  onChange={(e) => update(i, withPartText(d, e.target.value))} />
              </label>
              <label className="field">
                <span>Duration</span>
                <span className="inline">
                  <select aria-label={`Segment ${i + 1} duration`} value={d.seconds === 'auto' ? 'auto' : 'seconds'}
                    onChange={(e) => update(i, { ...d, seconds: e.target.value === 'auto' ? 'auto' : values.seconds })}>
                    {canAuto && <option value="auto">auto length</option>}
                    <option value="seconds">fixed length</option>
                  </select>
                  {d.seconds !== 'auto' && (
                    <input type="number" className="seconds" aria-label={`Segment ${i + 1} length (s)`} min={0.2} step={0.2}
                      value={Number.isFinite(d.seconds) ? d.seconds : ''} onChange={(e) => update(i, { ...d, seconds: e.target.valueAsNumber })} />
                  )}
                </span>
              </label>
              <span className="inline">
                <button type="button" aria-label={`Move segment ${i + 1} up`} disabled={i === 0} onClick={() => setDrafts((ds) => move(ds, i, i - 1))}>↑</button>
                <button type="button" aria-label={`Move segment ${i + 1} down`} disabled={i === drafts.length - 1} onClick={() => setDrafts((ds) => move(ds, i, i + 1))}>↓</button>
                <button type="button" aria-label={`Remove segment ${i + 1}`} onClick={() => setDrafts((ds) => ds.filter((_, j) => j !== i))}>✕</button>
              </span>
            </div>
            {(readings[i].text !== null || readings[i].part !== null) && (
              <p className="muted small chain-reads" data-testid="chain-reads">
                {readings[i].text !== null && <span data-testid="chain-reads-text">reads: {readings[i].text}</span>}
                {readings[i].text !== null && readings[i].part !== null && ' · '}
                {readings[i].part !== null && <span data-testid="chain-reads-part">part reads: {readings[i].part}</span>}
              </p>
            )}
            {d.part.trim() !== '' && names.length > 0 && (
              <div className="row chain-parts" data-testid="chain-parts">
                {[...new Set(names)].map((name) => (
                  <label key={name}>
                    <input type="checkbox" checked={d.parts.includes(name)}
                      onChange={(e) => update(i, { ...d, parts: e.target.checked ? names.filter((n) => n === name || d.parts.includes(n)) : d.parts.filter((p) => p !== name) })} />
                    {' '}{name}
                  </label>
                ))}
              </div>
            )}
          </li>
        ))}
      </ol>
      <div className="row">
        <button type="button" onClick={() => setDrafts((ds) => [...ds, { text: '', part: '', parts: [], seconds: seconds() }])}>Add segment</button>
        <button type="button" className="primary" onClick={generate} disabled={!masked || !client || busy || problem !== null}>
          {busy ? 'Working…' : 'Make the chain'}
        </button>
        {masked && problem && drafts.length > 0 && <p className="unavailable" data-testid="chain-problem">{problem}</p>}
      </div>
    </details>
  );
}
