// The chain / compose panel's pure parts: a prompt split into editable segment drafts (the contract's split
// rules), drafts into an engine ChainRequest, what each segment's row says the generator reads, and a result's
// composition into timeline rows.
import { CHAIN } from '../contracts/editing';
import type { ChainRequest, ChainSegment, Composition } from '../engine/api';
import { chainSplit, composeSplit, partsNamed } from '../engine/promptSplit';

export interface SegmentDraft {
  text: string;
  /** The body-part prompt ('' = none). */
  part: string;
  /** Body-part names the part prompt regenerates. */
  parts: string[];
  seconds: number | 'auto';
}

/** The segments a prompt splits into, each with its compose split, at `seconds` each. */
export function draftsFromPrompt(text: string, seconds: number | 'auto'): SegmentDraft[] {
  return chainSplit(text).map((segment) => {
    const split = composeSplit(segment);
    return { text: split.base, part: split.part ?? '', parts: split.parts, seconds };
  });
}

/** A draft whose part prompt changed: its body parts follow what the new text names. */
export function withPartText(draft: SegmentDraft, part: string): SegmentDraft {
  return { ...draft, part, parts: part.trim() ? partsNamed(part) : [] };
}

/** Why these drafts cannot be generated as they are, or null. */
export function draftsProblem(drafts: readonly SegmentDraft[]): string | null {
  if (drafts.length === 0) return 'Type a prompt, or add a segment.';
  if (drafts.length > CHAIN.max_segments) return `At most ${CHAIN.max_segments} segments can be chained; this has ${drafts.length}. Join or remove some.`;
  const blank = drafts.findIndex((d) => !d.text.trim());
  if (blank >= 0) return `Segment ${blank + 1} has no prompt.`;
  const noParts = drafts.findIndex((d) => d.part.trim() && d.parts.length === 0);
  if (noParts >= 0) return `Segment ${noParts + 1}'s part prompt has no body part ticked.`;
  return null;
}

export function chainRequest(drafts: readonly SegmentDraft[], base: Omit<ChainRequest, 'segments'>): ChainRequest {
  const segments: ChainSegment[] = drafts.map((d) => ({
    text: d.text.trim(), seconds: d.seconds,
    ...(d.part.trim() && { part: { text: d.part.trim(), parts: [...d.parts] } }),
  }));
  return { ...base, segments };
}

/** The prompts and part prompts the drafts' chain request sends (trimmed, as chainRequest sends them), each once. */
export function draftTexts(drafts: readonly SegmentDraft[]): string[] {
  return [...new Set(drafts.flatMap((d) => [d.text.trim(), d.part.trim()]).filter((t) => t !== ''))];
}

/** What a segment's row shows the generator reads for its prompt and its part prompt; null: nothing to show. */
export interface DraftReading { text: string | null; part: string | null }

/**
 * Each draft's readings with the style menu at `style`: nothing when it reads the style from the prompt (''),
 * otherwise what `read` has (the engine's reading of a sent prompt, Engine.reads); a prompt it has not read yet
 * (undefined) or could not (null) shows nothing.
 */
export function draftReadings(drafts: readonly SegmentDraft[], style: string, read: (text: string) => string | null | undefined): DraftReading[] {
  const of = (text: string) => (style === '' || text.trim() === '' ? null : read(text.trim()) ?? null);
  return drafts.map((d) => ({ text: of(d.text), part: of(d.part) }));
}

export function move<T>(list: readonly T[], from: number, to: number): T[] {
  if (to < 0 || to >= list.length) return [...list];
  const out = [...list];
  const [item] = out.splice(from, 1);
  out.splice(to, 0, item);
  return out;
}

export interface TimelineBlock {
  startFrame: number; endFrame: number; startStep: number; endStep: number; label: string; title: string;
  /** The token-map columns it holds: [] = every column. */
  columns: number[];
}
export interface TimelineRow { kind: 'base' | 'part'; label: string; blocks: TimelineBlock[] }

/**
 * Rows for the timeline under the player: one with each segment's base prompt, a second with the part
 * prompts (and which columns they hold) when any segment composes; seams are drawn over both.
 */
export function timelineRows(composition: Composition, columnNames: readonly string[]): TimelineRow[] {
  const range = (s: { startFrame: number; endFrame: number }) => `frames ${s.startFrame}-${s.endFrame - 1}`;
  const partColumns = new Set(composition.segments.flatMap((s) => s.part?.columns ?? []));
  const baseColumns = columnNames.filter((_, c) => !partColumns.has(c));
  const rows: TimelineRow[] = [{
    kind: 'base',
    label: partColumns.size ? `base prompt: ${baseColumns.join(', ')}` : 'prompt',
    blocks: composition.segments.map((s, i) => ({
      startFrame: s.startFrame, endFrame: s.endFrame, startStep: s.startStep, endStep: s.endStep, columns: [], label: s.text,
      title: `Segment ${i + 1}: "${s.text}", ${range(s)}, seed ${s.seed}`,
    })),
  }];
  if (partColumns.size) {
    rows.push({
      kind: 'part',
      label: `part prompt: ${columnNames.filter((_, c) => partColumns.has(c)).join(', ')}`,
      blocks: composition.segments.flatMap((s, i) => (s.part ? [{
        startFrame: s.startFrame, endFrame: s.endFrame, startStep: s.startStep, endStep: s.endStep, columns: [...s.part.columns], label: `${s.part.text} (${s.part.parts.join(', ')})`,
        title: `Segment ${i + 1} part: "${s.part.text}" on ${s.part.parts.join(', ')}, ${range(s)}, seed ${s.part.seed}`,
      }] : [])),
    });
  }
  return rows;
}
