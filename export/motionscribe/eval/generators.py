"""The protocol's text-to-motion Generator over a token sampler (motionscribe.batched_sampling) and a
tokenizer: `generate(captions, lengths, rng) -> [motion [T, 18, 2]]`."""
from __future__ import annotations

import time
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import torch

from ..models.vq import DOWNSAMPLE, MotionVQ
from .text_features import TextFeatures


# --- the protocol's Generator ------------------------------------------------------------------------------

# sampler(text_states, text_mask, sentence, n_tokens or None, seeds) -> codes per row (batched_sampling)
TokenSampler = Callable[[torch.Tensor, torch.Tensor, np.ndarray, Sequence[int] | None, Sequence[int]],
                        list[np.ndarray]]


@dataclass
class Timer:
    """Wall time of whole generate calls (text lookup, sampling, decoding) and how many motions they gave."""
    seconds: float = 0.0
    samples: int = 0
    calls: int = 0

    def add(self, seconds: float, samples: int) -> None:
        self.seconds += seconds
        self.samples += samples
        self.calls += 1

    def summary(self) -> dict:
        return {"seconds": self.seconds, "samples": self.samples, "calls": self.calls,
                "ms_per_sample": 1000 * self.seconds / max(1, self.samples)}


def frames_to_tokens(frames: int, max_tokens: int) -> int:
    """A motion of `frames` frames is ceil(frames / 4) tokens (the contract pads to a multiple of 4), at
    most max_tokens (196 frames): longer motions are generated at the longest length the models know."""
    return max(1, min(max_tokens, -(-int(frames) // DOWNSAMPLE)))


class TokenGenerator:
    """protocol.Generator over a token sampler and a tokenizer.

    duration "fixed": each motion gets the real motion's length in tokens (T2M-GPT / MoMask evaluation) and
    is trimmed to the real frame count; "auto": the generator decides (contracts/README.md, "Auto duration") and `lengths` is ignored. Prompts are batched `batch_size` at a time, sorted by length so a
    batch wastes little on its longest member."""

    def __init__(self, sampler: TokenSampler, tokenizer: MotionVQ, text: TextFeatures, max_tokens: int,
                 batch_size: int = 64, duration: str = "fixed"):
        if duration not in ("fixed", "auto"):
            raise ValueError("duration is 'fixed' or 'auto'")
        self.sampler, self.tokenizer, self.text = sampler, tokenizer.eval(), text
        self.max_tokens, self.batch_size, self.duration = max_tokens, batch_size, duration
        self.timer = Timer()

    def __call__(self, captions: Sequence[str], lengths: Sequence[int] | None,
                 rng: np.random.Generator) -> list[np.ndarray]:
        start = time.perf_counter()
        seeds = rng.integers(0, 2**32, size=len(captions)).tolist()   # one generation's seed, as in the app
        fixed = self.duration == "fixed"
        if fixed and lengths is None:
            raise ValueError("fixed duration needs the lengths")
        n_tokens = [frames_to_tokens(t, self.max_tokens) for t in lengths] if fixed else None
        key = (lambda i: n_tokens[i]) if fixed else (lambda i: self.text.token_count(captions[i]))
        order = sorted(range(len(captions)), key=key)
        motions: list[np.ndarray | None] = [None] * len(captions)
        for s in range(0, len(order), self.batch_size):
            idx = order[s:s + self.batch_size]
            batch_captions = [captions[i] for i in idx]
            states, mask = self.text.batch(batch_captions)
            codes = self.sampler(states, mask, self.text.sentence(batch_captions),
                                 [n_tokens[i] for i in idx] if fixed else None, [seeds[i] for i in idx])
            for i, motion in zip(idx, self.decode(codes)):
                motions[i] = motion[: int(lengths[i])] if fixed else motion
        self.timer.add(time.perf_counter() - start, len(captions))
        return motions

    @torch.no_grad()
    def decode(self, codes: list[np.ndarray]) -> list[np.ndarray]:
        """Decode in groups of equal token count, so no padding ever reaches the convolutions."""
        out: list[np.ndarray | None] = [None] * len(codes)
        groups: dict[int, list[int]] = {}
        for i, c in enumerate(codes):
            groups.setdefault(len(c), []).append(i)
        for idx in groups.values():
            motion = self.tokenizer.decode(torch.from_numpy(np.stack([codes[i] for i in idx])).long()).numpy()
            for row, i in enumerate(idx):
                out[i] = motion[row]
        return out


@contextmanager
def with_duration(generate, duration: str):
    """A TokenGenerator switched to `duration` ("fixed" | "auto") for the block, then back; any other
    protocol.Generator (retrieval) is passed through as it is."""
    if not isinstance(generate, TokenGenerator):
        yield generate
        return
    old, generate.duration = generate.duration, duration
    try:
        yield generate
    finally:
        generate.duration = old
