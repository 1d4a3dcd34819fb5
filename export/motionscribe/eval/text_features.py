"""Frozen-MiniLM text inputs for the batched samplers: token states and sentence embeddings by caption,
from the training text caches where cached, else encoded once."""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
import torch

from ..train.textcache import EncodeFn, TextCache


class TextFeatures:
    """Frozen-MiniLM token states and sentence embeddings by caption: from the training text caches where a
    caption is cached, else encoded once (lazily loading the encoder) and remembered."""

    def __init__(self, caches: Sequence[TextCache] = (), encoder: Callable[[], tuple[EncodeFn, dict]] | None = None):
        self.caches = list(caches)
        self._encoder_factory = encoder
        self._encode: EncodeFn | None = None
        self._memo: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def _lookup(self, caption: str) -> tuple[np.ndarray, np.ndarray] | None:
        for cache in self.caches:
            row = cache.row.get(caption)
            if row is not None:
                start, n = int(cache.offsets[row]), int(cache.lengths[row])
                return (np.asarray(cache.states[start:start + n], np.float32),
                        np.asarray(cache.sentence[row], np.float32))
        return None

    def _ensure(self, captions: Sequence[str]) -> None:
        missing = []
        for caption in dict.fromkeys(captions):
            if caption in self._memo:
                continue
            found = self._lookup(caption)
            if found is None:
                missing.append(caption)
            else:
                self._memo[caption] = found
        if not missing:
            return
        if self._encode is None:
            if self._encoder_factory is None:
                from ..train.textcache import minilm_encoder

                self._encoder_factory = minilm_encoder
            self._encode = self._encoder_factory()[0]
        for start in range(0, len(missing), 64):
            chunk = missing[start:start + 64]
            with torch.no_grad():
                states, mask, sentence = self._encode(chunk)
            for row, caption in enumerate(chunk):
                n = int(np.asarray(mask[row]).sum())
                self._memo[caption] = (np.asarray(states[row, :n], np.float32), np.asarray(sentence[row], np.float32))

    def batch(self, captions: Sequence[str]) -> tuple[torch.Tensor, torch.Tensor]:
        """text_states float32 [B, L, H] zero-padded to the longest, text_mask int64 [B, L]."""
        self._ensure(captions)
        states = [self._memo[c][0] for c in captions]
        longest = max(len(s) for s in states)
        out = torch.zeros(len(states), longest, states[0].shape[1])
        mask = torch.zeros(len(states), longest, dtype=torch.long)
        for b, s in enumerate(states):
            out[b, : len(s)] = torch.from_numpy(s)
            mask[b, : len(s)] = 1
        return out, mask

    def sentence(self, captions: Sequence[str]) -> np.ndarray:
        """float32 [B, H], L2-normalised."""
        self._ensure(captions)
        return np.stack([self._memo[c][1] for c in captions])

    def token_count(self, caption: str) -> int:
        self._ensure([caption])
        return len(self._memo[caption][0])


def with_uncond(states: torch.Tensor, mask: torch.Tensor, guided: bool) -> tuple[torch.Tensor, torch.Tensor]:
    """Rows [cond..., uncond...]: the unconditional rows repeat the text with an all-zero mask (contract)."""
    if not guided:
        return states, mask
    return torch.cat([states, states]), torch.cat([mask, torch.zeros_like(mask)])
