"""Editing, chaining and composing (contracts/README.md, "Editing, chaining and composing"), read from the
shared contract `contracts/editing.json`; web/engine/compose.ts is the app's twin.

    from motionscribe import editing
    editing.chain_split("walk forward, then wave with the right hand, then bow")
    # ['walk forward', 'wave with the right hand', 'bow']
    editing.compose_split("a person walks forward while waving the right hand")
    # ComposeSplit(base='a person walks forward', part='waving the right hand', parts=('right arm',))

The split rules are pure text; `plan_chain` turns segments' token counts into seam windows and seeds, and
`composite_parts` joint-composites decoded frames. Running them through a motionscribe.api.Bundle (the Python
API's `Bundle.chain` and `Bundle.edit`) is motionscribe.editing_bundle's.
"""
from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from .paths import CONTRACTS_DIR
from .requests import RequestError

# MOTIONSCRIBE_EDITING lets a packaged install point at a copy of the contract.
DEFAULT_EDITING_PATH = Path(os.environ.get("MOTIONSCRIBE_EDITING", CONTRACTS_DIR / "editing.json"))
STEP_MARKER = re.compile(r"^\(?[0-9]{1,2}[.)]$")
_U32 = 2**32


@dataclass(frozen=True)
class PartRule:
    phrases: tuple[tuple[str, ...], ...]   # each phrase as its lowercased words
    parts: tuple[str, ...]


@dataclass(frozen=True)
class EditingContract:
    body_parts: tuple[tuple[str, frozenset[int]], ...]    # (name, joints), in contract order
    parents: dict[str, int | None]                         # each part's parent joint (None: the root part)
    root_part: str
    compositing_default: bool
    chain_separators: tuple[tuple[str, ...], ...]
    end_punctuation: str
    leading_words: frozenset[str]
    trailing_words: frozenset[str]
    max_segments: int
    seam_tokens: int
    context_tokens: int
    compose_separators: tuple[tuple[str, ...], ...]
    part_rules: tuple[PartRule, ...]
    default_parts: tuple[str, ...]

    @property
    def part_names(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.body_parts)


def _phrase(text: str) -> tuple[str, ...]:
    return tuple(text.lower().split())


def _validate(raw: dict) -> EditingContract:
    body_parts = tuple((p["name"], frozenset(int(j) for j in p["joints"])) for p in raw["body_parts"])
    names = [name for name, _ in body_parts]
    chain, compose = raw["chain"], raw["compose"]
    rules = tuple(PartRule(tuple(_phrase(p) for p in r["phrases"]), tuple(r["parts"])) for r in compose["parts"])
    for part in [p for r in rules for p in r.parts] + list(compose["default_parts"]):
        if part not in names:
            raise ValueError(f"editing contract: part {part!r} is not a body part ({', '.join(names)})")
    if len(set(names)) != len(names) or any(not joints for _, joints in body_parts):
        raise ValueError("editing contract: body parts need distinct names and at least one joint each")
    parents = {p["name"]: p["parent"] for p in raw["body_parts"]}
    root = raw["compositing"]["root_part"]
    root_joints = dict(body_parts).get(root, frozenset())
    if [n for n, parent in parents.items() if parent is None] != [root] or any(
            parent not in root_joints for n, parent in parents.items() if n != root):
        raise ValueError(f"editing contract: only the root part {root!r} has no parent, every other part's "
                         f"parent is a joint of it")
    if not all(len(c) == 1 for c in chain["end_punctuation"]):
        raise ValueError("editing contract: end_punctuation entries are single characters")
    return EditingContract(
        body_parts=body_parts,
        parents=parents,
        root_part=root,
        compositing_default=bool(raw["compositing"]["default"]),
        chain_separators=tuple(_phrase(s) for s in chain["separators"]),
        end_punctuation="".join(chain["end_punctuation"]),
        leading_words=frozenset(w.lower() for w in chain["leading_words"]),
        trailing_words=frozenset(w.lower() for w in chain["trailing_words"]),
        max_segments=int(chain["max_segments"]),
        seam_tokens=int(chain["seam_tokens"]),
        context_tokens=int(chain["context_tokens"]),
        compose_separators=tuple(_phrase(s) for s in compose["separators"]),
        part_rules=rules,
        default_parts=tuple(compose["default_parts"]),
    )


def load_editing(path: str | Path | None = None) -> EditingContract:
    with open(path or DEFAULT_EDITING_PATH, encoding="utf-8") as f:
        return _validate(json.load(f))


EDITING = load_editing()


# --- words and phrases -----------------------------------------------------------------------------------

def _key(word: str, contract: EditingContract) -> str:
    return word.lower().rstrip(contract.end_punctuation)


def _match(keys: Sequence[str], at: int, phrases: Sequence[tuple[str, ...]]) -> int:
    """Length of the first phrase (in listed order) matching the words from `at` by key; 0 when none does."""
    for phrase in phrases:
        if tuple(keys[at: at + len(phrase)]) == phrase:
            return len(phrase)
    return 0


def _tidy(words: list[str], contract: EditingContract) -> str:
    """A segment's words without leading/trailing filler words and trailing end punctuation, one space apart."""
    words = list(words)
    while True:
        if words and _key(words[0], contract) in contract.leading_words:
            words.pop(0)
        elif words and words[-1].rstrip(contract.end_punctuation) == "":
            words.pop()
        elif words and _key(words[-1], contract) in contract.trailing_words:
            words.pop()
        else:
            break
    if words:
        words[-1] = words[-1].rstrip(contract.end_punctuation)
    return " ".join(words)


# --- chain split -----------------------------------------------------------------------------------------

def chain_split(text: str, contract: EditingContract = EDITING) -> list[str]:
    """A prompt as the segments of a chain, in order; more than max_segments raises RequestError."""
    words = text.split()
    keys = [_key(w, contract) for w in words]
    markers_split = sum(1 for w in words if STEP_MARKER.match(w)) >= 2
    segments: list[list[str]] = [[]]
    i = 0
    while i < len(words):
        if STEP_MARKER.match(words[i]):
            if markers_split:
                segments.append([])
            else:
                segments[-1].append(words[i])   # an ordinary word, and its "." never ends the segment
            i += 1
            continue
        length = _match(keys, i, contract.chain_separators)
        if length:
            segments.append([])
            i += length
            continue
        segments[-1].append(words[i])
        if words[i][-1] in contract.end_punctuation:
            segments.append([])
        i += 1
    out = [s for s in (_tidy(seg, contract) for seg in segments) if s]
    check_segment_count(len(out), contract)
    return out


def check_segment_count(count: int, contract: EditingContract = EDITING) -> None:
    if count > contract.max_segments:
        raise RequestError(f"The prompt makes {count} segments; at most {contract.max_segments} can be chained. "
                           f"Join some steps or shorten the prompt.")


# --- compose split ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ComposeSplit:
    base: str
    part: str | None
    parts: tuple[str, ...]      # body part names, in body_parts order; () without a part


def part_names_for(part_text: str, contract: EditingContract = EDITING) -> tuple[str, ...]:
    """The body parts a part prompt names ("waving the right hand": right arm), by the contract's claiming
    rule; default_parts when it names none."""
    keys = [_key(w, contract) for w in part_text.split()]
    claimed = [False] * len(keys)
    found: set[str] = set()
    for rule in contract.part_rules:
        for phrase in rule.phrases:
            for at in range(len(keys) - len(phrase) + 1):
                span = range(at, at + len(phrase))
                if tuple(keys[at: at + len(phrase)]) == phrase and not any(claimed[j] for j in span):
                    for j in span:
                        claimed[j] = True
                    found.update(rule.parts)
    chosen = found or set(contract.default_parts)
    return tuple(name for name in contract.part_names if name in chosen)


def compose_split(text: str, contract: EditingContract = EDITING) -> ComposeSplit:
    """One segment as a base prompt and a body-part prompt ("walk while waving the right hand")."""
    words = text.split()
    keys = [_key(w, contract) for w in words]
    for at in range(len(words)):
        length = _match(keys, at, contract.compose_separators)
        if length:
            base, part = " ".join(words[:at]), " ".join(words[at + length:])
            if base and part:
                return ComposeSplit(base, part, part_names_for(part, contract))
            break
    return ComposeSplit(" ".join(words), None, ())


# --- body parts and token-map columns --------------------------------------------------------------------

def column_names(joint_groups: Sequence[Sequence[int]] | None, columns: int,
                 contract: EditingContract = EDITING) -> list[str]:
    """Each token-map column's body part name: the first body part sharing a joint with its group."""
    names = []
    for c in range(columns):
        group = set(joint_groups[c]) if joint_groups else set()
        names.append(next((name for name, joints in contract.body_parts if joints & group), f"column {c + 1}"))
    return names


def part_columns(parts: Sequence[str], joint_groups: Sequence[Sequence[int]] | None, columns: int,
                 contract: EditingContract = EDITING) -> list[int]:
    """The columns of the named body parts; a part the generator's columns do not have raises RequestError."""
    names = column_names(joint_groups, columns, contract)
    for part in parts:
        if part not in names:
            raise RequestError(f"Unknown body part {part!r}: this generator's columns are {', '.join(names)}")
    return [c for c, name in enumerate(names) if name in parts]


# --- joint compositing ------------------------------------------------------------------------------------

def composite_parts(previous: np.ndarray, previous_decode: np.ndarray, decode: np.ndarray,
                    edited: Sequence[str], contract: EditingContract = EDITING) -> np.ndarray:
    """contracts/README.md "Joint compositing": frames [T, 18, 2] where the new decode differs from the
    previous tokens' decode take the kept parts from `previous` and the edited parts from `decode`, each
    non-root part translated so its parent joint sits where the body (the root part, kept or edited) has it;
    every other frame is `previous` as it was, and frames past its end (a continuation) are the new decode's.
    `edited` names body parts; one that is not a body part (a column without one) counts as every part."""
    T = previous.shape[0]
    if previous.shape != previous_decode.shape or decode.shape[1:] != previous.shape[1:] or decode.shape[0] < T:
        raise ValueError(f"compositing needs the previous frames and decode of one shape and a new decode at least "
                         f"as long, got {previous.shape}, {previous_decode.shape} and {decode.shape}")
    names = set(contract.part_names)
    chosen = set(edited)
    if not chosen <= names:
        chosen = names
    out = np.concatenate([previous, decode[T:]], 0)      # a continuation's new frames: the new decode as is
    new = decode[:T]
    differs = (new.reshape(T, -1).view(np.uint32) != previous_decode.reshape(T, -1).view(np.uint32)).any(1)
    region = np.flatnonzero(differs)
    if not len(region) or not chosen:
        return out
    parts = dict(contract.body_parts)
    root_edited = contract.root_part in chosen
    body = (new if root_edited else previous)[region]
    root_joints = sorted(parts[contract.root_part])
    out[np.ix_(region, root_joints)] = body[:, root_joints]
    for name, joints in contract.body_parts:
        if name == contract.root_part:
            continue
        from_decode = name in chosen
        source = (new if from_decode else previous)[region]
        joints = sorted(joints)
        if from_decode == root_edited:
            out[np.ix_(region, joints)] = source[:, joints]       # same source as the body: copied exactly
            continue
        parent = contract.parents[name]
        offset = body[:, parent] - source[:, parent]
        out[np.ix_(region, joints)] = source[:, joints] + offset[:, None, :]
    return out


# --- plans: seams and seeds ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Seam:
    boundary: int               # the first token of the later segment, in the chained map
    window: tuple[int, int]     # [start, end) time steps inpainted together
    editable: tuple[int, int]   # [start, end) time steps regenerated (every column)
    seed: int


@dataclass(frozen=True)
class ChainPlan:
    starts: tuple[int, ...]     # each segment's first token in the chained map
    total: int                  # token count of the chained map
    base_seeds: tuple[int, ...]
    part_seeds: tuple[int, ...]
    seams: tuple[Seam, ...]


def segment_seeds(seed: int, n: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Each segment's base seed (s + 2i) and part seed (s + 2i + 1), mod 2^32."""
    return tuple((seed + 2 * i) % _U32 for i in range(n)), tuple((seed + 2 * i + 1) % _U32 for i in range(n))


def plan_chain(lengths: Sequence[int], seed: int, contract: EditingContract = EDITING) -> ChainPlan:
    """Where each segment lands, the seam windows and every seed, for segments of `lengths` tokens."""
    n = len(lengths)
    starts = tuple(int(v) for v in np.cumsum([0, *lengths[:-1]])) if n else ()
    total = int(sum(lengths))
    seams = []
    for j in range(n - 1):
        b = starts[j + 1]
        h_l = min(contract.seam_tokens, lengths[j] // 2)
        h_r = min(contract.seam_tokens, lengths[j + 1] // 2)
        window = (max(0, b - h_l - contract.context_tokens), min(total, b + h_r + contract.context_tokens))
        seams.append(Seam(b, window, (b - h_l, b + h_r), (seed + 2 * n + j) % _U32))
    return ChainPlan(starts, total, *segment_seeds(seed, n), tuple(seams))
