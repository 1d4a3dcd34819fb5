"""Editing, chaining and composing (contracts/README.md, "Editing, chaining and composing"), read from the
shared contract `contracts/editing.json`; web/engine/compose.ts is the app's twin.

    from motionscribe import editing
    editing.chain_split("walk forward, then wave with the right hand, then bow")
    # ['walk forward', 'wave with the right hand', 'bow']
    editing.compose_split("a person walks forward while waving the right hand")
    # ComposeSplit(base='a person walks forward', part='waving the right hand', parts=('right arm',))

The split rules are pure text; `plan_chain` turns segments' token counts into seam windows and seeds, and
`generate_chain` runs a plan through a motionscribe.api.Bundle (the Python API's `Bundle.chain`).
"""
from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Sequence

import numpy as np

from . import sampling, step_functions
from .generated import GeneratedMotion
from .paths import CONTRACTS_DIR
from .provenance import chain_provenance
from .requests import RequestError, check_prompt, check_sampling, check_seed
from .sampling import SamplerSettings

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


@dataclass
class EditedMotion(GeneratedMotion):
    """A masked generator's motion with some tokens regenerated (edit_parts). `decoded` is the new tokens'
    whole decode when `frames` is a joint composite, else None."""
    decoded: np.ndarray | None = None


def edit_parts(bundle, motion: GeneratedMotion, prompt: str, *, steps: tuple[int, int] | None = None,
               parts: Sequence[str] = (), seed: int = 0, joint_compositing: bool | None = None,
               contract: EditingContract = EDITING, **sampling_overrides) -> EditedMotion:
    """The app's "Resample selection" through `bundle` (motionscribe.api.Bundle): token steps [start, end)
    (None: every step) of the named body parts (none: every column) of a masked generator's motion are
    regenerated by inpainting under `prompt` with `seed`, every other token kept bit for bit; the frames are
    joint-composited against `motion.frames` (contracts/README.md, "Joint compositing"; the contract's default
    when joint_compositing is None, False for the whole decode). The sampling settings are the generator's
    defaults under the overrides. Bad requests raise RequestError before a model runs."""
    gen = bundle.generator(motion.generator)
    if gen["kind"] != "masked":
        raise RequestError(f"Span and part editing need a masked generator; {gen['id']} is {gen['kind']} "
                           f"(regenerate an autoregressive motion from a step with a prefix instead)")
    settings = SamplerSettings.from_defaults(gen["defaults"], **sampling_overrides)
    check_sampling(settings)
    seed = check_seed(seed)
    check_prompt(prompt)
    tok = bundle.tokenizer(gen["tokenizer"])
    tokens = np.asarray(motion.tokens, np.int64)
    n = len(tokens)
    if n > gen["max_tokens"]:
        raise RequestError(f"This motion has {n} steps; the Python API edits at most {gen['max_tokens']} "
                           f"(the app edits a longer chain in a {gen['max_tokens']}-step window)")
    start, end = (0, n) if steps is None else (int(steps[0]), int(steps[1]))
    if not 0 <= start < end <= n:
        raise RequestError(f"Steps must be a span [start, end) within 0..{n} with start < end, got {steps}")
    columns = part_columns(parts, tok.get("joint_groups"), tok["columns"], contract) if parts else \
        list(range(tok["columns"]))
    names = column_names(tok.get("joint_groups"), tok["columns"], contract)
    editable = np.zeros(tokens.shape, bool)
    editable[start:end, columns] = True
    new = bundle.tokens(gen, bundle.encode_text(prompt), settings, seed, n, kept=tokens, editable=editable)
    decoded = bundle.decode(gen["tokenizer"], new)
    frames, whole = decoded, None
    if contract.compositing_default if joint_compositing is None else joint_compositing:
        previous_decode = getattr(motion, "decoded", None)
        frames = composite_parts(motion.frames, motion.frames if previous_decode is None else previous_decode,
                                 decoded, [names[c] for c in columns], contract)
        whole = decoded
    made = None
    if motion.provenance is not None:
        made = {**motion.provenance, "edits": [*motion.provenance.get("edits", []), {
            "kind": "resample", "start_step": start, "end_step": end, "parts": [names[c] for c in columns],
            "prompt": prompt, "seed": seed, "token_count": n}]}
    return EditedMotion(frames, new, motion.fps, gen["id"], seed, settings, None, None, made, decoded=whole)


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


# --- generation through a bundle (motionscribe.api.Bundle) -----------------------------------------------

@dataclass(frozen=True)
class Segment:
    """One segment of a chain: a base prompt, optionally a part prompt for some body parts, a duration."""
    base: str
    part: str | None = None
    parts: tuple[str, ...] = ()        # with a part and no parts: the parts the part prompt names
    seconds: float | str = "auto"

    @classmethod
    def from_text(cls, text: str, seconds: float | str = "auto", contract: EditingContract = EDITING) -> "Segment":
        split = compose_split(text, contract)
        return cls(split.base, split.part, split.parts, seconds)

    @property
    def text(self) -> str:
        return self.base if self.part is None else f"{self.base} while {self.part}"


@dataclass(frozen=True)
class SegmentResult:
    segment: Segment                 # as generated: a part's parts resolved, in body_parts order
    span: tuple[int, int]            # [start, end) tokens in the chained map
    columns: tuple[int, ...]         # the part's columns (empty without a part)
    base_tokens: np.ndarray          # [N_i, C] from the base prompt
    tokens: np.ndarray               # [N_i, C] after the part's inpainting, before the seams
    seed: int                        # the base's
    part_seed: int                   # the part's (drawn from only with a part)
    clamped_from: float | None = None


def segments_of(prompt: str | Sequence[str | Segment], seconds: float | str = "auto",
                contract: EditingContract = EDITING) -> list[Segment]:
    """A chain's segments: a prompt split by the chain rule, or a list of segment texts / Segments."""
    if isinstance(prompt, str):
        items: list = chain_split(prompt, contract)
    else:
        items = list(prompt)
        check_segment_count(len(items), contract)
    segments = [item if isinstance(item, Segment) else Segment.from_text(item, seconds, contract) for item in items]
    if not segments:
        raise RequestError("Type a description of the motion first.")
    return segments


@dataclass
class ChainedMotion(GeneratedMotion):
    """A chained (and/or composed) motion: the whole map decoded once, with what each segment made.
    clamped_from is the first segment duration that was clamped (each segment's own is in `segments`)."""
    segments: tuple[SegmentResult, ...] = ()
    seams: tuple[Seam, ...] = ()
    # the whole map's decode when `frames` is a joint composite (a composition with joint_compositing), else None
    decoded: np.ndarray | None = None


def base_map(chained: np.ndarray, results: Sequence[SegmentResult], seams: Sequence[Seam]) -> np.ndarray:
    """The chained map with every composed segment's part columns set back to its base tokens, except on the
    steps a seam regenerated: the map the composition's kept joints are decoded from."""
    out = chained.copy()
    in_seam = np.zeros(len(chained), bool)
    for seam in seams:
        in_seam[seam.editable[0]: seam.editable[1]] = True
    for r in results:
        if not r.columns:
            continue
        steps = np.arange(r.span[0], r.span[1])
        steps = steps[~in_seam[steps]]
        cols = list(r.columns)
        out[np.ix_(steps, cols)] = r.base_tokens[np.ix_(steps - r.span[0], cols)]
    return out


def generate_chain(bundle, segments: Sequence[Segment], gen: dict, settings, seed: int,
                   contract: EditingContract = EDITING, joint_compositing: bool | None = None):
    """The contract's chain through `bundle` (motionscribe.api.Bundle): every segment (its base, then its part
    inpainted), then the seams in order, then one decode of the whole map; with a composed segment and
    joint_compositing (the contract's default when None), the frames are the joint composite of that decode
    over the base map's (composite_parts). Returns a ChainedMotion. The request (prompts, durations, parts,
    generator kind) is checked before a generator runs."""
    if gen["kind"] != "masked" and (len(segments) > 1 or any(s.part is not None for s in segments)):
        raise RequestError(f"Chaining and composing need a masked generator; {gen['id']} is {gen['kind']} "
                           f"(continue an autoregressive motion with a prefix instead)")
    tok = bundle.tokenizer(gen["tokenizer"])
    columns = tok["columns"]
    plans = []
    for segment in segments:
        check_prompt(segment.base)
        part_cols: tuple[int, ...] = ()
        if segment.part is not None:
            check_prompt(segment.part)
            parts = segment.parts or part_names_for(segment.part, contract)
            part_cols = tuple(part_columns(parts, tok.get("joint_groups"), columns, contract))
            segment = replace(segment, parts=tuple(p for p in contract.part_names if p in parts))
        token_count, clamped_from = bundle.request_token_count(gen, segment.seconds, None)
        plans.append((segment, part_cols, token_count, clamped_from))
    texts = {}
    for segment, *_ in plans:
        for prompt in (segment.base, segment.part):
            if prompt is not None and prompt not in texts:
                texts[prompt] = bundle.encode_text(prompt)

    made = []
    base_seeds, part_seeds = segment_seeds(seed, len(plans))
    for i, (segment, part_cols, token_count, clamped_from) in enumerate(plans):
        base = bundle.tokens(gen, texts[segment.base], settings, base_seeds[i], token_count)
        tokens = base
        if segment.part is not None:
            editable = np.zeros(base.shape, bool)
            editable[:, list(part_cols)] = True
            tokens = bundle.tokens(gen, texts[segment.part], settings, part_seeds[i], len(base),
                                   kept=base, editable=editable)
        made.append((segment, part_cols, base, tokens, clamped_from))

    plan = plan_chain([len(m[3]) for m in made], seed, contract)
    chained = np.concatenate([m[3] for m in made], 0)
    unguided = SamplerSettings(temperature=settings.temperature, top_k=settings.top_k, top_p=settings.top_p,
                               guidance_scale=1.0, steps=settings.steps)
    for j, seam in enumerate(plan.seams):
        if seam.editable[0] == seam.editable[1]:
            continue        # two one-token segments: nothing to regenerate (and no PRNG draw either way)
        later = texts[made[j + 1][0].base]
        model_fn = step_functions.OrtMaskedModel(bundle.session(gen["onnx"]), later.token_states,
                                                 np.zeros_like(later.mask), guided=False)
        start, end = seam.window
        editable = np.zeros((end - start, columns), bool)
        editable[seam.editable[0] - start: seam.editable[1] - start] = True
        chained[start:end] = sampling.generate_masked(
            model_fn, n_tokens=end - start, columns=columns, codebook_size=tok["codebook_size"],
            special_tokens=gen["special_tokens"], seed=seam.seed, settings=unguided, kept=chained[start:end],
            editable=editable, max_tokens=gen["max_tokens"])
    results = tuple(SegmentResult(segment, (plan.starts[i], plan.starts[i] + len(tokens)), part_cols, base, tokens,
                                  base_seeds[i], part_seeds[i], clamped_from)
                    for i, (segment, part_cols, base, tokens, clamped_from) in enumerate(made))
    clamped = [r.clamped_from for r in results if r.clamped_from is not None]
    decoded = bundle.decode(gen["tokenizer"], chained)
    frames, whole = decoded, None
    ran = tuple(s for s in plan.seams if s.editable[0] < s.editable[1])
    edited = {p for r in results if r.columns for p in r.segment.parts}
    if edited and (contract.compositing_default if joint_compositing is None else joint_compositing):
        kept = bundle.decode(gen["tokenizer"], base_map(chained, results, ran))
        frames, whole = composite_parts(kept, kept, decoded, sorted(edited), contract), decoded
    motion = ChainedMotion(
        frames=frames, tokens=chained, fps=float(bundle.manifest["motion"]["fps"]),
        generator=gen["id"], seed=seed, settings=settings, clamped_from=clamped[0] if clamped else None,
        segments=results, seams=plan.seams, decoded=whole)
    motion.provenance = chain_provenance(bundle.manifest, gen, motion, tok["downsample"])
    return motion
