"""COCO-18 layout read straight from contracts/coco18.json (the single source of truth).

Kept local to the data package so the pipeline does not depend on motionscribe.skeleton's API.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

CONTRACT = Path(__file__).resolve().parents[3] / "contracts" / "coco18.json"


@dataclass(frozen=True)
class Coco18:
    joints: tuple[str, ...]
    limbs: tuple[tuple[int, int], ...]
    colors: tuple[tuple[int, int, int], ...]
    mirror: np.ndarray  # int64 [18]

    def index(self, name: str) -> int:
        return self.joints.index(name)


@lru_cache(maxsize=1)
def coco18() -> Coco18:
    spec = json.loads(CONTRACT.read_text())
    return Coco18(
        joints=tuple(spec["joints"]),
        limbs=tuple(tuple(l) for l in spec["limbs"]),
        colors=tuple(tuple(c) for c in spec["colors"]),
        mirror=np.asarray(spec["mirror"], dtype=np.int64),
    )


FACE_JOINTS = ("nose", "right_eye", "left_eye", "right_ear", "left_ear")
BODY_JOINTS = (
    "neck",
    "right_shoulder", "right_elbow", "right_wrist",
    "left_shoulder", "left_elbow", "left_wrist",
    "right_hip", "right_knee", "right_ankle",
    "left_hip", "left_knee", "left_ankle",
)
