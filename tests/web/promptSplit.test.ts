// Every hand-written case of tests/fixtures/golden/prompt_split.json (also run by tests/python), plus the
// contract's limits the cases do not reach.
import { describe, expect, it } from 'vitest';
import golden from '../fixtures/golden/prompt_split.json';
import editing from '../../contracts/editing.json';
import { BODY_PARTS, columnPartNames } from '../../web/contracts/editing';
import { chainSplit, composeSplit, partsNamed, wordKey } from '../../web/engine/promptSplit';

describe('chain split (prompt_split.json)', () => {
  it.each(golden.chain.map((c) => [c.text, c.segments] as const))('%j', (text, segments) => {
    expect(chainSplit(text)).toEqual(segments);
  });
});

describe('compose split (prompt_split.json)', () => {
  it.each(golden.compose.map((c) => [c.text, c] as const))('%j', (text, c) => {
    expect(composeSplit(text)).toEqual({ base: c.base, part: c.part, parts: c.parts });
  });
});

describe('split details', () => {
  it('blank text has no segments', () => {
    expect(chainSplit('   ')).toEqual([]);
    expect(chainSplit(', ; .')).toEqual([]);
  });
  it('keys drop only trailing end punctuation', () => {
    expect(wordKey('Then,')).toBe('then');
    expect(wordKey('e.g.x!?')).toBe('e.g.x');
  });
  it('leading and trailing filler words go repeatedly, case-insensitively', () => {
    expect(chainSplit('First and walk and and, then Lastly bow')).toEqual(['walk', 'bow']);
    expect(chainSplit('walk and . then bow')).toEqual(['walk', 'bow']);
  });
  it('parts come out in body_parts order whatever order the text names them', () => {
    expect(partsNamed('raise the left arm and the right hand and nod the head')).toEqual(['right arm', 'head', 'left arm']);
  });
});

describe('body parts from the contract', () => {
  it('are editing.json body_parts', () => {
    expect(BODY_PARTS.map((p) => p.name)).toEqual(editing.body_parts.map((p) => p.name));
  });
  it('name columns by the first part sharing a joint, else by number', () => {
    expect(columnPartNames([[9, 10], [2, 3, 4], [0, 14, 15, 16, 17], [1, 8, 11], [5, 6, 7], [12, 13]], 6))
      .toEqual(['right leg', 'right arm', 'head', 'torso', 'left arm', 'left leg']);
    expect(columnPartNames([[99]], 2)).toEqual(['column 1', 'column 2']);
  });
});
