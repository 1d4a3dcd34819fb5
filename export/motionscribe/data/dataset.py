"""Loader for a built dataset (see store.py for the format), as the training code uses it.

    ds = MotionDataset("../data/bandai", "train")
    m = ds.motion(0)                 # float32 [T, 18, 2], mirrored already if ds.is_mirror(0)
    ds.captions(0), ds.labels(0)     # list[str], (content, style)
    x, caps, idx = ds.random_windows(rng, batch=32, length=64)   # float32 [32, 64, 18, 2]
"""
from __future__ import annotations

import random
from pathlib import Path

import numpy as np

from .mirror import mirror_motion, mirror_visibility
from .store import read_index


class MotionDataset:
    def __init__(self, root: str | Path, split: str | None = None, mirrors: bool = True,
                 yaws: list[float] | None = None, mmap: bool = True):
        self.root = Path(root)
        self.index = read_index(self.root)
        self.fps = float(self.index["fps"])
        self._frames = np.load(self.root / "motion.npy", mmap_mode="r" if mmap else None)
        self._visible = np.load(self.root / "visible.npy", mmap_mode="r" if mmap else None)
        items = self.index["clips"]
        if split is not None:
            items = [c for c in items if c["split"] == split]
        if not mirrors:
            items = [c for c in items if not c["mirror"]]
        if yaws is not None:
            items = [c for c in items if c.get("yaw", 0) in yaws]
        self.items = items
        self._by_id = {c["id"]: i for i, c in enumerate(items)}

    def __len__(self) -> int:
        return len(self.items)

    @property
    def ids(self) -> list[str]:
        return [c["id"] for c in self.items]

    def index_of(self, clip_id: str) -> int:
        return self._by_id[clip_id]

    def meta(self, i: int) -> dict:
        return self.items[i]

    def length(self, i: int) -> int:
        return self.items[i]["length"]

    def motion(self, i: int) -> np.ndarray:
        """float32 [T, 18, 2] in motion units (x right, y down)."""
        c = self.items[i]
        m = np.asarray(self._frames[c["offset"] : c["offset"] + c["length"]], dtype=np.float32)
        return mirror_motion(m) if c["mirror"] else m.copy()

    def visible(self, i: int) -> np.ndarray:
        """uint8 [T, 18]."""
        c = self.items[i]
        v = np.asarray(self._visible[c["offset"] : c["offset"] + c["length"]])
        return mirror_visibility(v) if c["mirror"] else v.copy()

    def captions(self, i: int) -> list[str]:
        return list(self.items[i]["captions"])

    def labels(self, i: int) -> tuple[str, str]:
        return self.items[i]["content"], self.items[i]["style"]

    def is_mirror(self, i: int) -> bool:
        return bool(self.items[i]["mirror"])

    def window(self, i: int, length: int = 64, rng: random.Random | None = None, start: int | None = None) -> np.ndarray:
        """float32 [length, 18, 2]: a random (or given) window of item i; short clips are padded by
        repeating their last frame, as the motion contract asks."""
        m = self.motion(i)
        T = m.shape[0]
        if T >= length:
            s = (rng or random).randrange(T - length + 1) if start is None else start
            return m[s : s + length]
        return np.concatenate([m, np.repeat(m[-1:], length - T, axis=0)])

    def random_windows(self, rng: random.Random, batch: int, length: int = 64,
                       by_frames: bool = True) -> tuple[np.ndarray, list[str], list[int]]:
        """A batch of random windows [batch, length, 18, 2], one random caption each, and the item indices.
        ``by_frames``: pick items in proportion to their frame count, so each item gets its share of the
        training frames. (Weighting by the number of window starts, T - length + 1, starved the clips near
        or under the window length: runs, median 63 frames, are 8% of the frames but got 3% of the windows.)"""
        weights = [c["length"] for c in self.items] if by_frames else None
        idx = rng.choices(range(len(self.items)), weights=weights, k=batch)
        x = np.stack([self.window(i, length, rng) for i in idx])
        caps = [rng.choice(self.items[i]["captions"]) for i in idx]
        return x, caps, idx

    def one_per_content(self, mirror: bool = False, seed: int = 0, prefer_style: str | None = "normal") -> list[int]:
        """One item per content (mirrored or not), picked at random (seeded), of ``prefer_style`` where the
        content has one."""
        rng = random.Random(seed)
        order = list(range(len(self.items)))
        rng.shuffle(order)
        order.sort(key=lambda i: self.items[i]["style"] != prefer_style)
        picked: dict[str, int] = {}
        for i in order:
            c = self.items[i]
            if c["mirror"] == mirror and c.get("yaw", 0) == 0:
                picked.setdefault(c["content"], i)
        return [picked[k] for k in sorted(picked)]
