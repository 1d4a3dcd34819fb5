// The chain split (a prompt into segments) and the compose split (a segment into a base and a body-part
// prompt), to the letter of contracts/README.md ("Editing, chaining and composing"), so the app shows the
// segments export/motionscribe/editing.py would make. Pinned by tests/fixtures/golden/prompt_split.json.
import { BODY_PARTS, CHAIN, COMPOSE } from '../contracts/editing';

const END_PUNCTUATION = new Set(CHAIN.end_punctuation);
const STEP_MARKER = /^\(?[0-9]{1,2}[.)]$/;

function words(text: string): string[] {
  return text.split(/\s+/).filter((w) => w !== '');
}

function stripEndPunctuation(word: string): string {
  let end = word.length;
  while (end > 0 && END_PUNCTUATION.has(word[end - 1])) end--;
  return word.slice(0, end);
}

/** A word's key: lowercased, trailing end punctuation removed. */
export function wordKey(word: string): string {
  return stripEndPunctuation(word).toLowerCase();
}

const phraseKeys = (phrase: string) => words(phrase).map((w) => w.toLowerCase());
const CHAIN_SEPARATORS = CHAIN.separators.map(phraseKeys);
const COMPOSE_SEPARATORS = COMPOSE.separators.map(phraseKeys);
const LEADING = new Set(CHAIN.leading_words);
const TRAILING = new Set(CHAIN.trailing_words);

/** Whether `phrase` (keys) matches the words' keys from index `at`. */
function matchesAt(keys: readonly string[], at: number, phrase: readonly string[]): boolean {
  if (at + phrase.length > keys.length) return false;
  return phrase.every((p, k) => keys[at + k] === p);
}

function firstMatch(keys: readonly string[], at: number, phrases: readonly (readonly string[])[]): readonly string[] | undefined {
  return phrases.find((p) => matchesAt(keys, at, p));
}

/** Drops leading and trailing filler words and trailing punctuation, repeatedly ("walk and ." is "walk"). */
function cleanSegment(segment: string[]): string {
  const kept = [...segment];
  for (;;) {
    if (kept.length && LEADING.has(wordKey(kept[0]))) kept.shift();
    else if (kept.length && stripEndPunctuation(kept[kept.length - 1]) === '') kept.pop();
    else if (kept.length && TRAILING.has(wordKey(kept[kept.length - 1]))) kept.pop();
    else break;
  }
  if (kept.length > 0) kept[kept.length - 1] = stripEndPunctuation(kept[kept.length - 1]);
  return kept.join(' ');
}

/** A prompt's chain segments (at least one when the text has a word; none for blank text). */
export function chainSplit(text: string): string[] {
  const ws = words(text);
  const keys = ws.map(wordKey);
  const markersEndSegments = ws.filter((w) => STEP_MARKER.test(w)).length >= 2;
  const segments: string[][] = [];
  let current: string[] = [];
  const flush = () => {
    segments.push(current);
    current = [];
  };
  for (let i = 0; i < ws.length;) {
    const w = ws[i];
    const marker = STEP_MARKER.test(w);
    if (marker && markersEndSegments) {
      flush();
      i += 1;
      continue;
    }
    const separator = firstMatch(keys, i, CHAIN_SEPARATORS);
    if (separator) {
      flush();
      i += separator.length;
      continue;
    }
    current.push(w);
    if (!marker && END_PUNCTUATION.has(w[w.length - 1])) flush();
    i += 1;
  }
  flush();
  return segments.map(cleanSegment).filter((s) => s !== '');
}

export interface ComposeSplit {
  base: string;
  /** The body-part prompt, or null when the segment has none. */
  part: string | null;
  /** Body-part names (contracts/editing.json body_parts, in that order); empty without a part. */
  parts: string[];
}

/** The body parts a part prompt names, by compose.parts; none named: default_parts. */
export function partsNamed(partText: string): string[] {
  const keys = words(partText).map(wordKey);
  const claimed = new Uint8Array(keys.length);
  const named = new Set<string>();
  for (const rule of COMPOSE.parts) {
    for (const phrase of rule.phrases.map(phraseKeys)) {
      for (let at = 0; at + phrase.length <= keys.length; at++) {
        if (!matchesAt(keys, at, phrase)) continue;
        if (claimed.subarray(at, at + phrase.length).some((c) => c === 1)) continue;
        claimed.fill(1, at, at + phrase.length);
        rule.parts.forEach((p) => named.add(p));
      }
    }
  }
  const chosen = named.size > 0 ? named : new Set(COMPOSE.default_parts);
  return BODY_PARTS.map((p) => p.name).filter((name) => chosen.has(name));
}

/** One segment into base and part at the first compose separator ("while", ...). */
export function composeSplit(text: string): ComposeSplit {
  const ws = words(text);
  const keys = ws.map(wordKey);
  for (let i = 0; i < ws.length; i++) {
    const separator = firstMatch(keys, i, COMPOSE_SEPARATORS);
    if (!separator) continue;
    const base = ws.slice(0, i).join(' ');
    const part = ws.slice(i + separator.length).join(' ');
    if (base === '' || part === '') break;
    return { base, part, parts: partsNamed(part) };
  }
  return { base: ws.join(' '), part: null, parts: [] };
}
