"""The seeded sampler of contracts/README.md ("Sampling"), shared bit for bit with web/engine/sampling.ts.

Everything that decides a token is plain float64 scalar arithmetic in a fixed order (sums run in ascending
id order, left to right), so the TypeScript twin reproduces it with ordinary `number`s. Keep it that way:
no numpy reductions (pairwise summation) in the decision path.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from .requests import check_prefix, check_sampling, check_token_count

_U32 = 0xFFFFFFFF
NEG_INF = float("-inf")
POS_INF = float("inf")


# --- PRNG -----------------------------------------------------------------------------------------------

def _imul(a: int, b: int) -> int:
    return (a * b) & _U32


class Mulberry32:
    """mulberry32 over a uint32 state; `next()` returns a float in [0, 1) with 32 random bits."""

    def __init__(self, seed: int):
        self.state = int(seed) & _U32

    def next_uint32(self) -> int:
        self.state = (self.state + 0x6D2B79F5) & _U32
        s = self.state
        t = _imul(s ^ (s >> 15), s | 1)
        t ^= (t + _imul(t ^ (t >> 7), t | 61)) & _U32
        return (t ^ (t >> 14)) & _U32

    def next(self) -> float:
        return self.next_uint32() / 4294967296.0


# --- one categorical draw --------------------------------------------------------------------------------

@dataclass(frozen=True)
class SamplerSettings:
    temperature: float = 1.0
    top_k: int = 0
    top_p: float = 1.0
    guidance_scale: float = 1.0
    steps: int = 10  # masked decoding only
    min_length_quantile: float = 0.0  # autoregressive auto duration only (min_auto_tokens)

    @classmethod
    def from_defaults(cls, defaults: dict, **overrides) -> "SamplerSettings":
        return cls(**{**defaults, **overrides})


def guide(cond: Sequence[float], uncond: Sequence[float] | None, scale: float) -> list[float]:
    """Classifier-free guidance `u + g * (c - u)` in float64; the cond row itself when g == 1 or no uncond row."""
    if uncond is None or scale == 1:
        return [float(c) for c in cond]
    return [float(u) + scale * (float(c) - float(u)) for c, u in zip(cond, uncond)]


def argmax(logits: Sequence[float]) -> int:
    best = 0
    for i in range(1, len(logits)):
        if logits[i] > logits[best]:
            best = i
    return best


def softmax(logits: Sequence[float]) -> list[float]:
    """exp(l - max) / sum, float64, sum in ascending id order; -inf gives exactly 0."""
    top = max(logits)
    exps = [math.exp(v - top) if v != NEG_INF else 0.0 for v in logits]
    total = 0.0
    for e in exps:
        total += e
    return [e / total for e in exps]


def _top_k(logits: list[float], k: int) -> list[float]:
    if k <= 0 or k >= len(logits):
        return logits
    order = sorted(range(len(logits)), key=lambda i: (-logits[i], i))
    keep = set(order[:k])
    return [v if i in keep else NEG_INF for i, v in enumerate(logits)]


def _top_p(logits: list[float], p: float) -> list[float]:
    if p >= 1:
        return logits
    probs = softmax(logits)
    kept = [i for i, v in enumerate(logits) if v != NEG_INF]
    kept.sort(key=lambda i: (-probs[i], i))
    keep = set()
    running = 0.0
    for i in kept:
        keep.add(i)
        running += probs[i]
        if running >= p:
            break
    return [v if i in keep else NEG_INF for i, v in enumerate(logits)]


def sample(logits: Sequence[float], temperature: float, top_k: int, top_p: float, rng: Mulberry32) -> int:
    """Steps 2-4 of the contract's categorical draw on already-guided float64 logits."""
    if temperature == 0:
        return argmax(logits)
    scaled = [v / temperature for v in logits]
    scaled = _top_k(scaled, top_k)
    scaled = _top_p(scaled, top_p)
    probs = softmax(scaled)
    total = 0.0
    for q in probs:
        total += q
    threshold = rng.next() * total
    running = 0.0
    last_positive = 0
    for i, q in enumerate(probs):
        running += q
        if q > 0:
            last_positive = i
        if running > threshold:
            return i
    return last_positive


def draw(cond: Sequence[float], uncond: Sequence[float] | None, settings: SamplerSettings, rng: Mulberry32,
         banned: Sequence[int] = ()) -> int:
    """One full categorical draw (guidance, banned ids set to -inf, then sampling)."""
    logits = guide(cond, uncond, settings.guidance_scale)
    for i in banned:
        logits[i] = NEG_INF
    return sample(logits, settings.temperature, settings.top_k, settings.top_p, rng)


# --- autoregressive generation ---------------------------------------------------------------------------

# step_fn(token, step) -> float32 array [R, V]: R = 1 (cond) or 2 (cond, uncond) rows.
ARStepFn = Callable[[int, int], np.ndarray]


def generate_autoregressive(step_fn: ARStepFn, *, special_tokens: dict, max_tokens: int, seed: int,
                            settings: SamplerSettings, n_tokens: int | None = None, min_tokens: int = 1,
                            rng: Mulberry32 | None = None, prefix: Sequence[int] = ()) -> list[int]:
    """Codes of one generation. Fixed duration (n_tokens) emits n_tokens codes; auto duration (n_tokens None)
    stops at `end`, which is banned before `min_tokens` codes (at least 1: see min_auto_tokens).

    `prefix` (contracts/README.md, "Autoregressive prefix"): its k codes are written at steps 0..k-1 without
    a PRNG draw (the step graph still runs, to fill the cache), and the sampler writes the rest: at least one
    more code (auto duration bans `end` before max(min_tokens, k + 1)); a fixed n_tokens must exceed k."""
    end, begin, pad = special_tokens["end"], special_tokens["begin"], special_tokens["pad"]
    if n_tokens is not None:
        check_token_count(n_tokens, max_tokens)
    check_sampling(settings)
    prefix = check_prefix(prefix, end, max_tokens, n_tokens)
    floor = n_tokens if n_tokens is not None else max(1, min(int(min_tokens), max_tokens), len(prefix) + 1)
    rng = rng or Mulberry32(seed)
    codes: list[int] = []
    token = begin
    for step in range(max_tokens if n_tokens is None else n_tokens):
        rows = np.asarray(step_fn(token, step))
        if step < len(prefix):
            token = prefix[step]
            codes.append(token)
            continue
        uncond = rows[1].tolist() if rows.shape[0] > 1 else None
        banned = [begin, pad] + ([end] if step < floor else [])
        token = draw(rows[0].tolist(), uncond, settings, rng, banned)
        if token == end:
            break
        codes.append(token)
    return codes


# --- auto duration ---------------------------------------------------------------------------------------

def auto_length(length_logits: Sequence[float], max_tokens: int) -> int:
    """The masked generator's auto duration: the length estimator's most likely token count."""
    return min(argmax([float(v) for v in length_logits]) + 1, max_tokens)


def min_auto_tokens(length_logits: Sequence[float] | None, quantile: float, max_tokens: int) -> int:
    """The autoregressive generator's auto-duration floor: the smallest n whose estimated probability of a
    length <= n reaches `quantile` (running sum in ascending order); 1 without a length estimator."""
    if length_logits is None or quantile <= 0:
        return 1
    running = 0.0
    for i, p in enumerate(softmax([float(v) for v in length_logits])):
        running += p
        if running >= quantile:
            return min(i + 1, max_tokens)
    return min(len(length_logits), max_tokens)


# --- masked iterative decoding ---------------------------------------------------------------------------

def masked_schedule(editable: int, steps: int) -> list[int]:
    """How many editable positions are masked at each step: floor(M * cos(pi/2 * s/S) + 0.5)."""
    return [math.floor(editable * math.cos(math.pi / 2 * s / steps) + 0.5) for s in range(steps)]


# model_fn(ids [N, C] int64) -> float32 logits [R, N, C, K]
MaskedFn = Callable[[np.ndarray], np.ndarray]


def generate_masked(model_fn: MaskedFn, *, n_tokens: int, columns: int, codebook_size: int, special_tokens: dict,
                    seed: int, settings: SamplerSettings, kept: np.ndarray | None = None,
                    editable: np.ndarray | None = None, rng: Mulberry32 | None = None,
                    trace: list | None = None, max_tokens: int | None = None) -> np.ndarray:
    """MoMask-style decoding of an [n_tokens, columns] code map; `kept`/`editable` give inpainting.

    n_tokens must be a whole number in 1..max_tokens (the generator's; no upper limit when max_tokens is
    None), refused with a RequestError before model_fn runs, as are sampling settings out of range.

    `trace`, if given, receives one dict per step: the flat positions masked and the ids drawn there.
    """
    check_token_count(n_tokens, max_tokens)
    check_sampling(settings)
    mask_id = special_tokens["mask"]
    size = n_tokens * columns
    if editable is None:
        editable_flat = [True] * size
    else:
        editable_flat = [bool(v) for v in np.asarray(editable, dtype=bool).reshape(-1)]
    if kept is None:
        if not all(editable_flat):
            raise ValueError("inpainting needs the kept tokens")
        ids = [mask_id] * size
    else:
        ids = [int(v) for v in np.asarray(kept).reshape(-1)]
    positions = [i for i in range(size) if editable_flat[i]]
    score = [POS_INF] * size
    for i in positions:
        ids[i] = mask_id
        score[i] = 0.0
    rng = rng or Mulberry32(seed)
    schedule = masked_schedule(len(positions), settings.steps)
    for step in range(settings.steps):
        if step > 0:
            for i in sorted(positions, key=lambda j: (score[j], j))[: schedule[step]]:
                ids[i] = mask_id
                score[i] = 0.0
        masked = [i for i in positions if ids[i] == mask_id]
        rows = np.asarray(model_fn(np.asarray(ids, dtype=np.int64).reshape(n_tokens, columns)))
        rows = rows.reshape(rows.shape[0], size, codebook_size)
        drawn = []
        confidence = {}
        for i in masked:
            guided = guide(rows[0, i].tolist(), rows[1, i].tolist() if rows.shape[0] > 1 else None,
                           settings.guidance_scale)
            token = sample(guided, settings.temperature, settings.top_k, settings.top_p, rng)
            ids[i] = token
            confidence[i] = softmax(guided)[token]
            drawn.append(token)
        for i in positions:
            # Positions not drawn at this step were fixed earlier: they can never be re-masked.
            score[i] = confidence.get(i, POS_INF)
        if trace is not None:
            trace.append({"masked": masked, "drawn": drawn})
    return np.asarray(ids, dtype=np.int64).reshape(n_tokens, columns)
