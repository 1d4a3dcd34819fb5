"""The evaluation protocol: repeated, seeded runs of the metrics for one or more rows, written to JSON.

A row is a generator: `generate(captions, lengths, rng) -> list of motions [T,18,2]` (motion units), or the
real test motions themselves (the ground truth). Every repeat shuffles the test set with its own seed,
draws one of each motion's captions, generates one motion per caption, and measures R-precision / MM-Dist
(in batches of 32), FID (against the real test motions' features) and Diversity. MultiModality generates `mm_generations`
motions for each of `mm_texts` captions. Each metric is reported as mean and 95% interval over repeats.
"""

from __future__ import annotations

import datetime
import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Protocol, Sequence

import numpy as np

from motionscribe.eval import metrics
from motionscribe.models.config import JsonConfig
from motionscribe.version import code_version

Generator = Callable[[Sequence[str], Sequence[int], np.random.Generator], list[np.ndarray]]


class FeatureEvaluator(Protocol):
    version: str
    sha256: str

    def encode_motions(self, motions: Sequence[np.ndarray]) -> np.ndarray: ...

    def encode_texts(self, captions: Sequence[str]) -> np.ndarray: ...


@dataclass(frozen=True)
class ProtocolConfig(JsonConfig):
    batch_size: int = 32
    top_k: int = 3
    repeats: int = 20
    diversity_pairs: int = 300
    mm_texts: int = 100
    mm_generations: int = 30
    mm_pairs: int = 10
    seed: int = 0

    @classmethod
    def from_json(cls, path: Path) -> "ProtocolConfig":
        return cls.from_dict(json.loads(Path(path).read_text()).get("protocol", {}))


@dataclass
class EvalSet:
    motions: list[np.ndarray]  # [T,18,2] each, motion units
    captions: list[list[str]]  # every caption of each motion; each repeat draws one per motion

    def __post_init__(self) -> None:
        if len(self.captions) != len(self.motions) or not all(self.captions):
            raise ValueError("each motion needs at least one caption")

    @classmethod
    def from_clips(cls, clips) -> "EvalSet":
        return cls([c.motion for c in clips], [list(c.captions) for c in clips])

    @property
    def lengths(self) -> np.ndarray:
        return np.array([len(m) for m in self.motions])

    def unique_captions(self) -> list[str]:
        return list(dict.fromkeys(c for captions in self.captions for c in captions))


class _Row:
    def __init__(self) -> None:
        self.values: dict[str, list[float]] = {}

    def add(self, name: str, value: float) -> None:
        self.values.setdefault(name, []).append(float(value))

    def summary(self) -> dict:
        out = {}
        for name, values in self.values.items():
            mean, interval = metrics.mean_and_interval(values)
            out[name] = {"mean": mean, "ci95": interval, "values": values}
        return out


class FeatureCache:
    """Evaluator features of the test set's real motions and of every test caption, computed once."""

    def __init__(self, test: EvalSet, evaluator: FeatureEvaluator):
        self.real = evaluator.encode_motions(test.motions)
        captions = test.unique_captions()
        self.text = dict(zip(captions, evaluator.encode_texts(captions)))

    def texts(self, captions: Sequence[str]) -> np.ndarray:
        return np.stack([self.text[c] for c in captions])


def _streams(config: ProtocolConfig, repeat: int) -> dict[str, np.random.Generator]:
    # Separate streams, so rows of one results file see the same order and captions in each repeat.
    names = ("order", "generate", "pairing", "diversity", "multimodality")
    return {name: np.random.default_rng([config.seed, repeat, i]) for i, name in enumerate(names)}


def evaluate_row(test: EvalSet, evaluator: FeatureEvaluator, config: ProtocolConfig,
                 generate: Generator | None = None,
                 transform: Callable[[np.ndarray], np.ndarray] | None = None,
                 shuffle_captions: bool = False,
                 multimodality: bool | None = None,
                 cache: FeatureCache | None = None,
                 groups: Sequence[str] | None = None) -> dict:
    """All metrics for one row, `config.repeats` times.

    generate=None scores the real test motions (the ground truth), optionally passed through
    `transform` (a sanity row). shuffle_captions scores each motion against another motion's caption.
    MultiModality needs a generator (default: on when there is one). groups (one label per test motion,
    e.g. its content) adds "by_group": R-precision top-1..top_k over each group's pairs (those in full
    batches of the same batched ranking) and how many pairs that was per repeat.
    """
    cache = cache or FeatureCache(test, evaluator)
    multimodality = generate is not None if multimodality is None else multimodality
    if multimodality and generate is None:
        raise ValueError("multimodality needs a generator")
    lengths = test.lengths
    real_rows = None
    if generate is None:  # real motions do not change between repeats: encode them once
        real_rows = cache.real if transform is None else evaluator.encode_motions([transform(m) for m in test.motions])
    row = _Row()
    by_group: dict[str, _Row] = {}
    for repeat in range(config.repeats):
        rng = _streams(config, repeat)
        order = rng["order"].permutation(len(test.motions))
        captions = [test.captions[i][rng["order"].integers(len(test.captions[i]))] for i in order]
        if generate is None:
            features = real_rows[order]
        else:
            features = evaluator.encode_motions(generate(captions, lengths[order].tolist(), rng["generate"]))
        text = cache.texts(captions)
        if shuffle_captions:
            text = text[rng["pairing"].permutation(len(text))]
        accuracy, distance = metrics.r_precision(features, text, config.batch_size, config.top_k)
        for k in range(config.top_k):
            row.add(f"r_precision_top{k + 1}", accuracy[k])
        if groups is not None:
            ranks = metrics.retrieval_ranks(features, text, config.batch_size)
            labels = np.asarray(groups, dtype=object)[order]
            for label in dict.fromkeys(groups):
                mine = ranks[(labels == label) & (ranks >= 0)]
                if len(mine):
                    group = by_group.setdefault(label, _Row())
                    group.add("pairs", len(mine))
                    for k in range(config.top_k):
                        group.add(f"r_precision_top{k + 1}", float((mine < k + 1).mean()))
        row.add("mm_dist", distance)
        row.add("fid", metrics.fid(features, cache.real))
        row.add("diversity", metrics.diversity(features, config.diversity_pairs, rng["diversity"]))
        if multimodality:
            mm_rng = rng["multimodality"]
            chosen = mm_rng.choice(len(test.motions), size=min(config.mm_texts, len(test.motions)), replace=False)
            mm_captions = [test.captions[i][mm_rng.integers(len(test.captions[i]))] for i in chosen]
            repeated = [c for c in mm_captions for _ in range(config.mm_generations)]
            repeated_lengths = [int(lengths[i]) for i in chosen for _ in range(config.mm_generations)]
            mm_features = evaluator.encode_motions(generate(repeated, repeated_lengths, rng["generate"]))
            mm_features = mm_features.reshape(len(chosen), config.mm_generations, -1)
            row.add("multimodality", metrics.multimodality(mm_features, config.mm_pairs, mm_rng))
    summary = row.summary()
    if groups is not None:
        summary["by_group"] = {label: by_group[label].summary() for label in sorted(by_group)}
    return summary


def results_document(title: str, evaluator: FeatureEvaluator, config: ProtocolConfig, split: str,
                     count: int, rows: list[dict], notes: str = "") -> dict:
    """rows: [{"name", "description", "metrics": evaluate_row(...)}]."""
    return {
        "title": title,
        "evaluator": {"version": evaluator.version, "sha256": evaluator.sha256},
        "protocol": asdict(config),
        "split": split,
        "count": count,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "code_version": code_version(),
        "notes": notes,
        "rows": rows,
    }


def join_rows(rows: list[dict], previous_rows: list[dict], order: list[str]) -> tuple[list[dict], list[dict], list[str]]:
    """A --merge of results files: `rows` (just run) with the earlier `previous_rows` they do not replace, in config
    order (`order`, row keys). Returns (the joined rows, the earlier rows kept, the keys of earlier rows dropped
    because the config no longer names them)."""
    ran = {r["key"] for r in rows}
    rank = {key: i for i, key in enumerate(order)}
    earlier = [r for r in previous_rows if r["key"] not in ran]
    kept = [r for r in earlier if r["key"] in rank]
    return sorted(rows + kept, key=lambda r: rank[r["key"]]), kept, [r["key"] for r in earlier if r["key"] not in rank]


def write_results(document: dict, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(document, indent=1) + "\n")
    return path
