"""Train the length estimator (MoMask-style): caption sentence embedding -> motion-token count class.

    cd export && uv run python -m motionscribe.train.length --config configs/length_estimator.json

Targets are the token counts of the token cache's pieces (1..max_tokens; every tokenizer downsamples by
4, so any tokenizer's cache gives the same counts; the config's train.tokenizer picks one). Each step
pairs random pieces with one of their captions; cross-entropy over the classes, so the estimator learns
the spread of plausible durations, not just one.
"""
from __future__ import annotations

import random

import numpy as np
import torch
import torch.nn.functional as F

from ..models.length_estimator import LengthConfig, LengthEstimator
from . import loop
from .textcache import TextCache
from .tokens import TokenSet

TRAIN_DEFAULTS = {**loop.DEFAULTS, "tokenizer": "vq_joint2d_c6", "batch": 256, "lr": 1e-3, "val_batch": 1024}


class LengthTask(loop.TokenTask):
    def __init__(self, model: LengthEstimator, train: dict, sets: dict[str, TokenSet],
                 texts: dict[str, TextCache], device):
        super().__init__(model, train, sets, texts, device)
        self.lengths = {split: torch.from_numpy(ts.lengths()) for split, ts in sets.items()}

    def describe(self) -> str:
        return f"train={len(self.sets['train'])} val={len(self.sets['val'])} pieces"

    def make_batch(self, idx: list[int], captions: list[str], split: str) -> dict:
        return {"sentence_embedding": self.texts[split].sentence_embedding(captions, self.device),
                "lengths": self.lengths[split][idx].to(self.device), "count": len(idx)}

    def sample(self, rng: random.Random) -> list[dict]:
        ts = self.sets["train"]
        idx = [rng.randrange(len(ts)) for _ in range(self.train["batch"])]
        return [self.make_batch(idx, [rng.choice(ts.piece_captions(i)) for i in idx], "train")]

    def loss(self, model, batch: dict) -> dict:
        logits = model(batch["sentence_embedding"])["length_logits"]
        target = batch["lengths"] - 1
        return {"loss": F.cross_entropy(logits, target, reduction="sum"),
                "correct": (logits.argmax(-1) == target).sum(), "logits": logits}

    def validate(self, model) -> dict:
        """Every (validation piece, caption) pair: loss, exact and within-one-token accuracy, mean error."""
        ts = self.sets["val"]
        pairs = [(i, c) for i in range(len(ts)) for c in ts.piece_captions(i)]
        sums = {"loss": 0.0, "correct": 0, "within1": 0, "error": 0.0}
        for s in range(0, len(pairs), self.train["val_batch"]):
            chunk = pairs[s:s + self.train["val_batch"]]
            b = self.make_batch([i for i, _ in chunk], [c for _, c in chunk], "val")
            out = self.loss(model, b)
            gap = (out["logits"].argmax(-1) + 1 - b["lengths"]).abs()
            sums["loss"] += out["loss"].item()
            sums["correct"] += int(out["correct"])
            sums["within1"] += int((gap <= 1).sum())
            sums["error"] += float(gap.sum())
        n = max(1, len(pairs))
        return {"val_loss": sums["loss"] / n, "val_accuracy": sums["correct"] / n,
                "val_within1": sums["within1"] / n, "val_mean_error_tokens": sums["error"] / n,
                "val_mean_length": float(np.mean([len(ts.codes[i]) for i, _ in pairs])) if pairs else 0.0}


TRAINER = loop.Trainer("length_estimator", LengthConfig, LengthEstimator, LengthTask, TRAIN_DEFAULTS,
                       lambda cfg: {"max_tokens": cfg.max_tokens})


def main(argv: list[str] | None = None) -> None:
    loop.main_for(TRAINER, argv, __doc__)


if __name__ == "__main__":
    main()
