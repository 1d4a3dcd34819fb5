"""Paraphrase generalisation: do generated motions show the content a held-out, differently worded prompt
asks for?

The prompts (configs/paraphrases.json) were written by hand, unlike any caption template, each with its
intended content label. A motion is classified 24-way with the evaluator: its motion feature is compared
(Euclidean distance, as R-precision) with the evaluator text features of one canonical caption per
content, "A person <the content's first phrase>." from the caption bank. Top-k accuracy = share of
prompts whose intended content is among the k nearest canonical captions (ties count against it).

The same classification of the real test motions (their content labels) is the ceiling; the evaluator
text features of the paraphrases themselves, classified the same way, show how much of the prompt's
meaning the evaluator's text side keeps.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..data.captions import content_phrases, load_bank
from ..paths import CONFIG_DIR
from . import metrics

DEFAULT_PARAPHRASES = CONFIG_DIR / "paraphrases.json"


@dataclass(frozen=True)
class ParaphraseSet:
    contents: list[str]          # the classes, in a fixed order
    texts: list[str]
    labels: list[str]            # intended content of each text

    @classmethod
    def load(cls, path: str | Path = DEFAULT_PARAPHRASES) -> "ParaphraseSet":
        raw = json.loads(Path(path).read_text())
        prompts = raw["prompts"]
        unknown = {p["content"] for p in prompts} - set(raw["contents"])
        if unknown:
            raise ValueError(f"paraphrases name contents outside the list: {sorted(unknown)}")
        return cls(list(raw["contents"]), [p["text"] for p in prompts], [p["content"] for p in prompts])


def canonical_caption(content: str, bank: dict | None = None) -> str:
    """'A person walks forward.': the plain template with the content's first present-tense phrase."""
    return f"A person {content_phrases(content, bank or load_bank())['present'][0]}."


def content_ranks(features: np.ndarray, class_features: np.ndarray, labels: Sequence[int]) -> np.ndarray:
    """Per sample, the rank (0 = nearest) of its intended class among all classes, by Euclidean distance;
    other classes at the same distance rank before it."""
    distances = metrics.pairwise_distances(features, class_features)
    own = distances[np.arange(len(labels)), np.asarray(labels)]
    return (distances <= own[:, None]).sum(1) - 1


def accuracy(ranks: np.ndarray, top: Sequence[int] = (1, 3)) -> dict[str, float]:
    return {f"top{k}": float((np.asarray(ranks) < k).mean()) for k in top}


class ContentClassifier:
    """24-way content classification of motions (or texts) in the evaluator's space."""

    def __init__(self, evaluator, contents: Sequence[str]):
        self.evaluator = evaluator
        self.contents = list(contents)
        self.index = {c: i for i, c in enumerate(self.contents)}
        self.captions = [canonical_caption(c) for c in self.contents]
        self.class_features = evaluator.encode_texts(self.captions)

    def ranks(self, features: np.ndarray, labels: Sequence[str]) -> np.ndarray:
        return content_ranks(features, self.class_features, [self.index[label] for label in labels])

    def motions(self, motions: Sequence[np.ndarray], labels: Sequence[str]) -> np.ndarray:
        return self.ranks(self.evaluator.encode_motions(motions), labels)

    def texts(self, texts: Sequence[str], labels: Sequence[str]) -> np.ndarray:
        return self.ranks(self.evaluator.encode_texts(texts), labels)


def summarise(ranks_per_repeat: list[np.ndarray], labels: Sequence[str], top: Sequence[int] = (1, 3)) -> dict:
    """Mean and 95% interval over repeats of the top-k accuracies, plus per-content top-k (over repeats and
    that content's prompts) and every repeat's ranks."""
    out = {}
    for k in top:
        values = [float((r < k).mean()) for r in ranks_per_repeat]
        mean, interval = metrics.mean_and_interval(values)
        out[f"top{k}"] = {"mean": mean, "ci95": interval, "values": values}
    stacked = np.stack(ranks_per_repeat)                 # [repeats, prompts]
    labels = np.asarray(labels, dtype=object)
    out["by_content"] = {content: {f"top{k}": float((stacked[:, labels == content] < k).mean()) for k in top}
                         for content in dict.fromkeys(labels.tolist())}
    out["ranks"] = stacked.tolist()
    return out
