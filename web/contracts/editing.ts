// Body parts, split rules and seam sizes for editing, chaining and composing, read straight from the shared
// contract (contracts/editing.json; rules in contracts/README.md, "Editing, chaining and composing").
import editing from '../../contracts/editing.json';

/** `parent`: the root part's joint the part hangs from (null: the root part itself), for joint compositing. */
export interface BodyPart { name: string; joints: readonly number[]; parent: number | null }

export const BODY_PARTS: readonly BodyPart[] = editing.body_parts;
export const COMPOSITING: { root_part: string; default: boolean } = editing.compositing;
export const CHAIN = editing.chain;
export const COMPOSE = editing.compose;

/** A body-part name for each column, from the tokenizer's joint groups; a group no part matches is "column c+1". */
export function columnPartNames(jointGroups: readonly (readonly number[])[] | undefined, columns: number): string[] {
  return Array.from({ length: columns }, (_, c) => {
    const group = jointGroups?.[c];
    const part = group && BODY_PARTS.find((p) => group.some((j) => p.joints.includes(j)));
    return part ? part.name : `column ${c + 1}`;
  });
}
