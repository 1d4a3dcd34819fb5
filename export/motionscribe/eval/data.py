"""Clips of one split for evaluation and evaluator training, from the dataset package's loader."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motionscribe.paths import DEFAULT_DATA_DIR


@dataclass
class Clip:
    id: str
    motion: np.ndarray  # float32 [T,18,2], motion units (mirrors already applied)
    captions: list[str]
    label: str  # content + style: clips sharing it are not negatives of each other
    split: str


def load_split(split: str, data_dir: Path | None = None) -> list[Clip]:
    from motionscribe.data.dataset import MotionDataset

    dataset = MotionDataset(Path(data_dir or DEFAULT_DATA_DIR), split)
    clips = []
    for i in range(len(dataset)):
        content, style = dataset.labels(i)
        clips.append(Clip(id=str(dataset.meta(i)["id"]), motion=dataset.motion(i), captions=dataset.captions(i),
                          label=f"{content}|{style}", split=split))
    if not clips:
        raise ValueError(f"no clips in split {split!r} under {data_dir or DEFAULT_DATA_DIR}")
    return clips
