// How a prompt was understood: the known caption nearest to its sentence embedding, that caption's content
// and style, and whether the prompt lies inside what the bundle was trained on. The rule is written once,
// in export/motionscribe/understanding.py (its docstring); this is its TypeScript side, held to it by
// tests/web/understanding.test.ts on the Python golden (tests/fixtures/golden/understanding.json). The
// style menu's rule (a picked style makes the generator read the style caption) is written there too.
import type { Manifest } from '../contracts/manifest';
import type { StyleOption, Understood } from './api';
import { LoadError, type Loader } from './loader';
import { measurePhase } from './phases';

export const UNDERSTANDING_FORMAT = 'motionscribe-understanding';
const SUGGESTIONS = 3;

interface Labelled { id: string; label: string; clips: number }
export interface UnderstandingFile {
  format: string;
  version: number;
  threshold: number;
  weak_below_clips: number;
  /** phrase: the content's present-tense phrase of the style caption ("walks backward"). */
  contents: (Labelled & { weak: boolean; phrase: string })[];
  /** adverb: the style's words of the style caption ("wearily"). */
  styles: (Labelled & { adverb: string })[];
  language: { non_latin_above: number; english: string[]; foreign: string[] };
  exemplars: {
    texts: string[]; content: number[]; style: number[];
    embeddings: { dtype: string; encoding: string; shape: [number, number]; data: string };
  };
}

export class UnderstandingError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'UnderstandingError';
  }
}

/** Lower-cased runs of Unicode letters (Python: str.isalpha runs). */
export function letters(text: string): string[] {
  return text.toLowerCase().match(/\p{L}+/gu) ?? [];
}

function decodeFloat32(base64: string, count: number): Float64Array {
  const binary = atob(base64);
  if (binary.length !== count * 4) throw new UnderstandingError(`understanding exemplars: ${binary.length} bytes, expected ${count * 4}`);
  const view = new DataView(new ArrayBuffer(binary.length));
  for (let i = 0; i < binary.length; i++) view.setUint8(i, binary.charCodeAt(i));
  const out = new Float64Array(count);
  for (let i = 0; i < count; i++) out[i] = view.getFloat32(4 * i, true);
  return out;
}

export class Understanding {
  readonly threshold: number;
  readonly known: string[];
  private readonly embeddings: Float64Array;
  private readonly rows: number;
  private readonly hidden: number;
  private readonly english: Set<string>;
  private readonly foreign: Set<string>;

  constructor(readonly file: UnderstandingFile) {
    if (file?.format !== UNDERSTANDING_FORMAT) {
      throw new UnderstandingError(`Not an understanding file (format ${JSON.stringify(file?.format)}, expected "${UNDERSTANDING_FORMAT}")`);
    }
    const ex = file.exemplars;
    const [rows, hidden] = ex.embeddings.shape;
    if (ex.embeddings.dtype !== 'float32' || ex.embeddings.encoding !== 'base64') {
      throw new UnderstandingError('understanding exemplars: expected base64 float32 embeddings');
    }
    if (ex.texts.length !== rows || ex.content.length !== rows || ex.style.length !== rows) {
      throw new UnderstandingError('understanding exemplars: texts, content, style and embeddings differ in length');
    }
    const missing = [...file.contents.filter((c) => typeof c.phrase !== 'string'), ...file.styles.filter((st) => typeof st.adverb !== 'string')];
    if (missing.length > 0) {
      throw new UnderstandingError(`understanding file: no style-menu phrase or adverb for ${missing.map((m) => m.id).join(', ')} (rebuild it: python -m motionscribe.eval.understanding)`);
    }
    this.rows = rows;
    this.hidden = hidden;
    this.embeddings = decodeFloat32(ex.embeddings.data, rows * hidden);
    this.threshold = file.threshold;
    this.known = file.contents.map((c) => c.label);
    this.english = new Set(file.language.english);
    this.foreign = new Set(file.language.foreign);
  }

  /** The style menu's choices, in the file's order. */
  get styles(): StyleOption[] {
    return this.file.styles.map(({ id, label }) => ({ id, label }));
  }

  /** The style menu's conditioning text for `content` in `style` (ids), e.g. 'A person walks backward wearily.' */
  styleCaption(content: string, style: string): string {
    const phrase = this.file.contents.find((c) => c.id === content)?.phrase;
    const adverb = this.file.styles.find((st) => st.id === style)?.adverb;
    if (phrase === undefined) throw new UnderstandingError(`Unknown content "${content}"`);
    if (adverb === undefined) throw new UnderstandingError(`Unknown style "${style}"; this bundle knows: ${this.file.styles.map((st) => st.id).join(', ')}`);
    return `A person ${phrase} ${adverb}.`;
  }

  /** What the generator reads for `text`: the text itself, or with a picked `style` the style caption of its understood content (`understood`: this file's reading of it). */
  conditioning(text: string, understood: Understood, style: string | undefined): string {
    return style === undefined ? text : this.styleCaption(understood.content, style);
  }

  /** False for a prompt with a letter past non_latin_above, or with more foreign than English function words. */
  isEnglish(text: string): boolean {
    for (const ch of text) {
      if (ch.codePointAt(0)! > this.file.language.non_latin_above && /\p{L}/u.test(ch)) return false;
    }
    const words = letters(text);
    const foreign = words.filter((w) => this.foreign.has(w)).length;
    return !(foreign > 0 && foreign > words.filter((w) => this.english.has(w)).length);
  }

  /** Cosine of `embedding` (L2-normalised) to each exemplar: float64 sums in ascending index. */
  similarities(embedding: ArrayLike<number>): Float64Array {
    if (embedding.length !== this.hidden) {
      throw new UnderstandingError(`Sentence embedding has ${embedding.length} values; the understanding file has ${this.hidden}`);
    }
    const out = new Float64Array(this.rows);
    for (let r = 0; r < this.rows; r++) {
      let sum = 0;
      const base = r * this.hidden;
      for (let h = 0; h < this.hidden; h++) sum += this.embeddings[base + h] * embedding[h];
      out[r] = sum;
    }
    return out;
  }

  understand(text: string, embedding: ArrayLike<number>): Understood {
    const sims = this.similarities(embedding);
    // Descending similarity, lowest index first on ties (Python: argsort(-sims, kind="stable")).
    const order = Array.from(sims.keys()).sort((a, b) => sims[b] - sims[a] || a - b);
    const best = order[0];
    const { texts, content: contentOf, style: styleOf } = this.file.exemplars;
    const content = this.file.contents[contentOf[best]];
    const style = styleOf[best] >= 0 ? this.file.styles[styleOf[best]] : null;
    const suggestions: string[] = [];
    const seen = new Set<number>();
    for (const i of order) {
      if (seen.has(contentOf[i])) continue;
      seen.add(contentOf[i]);
      suggestions.push(texts[i]);
      if (suggestions.length === SUGGESTIONS) break;
    }
    const english = this.isEnglish(text);
    const score = sims[best];
    return {
      content: content.id, contentLabel: content.label, style: style?.id ?? null, styleLabel: style?.label ?? null,
      score, english, inDomain: english && score >= this.threshold, weak: content.weak, nearest: texts[best],
      suggestions, known: this.known, styles: this.styles,
    };
  }
}

/** 'walking backward, tired (0.82)', as motionscribe.understanding.UnderstoodAs.line. */
export function understoodLine(u: Understood): string {
  const parts = [u.contentLabel, ...(u.styleLabel ? [u.styleLabel] : [])];
  return `${parts.join(', ')} (${u.score.toFixed(2)}${u.weak ? ', weakly supported' : ''})`;
}

/**
 * The bundle's understanding file (manifest `understanding`), or null when the bundle has none. Its size and
 * sha256 were checked with the other bundle files (manifestLoader.ts); the size check here guards a file
 * changed since.
 */
export async function loadUnderstanding(manifest: Manifest, manifestLocation: string, loader: Loader): Promise<Understanding | null> {
  const entry = manifest.understanding;
  if (!entry) return null;
  const location = loader.resolve(manifestLocation, entry.file);
  const bytes = await loader.read(location);
  const start = performance.now();
  if (bytes.length !== entry.bytes) {
    throw new LoadError(`${entry.file} is ${bytes.length} bytes, the manifest says ${entry.bytes}: damaged or from another bundle version`, location);
  }
  let json: UnderstandingFile;
  try {
    json = JSON.parse(new TextDecoder().decode(bytes)) as UnderstandingFile;
  } catch (err) {
    throw new LoadError(`${entry.file} is not valid JSON (${(err as Error).message})`, location);
  }
  try {
    return new Understanding(json);
  } catch (err) {
    throw new LoadError(`${entry.file}: ${(err as Error).message}`, location);
  } finally {
    measurePhase('understanding parse', start);
  }
}
