// The app's pure parts of chaining, composing and continuing: drafts from a prompt, the request they make,
// the timeline rows of a composition, the continuation maps, and the chain's provenance in the motion file.
import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { makeMotion } from '../../web/app/motion';
import { parseMotionFile } from '../../web/app/motionFile';
import { chainProvenance, withEdits } from '../../web/app/provenance';
import { parseManifest } from '../../web/contracts/manifest';
import { motionDocument } from '../../web/export/motionJson';
import { chainRequest, draftReadings, draftsFromPrompt, draftsProblem, draftTexts, move, timelineRows, withPartText } from '../../web/app/chain';
import { extendedMap, stepsFor } from '../../web/app/editing';
import type { Composition } from '../../web/engine/api';

const NAMES = ['right leg', 'right arm', 'head', 'torso', 'left arm', 'left leg'];

describe('segment drafts', () => {
  it('split a chained prompt, each segment by its compose split', () => {
    expect(draftsFromPrompt('walk forward while waving the right hand, then bow', 'auto')).toEqual([
      { text: 'walk forward', part: 'waving the right hand', parts: ['right arm'], seconds: 'auto' },
      { text: 'bow', part: '', parts: [], seconds: 'auto' },
    ]);
  });
  it('a part prompt edit re-reads its body parts; clearing it clears them', () => {
    const d = draftsFromPrompt('walk', 2)[0];
    expect(withPartText(d, 'raising the left arm').parts).toEqual(['left arm']);
    expect(withPartText(d, ' ').parts).toEqual([]);
  });
  it('name what stops a generation', () => {
    expect(draftsProblem([])).toBe('Type a prompt, or add a segment.');
    expect(draftsProblem(draftsFromPrompt('1. a 2. b 3. c 4. d 5. e 6. f 7. g 8. h 9. i', 1))).toMatch(/^At most 8 segments can be chained; this has 9/);
    expect(draftsProblem([{ text: 'walk', part: '', parts: [], seconds: 1 }, { text: ' ', part: '', parts: [], seconds: 1 }])).toBe('Segment 2 has no prompt.');
    expect(draftsProblem([{ text: 'walk', part: 'wave', parts: [], seconds: 1 }])).toBe("Segment 1's part prompt has no body part ticked.");
    expect(draftsProblem(draftsFromPrompt('walk, then bow', 1))).toBeNull();
  });
  it('become a chain request: trimmed prompts, a part only where one is typed', () => {
    const req = chainRequest([{ text: ' walk ', part: ' wave ', parts: ['right arm'], seconds: 2 }, { text: 'bow', part: '', parts: [], seconds: 'auto' }],
      { generator: 'm', seed: 3, steps: 4 });
    expect(req).toEqual({
      generator: 'm', seed: 3, steps: 4,
      segments: [{ text: 'walk', seconds: 2, part: { text: 'wave', parts: ['right arm'] } }, { text: 'bow', seconds: 'auto' }],
    });
  });
  it('ask for the prompts the request sends, trimmed, each once', () => {
    const drafts = [{ text: ' walk ', part: ' wave ', parts: ['right arm'], seconds: 2 }, { text: 'walk', part: ' ', parts: [], seconds: 1 },
      { text: '', part: '', parts: [], seconds: 1 }];
    expect(draftTexts(drafts)).toEqual(['walk', 'wave']);
  });
  it('show what the generator reads with a picked style, and nothing from the prompt or before the engine answers', () => {
    const drafts = [{ text: ' walk ', part: 'wave', parts: ['right arm'], seconds: 2 }, { text: 'bow', part: '', parts: [], seconds: 1 }];
    const answers = new Map<string, string | null>([['walk', 'A person walks forward wearily.'], ['wave', null]]);
    const read = (text: string) => answers.get(text);
    expect(draftReadings(drafts, 'tired', read)).toEqual([{ text: 'A person walks forward wearily.', part: null }, { text: null, part: null }]);
    expect(draftReadings(drafts, '', read)).toEqual([{ text: null, part: null }, { text: null, part: null }]);
    answers.set('bow', 'A person bows wearily.').set('wave', 'A person waves wearily.');
    expect(draftReadings(drafts, 'tired', read)).toEqual([
      { text: 'A person walks forward wearily.', part: 'A person waves wearily.' }, { text: 'A person bows wearily.', part: null },
    ]);
  });
  it('reorder', () => {
    expect(move(['a', 'b', 'c'], 2, 0)).toEqual(['c', 'a', 'b']);
    expect(move(['a', 'b'], 0, -1)).toEqual(['a', 'b']);
  });
});

describe('timeline rows', () => {
  const seg = (text: string, start: number, end: number, part?: { text: string; parts: string[]; columns: number[] }) => ({
    text, seconds: 'auto' as const, startStep: start / 4, endStep: end / 4, startFrame: start, endFrame: end, seed: 1,
    ...(part && { part: { ...part, seed: 2 } }),
  });
  it('a chain is one row of segments', () => {
    const c: Composition = { segments: [seg('walk', 0, 40), seg('bow', 40, 60)], seams: [] };
    const rows = timelineRows(c, NAMES);
    expect(rows.map((r) => [r.kind, r.label, r.blocks.map((b) => [b.label, b.startFrame, b.endFrame])]))
      .toEqual([['base', 'prompt', [['walk', 0, 40], ['bow', 40, 60]]]]);
  });
  it('composition adds a part row naming the part columns; the base row names the others', () => {
    const c: Composition = { segments: [seg('walk', 0, 40, { text: 'waving the right hand', parts: ['right arm'], columns: [1] })], seams: [] };
    const rows = timelineRows(c, NAMES);
    expect(rows.map((r) => r.label)).toEqual(['base prompt: right leg, head, torso, left arm, left leg', 'part prompt: right arm']);
    expect(rows[1].blocks[0].label).toBe('waving the right hand (right arm)');
    expect(rows.map((r) => r.blocks.map((b) => [b.startStep, b.endStep, b.columns]))).toEqual([[[0, 10, []]], [[0, 10, [1]]]]);
  });
});

describe('continuation maps', () => {
  it('extend a masked map with editable steps after the kept ones', () => {
    const { tokens, editable } = extendedMap(Int32Array.from([5, 6, 7, 8]), 2, 1);
    expect(Array.from(tokens)).toEqual([5, 6, 7, 8, 0, 0]);
    expect(Array.from(editable)).toEqual([0, 0, 0, 0, 1, 1]);
  });
  it('seconds to steps, at least one', () => {
    expect(stepsFor(1, 20, 4)).toBe(5);
    expect(stepsFor(0.01, 20, 4)).toBe(1);
  });
});

describe('chain provenance in the motion file', () => {
  it('records every segment and seam, validates against motion.schema.json and reads back', () => {
    const manifest = parseManifest(readFileSync(new URL('../../public/models/fixtures/manifest.json', import.meta.url), 'utf8'), 'manifest.json');
    const spec = manifest.generators.find((g) => g.kind === 'masked')!;
    const composition: Composition = {
      segments: [
        { text: 'walk', seconds: 1, startStep: 0, endStep: 5, startFrame: 0, endFrame: 20, seed: 4, part: { text: 'waving', parts: ['right arm', 'left arm'], columns: [1, 4], seed: 5 } },
        { text: 'bow', seconds: 'auto', startStep: 5, endStep: 7, startFrame: 20, endFrame: 28, seed: 6 },
      ],
      seams: [{ boundary: 5, startStep: 3, endStep: 6, startFrame: 12, endFrame: 24, seed: 8 }],
    };
    const frames = new Float32Array(28 * 36).fill(0.5);
    const result = { frames, frameCount: 28, fps: 20, tokens: new Int32Array(7 * 6), columns: 6, generator: spec.id, seed: 4, composition,
      timings: { text_ms: 0, generate_ms: 0, decode_ms: 0, total_ms: 0 } };
    const request = { generator: spec.id, seed: 4, steps: 4, segments: [
      { text: 'walk', seconds: 1, part: { text: 'waving', parts: ['right arm', 'left arm'] } }, { text: 'bow', seconds: 'auto' as const }] };
    const provenance = chainProvenance(request, result, spec, manifest);
    expect(provenance.prompt).toBe('walk while waving, then bow');
    expect(provenance.duration).toBe('auto');
    expect(provenance.chain).toEqual({
      segments: [
        { prompt: 'walk', duration: 1, seed: 4, start_frame: 0, end_frame: 20, part: { prompt: 'waving', parts: ['right arm', 'left arm'], seed: 5 } },
        { prompt: 'bow', duration: 'auto', seed: 6, start_frame: 20, end_frame: 28 },
      ],
      seams: [{ start_frame: 12, end_frame: 24, seed: 8 }],
    });
    const text = JSON.stringify(motionDocument(makeMotion(frames, 20), { provenance }));
    expect(parseMotionFile(text, 20).provenance).toEqual(provenance);
    const broken = JSON.parse(text);
    broken.provenance.chain.segments[0].extra = 1;
    expect(() => parseMotionFile(JSON.stringify(broken), 20)).toThrow(/unknown field "extra"/);
  });
});

describe('edit provenance in the motion file', () => {
  it('records the edits in order, validates against motion.schema.json and reads back; no edits leave it as it was', () => {
    const base = { source: 'imported' as const, created: '2026-12-16T17:00:00.000Z', imported_from: 'sway.json (clip JSON)' };
    expect(withEdits(base, [])).toBe(base);
    const provenance = withEdits(base, [
      { kind: 'encode', tokenizer: 'joint2d', token_count: 10 },
      { kind: 'resample', prompt: 'raise the left arm', seed: 3, start_step: 2, end_step: 6, parts: ['left arm'], token_count: 10 },
      { kind: 'continue', prompt: 'raise the left arm', seed: 3, start_step: 10, end_step: 15, token_count: 15 },
    ]);
    const text = JSON.stringify(motionDocument(makeMotion(new Float32Array(4 * 36), 20), { provenance }));
    expect(parseMotionFile(text, 20).provenance).toEqual(provenance);
    const broken = JSON.parse(text);
    broken.provenance.edits[0].kind = 'paint';
    expect(() => parseMotionFile(JSON.stringify(broken), 20)).toThrow(/Not a valid MotionScribe motion file/);
  });
});
