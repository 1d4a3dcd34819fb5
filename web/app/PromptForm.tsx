// The prompt, generator, duration, seed and sampling settings, and the Generate button.
import { useId, type FormEvent } from 'react';
import type { GeneratorSpec } from '../contracts/manifest';
import { randomSeed, samplingFields, supportsAuto, type FormValues } from './settings';

export interface PromptFormProps {
  values: FormValues;
  onChange: (values: FormValues) => void;
  generators: GeneratorSpec[];
  maxSeconds: number;
  canGenerate: boolean;
  /** Why Generate is off, when the reason is the bundle's (shown beside the button). */
  unavailable?: string;
  busy: boolean;
  onGenerate: () => void;
}

function NumberField({ label, value, onChange, min, max, step, disabled }: {
  label: string; value: number; onChange: (v: number) => void; min?: number; max?: number; step?: number; disabled?: boolean;
}) {
  return (
    <label className="field">
      <span>{label}</span>
      <input type="number" value={Number.isFinite(value) ? value : ''} min={min} max={max} step={step} disabled={disabled}
        onChange={(e) => onChange(e.target.valueAsNumber)} />
    </label>
  );
}

export function PromptForm({ values, onChange, generators, maxSeconds, canGenerate, unavailable, busy, onGenerate }: PromptFormProps) {
  const spec = generators.find((g) => g.id === values.generator);
  const seedId = useId();
  const set = <K extends keyof FormValues>(key: K, value: FormValues[K]) => onChange({ ...values, [key]: value });
  const submit = (e: FormEvent) => {
    e.preventDefault();
    if (canGenerate && !busy) onGenerate();
  };
  const auto = values.duration === 'auto' && spec !== undefined && supportsAuto(spec);
  return (
    // noValidate: the browser's step check refused valid settings (top-p 0.95 is off the 0.01 + 0.05k grid) without
    // a visible message; the engine checks every setting and says what is wrong.
    <form className="prompt-form" onSubmit={submit} noValidate>
      <label className="field wide">
        <span>Describe a motion</span>
        <textarea
          value={values.text}
          rows={3}
          placeholder="a person walks forward, turns around and waves"
          onChange={(e) => set('text', e.target.value)}
          onKeyDown={(e) => {
            if (e.key === 'Enter' && (e.ctrlKey || e.metaKey)) submit(e);
          }}
        />
      </label>
      <div className="row">
        <label className="field">
          <span>Generator</span>
          <select value={values.generator} disabled={generators.length === 0}
            onChange={(e) => {
              const next = generators.find((g) => g.id === e.target.value);
              onChange({ ...values, generator: e.target.value, ...(next ? samplingFields(next.defaults) : {}) });
            }}>
            {generators.map((g) => (
              <option key={g.id} value={g.id}>{g.title} ({g.kind})</option>
            ))}
          </select>
        </label>
        <fieldset className="field duration">
          <legend>Duration</legend>
          <label>
            <input type="radio" name="duration" checked={auto} disabled={!spec || !supportsAuto(spec)}
              onChange={() => set('duration', 'auto')} /> auto
          </label>
          {/* The radio's own label, apart from the seconds field: wrapped together, the radio was named by the field's value. */}
          <label>
            <input type="radio" name="duration" checked={!auto} onChange={() => set('duration', 'seconds')} /> fixed
          </label>
          <label>
            <input type="number" aria-label="Seconds" value={Number.isFinite(values.seconds) ? values.seconds : ''} min={0.2}
              max={maxSeconds} step={0.2} disabled={auto}
              onChange={(e) => set('seconds', e.target.valueAsNumber)} /> s
          </label>
        </fieldset>
        {/* The button sits outside the label, so it does not become part of the seed field's name. */}
        <div className="field seed">
          <label htmlFor={seedId}>Seed</label>
          <span className="inline">
            <input id={seedId} type="number" value={Number.isFinite(values.seed) ? values.seed : ''} step={1}
              onChange={(e) => set('seed', e.target.valueAsNumber)} />
            <button type="button" className="small" onClick={() => set('seed', randomSeed())}>Random seed</button>
          </span>
        </div>
      </div>
      <details className="advanced">
        <summary>Sampling</summary>
        <div className="row">
          <NumberField label="Temperature" value={values.temperature} min={0} step={0.1} onChange={(v) => set('temperature', v)} />
          <NumberField label="Top-k (0 = all)" value={values.topK} min={0} step={1} onChange={(v) => set('topK', v)} />
          <NumberField label="Top-p" value={values.topP} min={0.01} max={1} step={0.05} onChange={(v) => set('topP', v)} />
          <NumberField label="Guidance" value={values.guidance} min={0} step={0.5} onChange={(v) => set('guidance', v)} />
          <NumberField label="Steps" value={values.steps} min={1} step={1} disabled={spec?.kind !== 'masked'}
            onChange={(v) => set('steps', v)} />
        </div>
      </details>
      <div className="row">
        {/* Busy is aria-disabled, not disabled: a disabled button drops keyboard focus to the page top. */}
        <button type="submit" className="primary" disabled={!canGenerate} aria-disabled={busy}>{busy ? 'Generating…' : 'Generate'}</button>
        {unavailable && <p className="unavailable" role="note" data-testid="no-generator">{unavailable}</p>}
      </div>
    </form>
  );
}
