"""Style classifier over motions: does a motion look tired, elderly, feminine...?

A multinomial logistic regression (L2, full-batch L-BFGS; seconds on a CPU) over one of two motion
descriptions, trained on the train split's motions and their style labels:
- "evaluator": the frozen evaluator's motion features (256, unit length);
- "pose": per-motion statistics of the pose itself: mean and standard deviation over time of every joint
  relative to the neck, and of every joint's frame-to-frame velocity, plus the clip's length in seconds.
The description and the L2 weight are picked on the validation split (FEATURES x L2_CHOICES); the test split
only measures. Accuracy is reported plainly and balanced (mean per-style recall), since a few styles have
hundreds of clips and most have a handful.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import torch

FEATURES = ("evaluator", "pose")
L2_CHOICES = (1e-4, 1e-3, 1e-2)


def pose_features(motions: Sequence[np.ndarray], fps: float = 20.0) -> np.ndarray:
    rows = []
    for m in motions:
        m = np.asarray(m, np.float64)
        rel = m - m[:, 1:2]                               # joints relative to the neck
        vel = np.diff(m, axis=0) if len(m) > 1 else np.zeros_like(m[:1])
        rows.append(np.concatenate([rel.mean(0).ravel(), rel.std(0).ravel(), vel.mean(0).ravel(),
                                    vel.std(0).ravel(), [len(m) / fps]]))
    return np.asarray(rows, np.float32)


@dataclass
class StyleClassifier:
    styles: list[str]
    feature: str
    l2: float
    mean: np.ndarray
    scale: np.ndarray
    weight: np.ndarray             # [features, styles]
    bias: np.ndarray               # [styles]

    @staticmethod
    def describe_motions(feature: str, motions: Sequence[np.ndarray], evaluator) -> np.ndarray:
        return evaluator.encode_motions(motions) if feature == "evaluator" else pose_features(motions)

    @classmethod
    def fit(cls, x: np.ndarray, labels: Sequence[str], styles: Sequence[str], feature: str, l2: float,
            iterations: int = 300) -> "StyleClassifier":
        mean, scale = x.mean(0), x.std(0) + 1e-6
        xt = torch.from_numpy((x - mean) / scale).double()
        index = {s: i for i, s in enumerate(styles)}
        y = torch.tensor([index[s] for s in labels])
        w = torch.zeros(x.shape[1], len(styles), dtype=torch.float64, requires_grad=True)
        b = torch.zeros(len(styles), dtype=torch.float64, requires_grad=True)
        opt = torch.optim.LBFGS([w, b], max_iter=iterations, line_search_fn="strong_wolfe")

        def closure():
            opt.zero_grad()
            loss = torch.nn.functional.cross_entropy(xt @ w + b, y) + l2 * (w ** 2).sum()
            loss.backward()
            return loss

        opt.step(closure)
        return cls(list(styles), feature, l2, mean, scale, w.detach().numpy(), b.detach().numpy())

    def predict(self, x: np.ndarray) -> list[str]:
        logits = ((x - self.mean) / self.scale) @ self.weight + self.bias
        return [self.styles[i] for i in logits.argmax(1)]


def accuracy(predicted: Sequence[str], labels: Sequence[str]) -> dict:
    predicted, labels = np.asarray(predicted, dtype=object), np.asarray(labels, dtype=object)
    per_style = {s: float((predicted[labels == s] == s).mean()) for s in sorted(set(labels.tolist()))}
    return {"count": int(len(labels)), "accuracy": float((predicted == labels).mean()) if len(labels) else 0.0,
            "balanced_accuracy": float(np.mean(list(per_style.values()))) if per_style else 0.0,
            "by_style": per_style}


def train_and_pick(train, val, evaluator) -> tuple[StyleClassifier, list[dict]]:
    """Every (feature, L2) choice fitted on train and scored on val; the best balanced val accuracy wins."""
    styles = sorted({c.label.split("|")[1] for c in train})
    style_of = lambda clips: [c.label.split("|")[1] for c in clips]
    tried, best = [], None
    for feature in FEATURES:
        xtr = StyleClassifier.describe_motions(feature, [c.motion for c in train], evaluator)
        xva = StyleClassifier.describe_motions(feature, [c.motion for c in val], evaluator)
        for l2 in L2_CHOICES:
            clf = StyleClassifier.fit(xtr, style_of(train), styles, feature, l2)
            score = accuracy(clf.predict(xva), style_of(val))
            tried.append({"feature": feature, "l2": l2, "val_accuracy": score["accuracy"],
                          "val_balanced_accuracy": score["balanced_accuracy"]})
            if best is None or score["balanced_accuracy"] > best[0]:
                best = (score["balanced_accuracy"], clf)
    return best[1], tried
