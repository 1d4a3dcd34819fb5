"""Broken-skeleton check: frames whose bone lengths are far from any body's.

A 2D projection can shorten a bone (an arm pointing at the camera) but never make it longer than the body's
own, so the check flags stretching: a frame is broken when any body bone (the 12 limbs between neck,
shoulders, elbows, wrists, hips, knees and ankles: the face's short, noisy limbs are left out) is longer
than STRETCH times the 99.9th percentile of that bone's length over every frame of the real train motions,
plus SLACK body heights (motion units are body heights, so the reference holds across subjects; the slack
keeps the short neck-shoulder bones from flagging the few-centimetre jitter every tokenizer round trip
has). The same check on the real test motions, and on their tokenizer round trips, shows its false alarms.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..skeleton import JOINTS, LIMBS

FACE = {JOINTS.index(n) for n in ("nose", "right_eye", "left_eye", "right_ear", "left_ear")}
BODY_LIMBS = [(a, b) for a, b in LIMBS if a not in FACE and b not in FACE]
STRETCH = 1.25
SLACK = 0.05
QUANTILE = 0.999


def bone_lengths(motion: np.ndarray) -> np.ndarray:
    """float [T, bones]: each body bone's 2D length per frame."""
    motion = np.asarray(motion, np.float64)
    return np.stack([np.linalg.norm(motion[:, a] - motion[:, b], axis=-1) for a, b in BODY_LIMBS], axis=1)


@dataclass(frozen=True)
class BoneCheck:
    limits: np.ndarray              # [bones]: longest allowed length per body bone

    @classmethod
    def from_motions(cls, motions: Sequence[np.ndarray]) -> "BoneCheck":
        lengths = np.concatenate([bone_lengths(m) for m in motions])
        return cls(STRETCH * np.quantile(lengths, QUANTILE, axis=0) + SLACK)

    def broken_frames(self, motion: np.ndarray) -> np.ndarray:
        """bool [T]: frames with a bone longer than its limit."""
        return (bone_lengths(motion) > self.limits).any(axis=1)

    def summary(self, motions: Sequence[np.ndarray], labels: Sequence[str]) -> dict:
        """Share of broken frames and of motions with any broken frame, overall and per label."""
        flags = [self.broken_frames(m) for m in motions]
        labels = np.asarray(labels, dtype=object)

        def stats(index) -> dict:
            chosen = [flags[i] for i in index]
            frames = np.concatenate(chosen) if chosen else np.zeros(0, bool)
            return {"motions": len(chosen), "frames": int(frames.size),
                    "broken_frames": float(frames.mean()) if frames.size else 0.0,
                    "broken_motions": float(np.mean([f.any() for f in chosen])) if chosen else 0.0}

        return {**stats(range(len(motions))),
                "by_content": {c: stats(np.flatnonzero(labels == c)) for c in sorted(set(labels.tolist()))}}

    def describe(self) -> dict:
        return {"stretch": STRETCH, "slack": SLACK, "quantile": QUANTILE,
                "limits": {f"{JOINTS[a]}-{JOINTS[b]}": round(float(v), 4) for (a, b), v in zip(BODY_LIMBS, self.limits)}}
