"""Per-frame motion statistics and the body-part views the editing study (eval/editing.py) judges motions by:
joint changes between two motions, speed and acceleration maxima over windows, and a motion's arms (or legs)
alone on a neutral body."""
from __future__ import annotations

from typing import Sequence

import numpy as np

from ..skeleton import JOINTS

NECK = JOINTS.index("neck")
SHOULDERS = {JOINTS.index("right_shoulder"): (JOINTS.index("right_elbow"), JOINTS.index("right_wrist")),
             JOINTS.index("left_shoulder"): (JOINTS.index("left_elbow"), JOINTS.index("left_wrist"))}
ARM_JOINTS = sorted(set(SHOULDERS) | {j for pair in SHOULDERS.values() for j in pair})


def joint_change(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """[T, 18] displacement of every joint between two motions of the same length."""
    return np.linalg.norm(np.asarray(a, np.float64) - np.asarray(b, np.float64), axis=-1)


def speeds(frames: np.ndarray) -> np.ndarray:
    """[T-1] largest joint displacement between consecutive frames."""
    return np.linalg.norm(np.diff(np.asarray(frames, np.float64), axis=0), axis=-1).max(1)


def accelerations(frames: np.ndarray) -> np.ndarray:
    """[T-2] largest joint second difference."""
    return np.linalg.norm(np.diff(np.asarray(frames, np.float64), 2, axis=0), axis=-1).max(1)


def window_stats(frames: np.ndarray, start: int, end: int) -> tuple[float, float]:
    """(speed, acceleration) maxima over frames [start, end), clipped to the motion."""
    window = frames[max(0, start): min(len(frames), end)]
    return float(speeds(window).max()), float(accelerations(window).max())


def sliding_window_stats(frames: np.ndarray, width: int, starts: Sequence[int] | None = None) -> np.ndarray:
    """[W, 2] (speed, acceleration) maxima of every `width`-frame window (or those starting at `starts`)."""
    if len(frames) < width:
        return np.zeros((0, 2))
    s, a = speeds(frames), accelerations(frames)
    starts = range(len(frames) - width + 1) if starts is None else starts
    return np.array([[s[i: i + width - 1].max(), a[i: i + width - 2].max()] for i in starts]).reshape(-1, 2)


def by_distance(change: np.ndarray, start: int, end: int) -> dict[int, float]:
    """Largest per-frame change (max over joints) at each distance in frames from the frames [start, end)."""
    per_frame = change.max(1)
    out: dict[int, float] = {}
    for f in range(len(per_frame)):
        if start <= f < end:
            continue
        d = start - f if f < start else f - end + 1
        out[d] = max(out.get(d, 0.0), float(per_frame[f]))
    return out


def neutral_pose(motions: Sequence[np.ndarray]) -> np.ndarray:
    """[18, 2] median first frame about the neck (the test motions start at rest)."""
    return np.median(np.stack([m[0] - m[0, NECK] for m in motions]), 0).astype(np.float32)


def arms_view(frames: np.ndarray, neutral: np.ndarray) -> np.ndarray:
    """The neutral body, standing still, with the motion's arms (shoulders, elbows, wrists) about its neck."""
    out = np.repeat(neutral[None], len(frames), 0)
    out[:, ARM_JOINTS] = neutral[NECK] + frames[:, ARM_JOINTS] - frames[:, NECK: NECK + 1]
    return out


def legs_view(frames: np.ndarray, neutral: np.ndarray) -> np.ndarray:
    """The motion with elbows and wrists hung in the neutral pose from its own shoulders."""
    out = np.array(frames, np.float32, copy=True)
    for shoulder, (elbow, wrist) in SHOULDERS.items():
        out[:, [elbow, wrist]] = frames[:, shoulder: shoulder + 1] + neutral[[elbow, wrist]] - neutral[shoulder]
    return out
