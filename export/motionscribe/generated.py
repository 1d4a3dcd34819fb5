"""A generated motion as the Python API returns it (motionscribe.api, motionscribe.editing build on it)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .sampling import SamplerSettings
from .understanding import UnderstoodAs


@dataclass
class GeneratedMotion:
    frames: np.ndarray              # float32 [T, 18, 2], motion units (manifest motion.normalisation)
    tokens: np.ndarray              # int64 [N, columns]
    fps: float
    generator: str
    seed: int
    settings: SamplerSettings
    # The seconds asked for, when they fell outside 1..max_tokens tokens and were clamped to the nearest
    # (the browser clamps the same way, web/engine/duration.ts); None when the duration was kept as asked.
    clamped_from: float | None = None
    # How the prompt was understood (motionscribe.understanding): nearest known content and style, score, and
    # whether it is inside what the bundle was trained on; None for a bundle without an understanding file.
    understood_as: UnderstoodAs | None = None
    # What made it, in the motion file's provenance layout (motionscribe.provenance, contracts/motion.schema.json):
    # prompt, generator, seed, duration, sampling, bundle; a prefix, chain segments and seams when there were any.
    provenance: dict | None = None
