"""The non-learned baseline: the train motion whose caption is nearest (MiniLM sentence cosine) to the prompt."""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from .generators import Timer
from .text_features import TextFeatures


@dataclass
class RetrievalIndex:
    """Train captions (distinct) with their MiniLM sentence embeddings and the items carrying each."""
    captions: list[str]
    embeddings: np.ndarray                         # float32 [n, H], L2-normalised
    items: list[list[int]]                         # per caption: dataset items with that caption
    motion: Callable[[int], np.ndarray] = field(repr=False)


class NearestCaptionRetrieval:
    """The train motion whose caption is nearest (cosine of MiniLM sentence embeddings) to the prompt; when
    several train items carry that caption, one of them at random. With lengths given, a longer motion is
    cut to the requested length (a shorter one is returned whole)."""

    def __init__(self, index: RetrievalIndex, text: TextFeatures):
        self.index, self.text = index, text
        self.timer = Timer()

    def nearest(self, captions: Sequence[str]) -> np.ndarray:
        similarity = self.text.sentence(captions) @ self.index.embeddings.T
        return similarity.argmax(1)

    def __call__(self, captions: Sequence[str], lengths: Sequence[int] | None,
                 rng: np.random.Generator) -> list[np.ndarray]:
        start = time.perf_counter()
        out = []
        for row, best in enumerate(self.nearest(captions)):
            pool = self.index.items[int(best)]
            motion = self.index.motion(pool[int(rng.integers(len(pool)))])
            out.append(motion if lengths is None else motion[: int(lengths[row])])
        self.timer.add(time.perf_counter() - start, len(captions))
        return out


def retrieval_index(dataset, text: TextFeatures) -> RetrievalIndex:
    """Index a MotionDataset split (the train split for the baseline)."""
    items: dict[str, list[int]] = {}
    for i in range(len(dataset)):
        for caption in dataset.captions(i):
            items.setdefault(caption, []).append(i)
    captions = sorted(items)
    return RetrievalIndex(captions, text.sentence(captions).astype(np.float32), [items[c] for c in captions],
                          dataset.motion)
