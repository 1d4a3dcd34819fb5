// Under the prompt: how the bundle reads it ("Understood as: walking backward, tired (0.82)"), and, when the
// prompt is unlike anything the models were trained on (or not English), a plain warning, what the models
// know, and the nearest known prompts as one-click suggestions. Generating stays possible either way.
import { useEffect, useState } from 'react';
import type { Understood } from '../engine/api';
import { understoodLine } from '../engine/understanding';
import type { EngineClient } from '../worker/client';
import examples from './examplePrompts.json';

/** Typing pauses this long before the prompt is read (one text-encoder run, a few ms to tens of ms). */
export const DEBOUNCE_MS = 350;

export interface UnderstoodAsProps {
  client: EngineClient | null;
  /** The bundle is loaded (the worker can encode text). */
  ready: boolean;
  text: string;
  /** A suggestion or example was picked: it becomes the prompt. */
  onPick: (text: string) => void;
  /** The style menu's pick ('' = the style the prompt names). */
  style: string;
  onStyle: (style: string) => void;
}

/** The style menu: a picked style makes the generator read the understood content's style caption (engine/understanding.ts). */
function StyleMenu({ u, style, onStyle }: { u: Understood; style: string; onStyle: (style: string) => void }) {
  const fromPrompt = `from the prompt${u.styleLabel ? ` (${u.styleLabel})` : ''}`;
  const unknown = style !== '' && !u.styles.some((s) => s.id === style);
  return (
    <label className="style-menu">
      <span className="muted">Style: </span>
      <select value={style} onChange={(e) => onStyle(e.target.value)} data-testid="style-menu">
        <option value="">{fromPrompt}</option>
        {unknown && <option value={style}>{style} (not in this bundle)</option>}
        {u.styles.map((s) => <option key={s.id} value={s.id}>{s.label}</option>)}
      </select>
      {style !== '' && !unknown && <span className="muted"> — generates “{u.contentLabel}” in this style, from the caption the models were trained with</span>}
    </label>
  );
}

export function UnderstoodAs({ client, ready, text, onPick, style, onStyle }: UnderstoodAsProps) {
  const [read, setRead] = useState<{ text: string; understood: Understood | null } | null>(null);
  const prompt = text.trim();

  useEffect(() => {
    if (!client || !ready || !prompt) return;
    let current = true;
    const timer = setTimeout(() => {
      client.understand(text).then(
        (understood) => current && setRead({ text, understood }),
        // A prompt the encoder refuses (too long) gets its message from Generate; nothing to show here.
        () => current && setRead({ text, understood: null }),
      );
    }, DEBOUNCE_MS);
    return () => {
      current = false;
      clearTimeout(timer);
    };
  }, [client, ready, prompt, text]);

  const pickButtons = (prompts: string[]) => (
    <span className="suggestions">
      {prompts.map((p) => (
        <button key={p} type="button" className="suggestion" onClick={() => onPick(p)}>{p}</button>
      ))}
    </span>
  );

  if (!ready) return null;
  if (!prompt) {
    return (
      <div className="understood" data-testid="examples">
        <span className="muted">Try: </span>{pickButtons(examples.prompts.map((p) => p.text))}
      </div>
    );
  }
  const u = read?.text === text ? read.understood : null;
  if (!u) return <div className="understood muted" data-testid="understood" aria-live="polite">&nbsp;</div>;
  if (u.inDomain) {
    return (
      <div className="understood" data-testid="understood" data-in-domain="true" aria-live="polite">
        <span className="muted">Understood as: </span>{understoodLine(u)}
        {u.weak && <span className="muted"> — this motion had very few training clips, so results vary.</span>}
        <div><StyleMenu u={u} style={style} onStyle={onStyle} /></div>
      </div>
    );
  }
  return (
    <div className="understood out-of-domain" data-testid="understood" data-in-domain="false" role="status" aria-live="polite">
      <p>
        {u.english
          ? 'This model was not trained on motion like this prompt, so what it makes will not follow it.'
          : 'This prompt does not look English, and the text encoder only reads English.'}
        {' '}Nearest known motion: {understoodLine(u)}. You can still generate.
      </p>
      <p className="muted">It knows: {u.known.join(', ')}.</p>
      <p><span className="muted">Try: </span>{pickButtons(u.suggestions)}</p>
      <p><StyleMenu u={u} style={style} onStyle={onStyle} /></p>
    </div>
  );
}
