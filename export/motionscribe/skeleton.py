"""The COCO-18 (OpenPose) skeleton, read from the shared contract `contracts/coco18.json`.

The JSON file is the single source of truth for the joint order, the limbs, the colours and the
left/right mirror map; this module only loads, validates and exposes it.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

from .paths import CONTRACTS_DIR

NUM_JOINTS = 18
NUM_LIMBS = 17

# MOTIONSCRIBE_SKELETON lets a packaged install point at a copy of the contract.
DEFAULT_SKELETON_PATH = Path(os.environ.get("MOTIONSCRIBE_SKELETON", CONTRACTS_DIR / "coco18.json"))


@dataclass(frozen=True)
class Skeleton:
    joints: tuple[str, ...]
    limbs: tuple[tuple[int, int], ...]
    colors: tuple[tuple[int, int, int], ...]
    mirror: tuple[int, ...]

    def index(self, name: str) -> int:
        return self.joints.index(name)


def _validate(raw: dict) -> Skeleton:
    joints = tuple(raw["joints"])
    limbs = tuple((int(a), int(b)) for a, b in raw["limbs"])
    colors = tuple(tuple(int(v) for v in c) for c in raw["colors"])
    mirror = tuple(int(m) for m in raw["mirror"])
    if len(joints) != NUM_JOINTS or len(set(joints)) != NUM_JOINTS:
        raise ValueError(f"expected {NUM_JOINTS} distinct joints, got {len(joints)}")
    if len(limbs) != NUM_LIMBS:
        raise ValueError(f"expected {NUM_LIMBS} limbs, got {len(limbs)}")
    for a, b in limbs:
        if not (0 <= a < NUM_JOINTS and 0 <= b < NUM_JOINTS) or a == b:
            raise ValueError(f"bad limb {(a, b)}")
    if len(colors) < NUM_JOINTS or any(len(c) != 3 or not all(0 <= v <= 255 for v in c) for c in colors):
        raise ValueError("need one RGB colour (0..255) per joint")
    if len(mirror) != NUM_JOINTS or sorted(mirror) != list(range(NUM_JOINTS)):
        raise ValueError("mirror must be a permutation of the joints")
    if any(mirror[mirror[i]] != i for i in range(NUM_JOINTS)):
        raise ValueError("mirror must be an involution (mirroring twice gives the identity)")
    return Skeleton(joints, limbs, colors, mirror)


def load_skeleton(path: str | Path | None = None) -> Skeleton:
    with open(path or DEFAULT_SKELETON_PATH, encoding="utf-8") as f:
        return _validate(json.load(f))


SKELETON = load_skeleton()
JOINTS = SKELETON.joints
LIMBS = SKELETON.limbs
COLORS = SKELETON.colors
MIRROR = SKELETON.mirror

