"""Checks that catch a broken conversion. Each returns a list of problems (empty: passed)."""
from __future__ import annotations

import numpy as np

from ..skeleton import JOINTS
from .mirror import mirror_motion


class CheckError(ValueError):
    pass


def _j(name: str) -> int:
    return JOINTS.index(name)


def bone_lengths_constant(world_pos: np.ndarray, parents: np.ndarray, rel_tol: float = 0.02, names=None) -> list[str]:
    """Each bone's length (joint to parent, 3D FK output) varies by at most rel_tol of its median.

    Children of a root are skipped: rigs with a dummy root (Bandai's joint_Root) carry the body's travel
    there, and that is not a bone."""
    problems = []
    for j, p in enumerate(parents):
        if p < 0 or parents[p] < 0:
            continue
        length = np.linalg.norm(world_pos[:, j] - world_pos[:, p], axis=-1)
        med = float(np.median(length))
        if med < 1e-6:
            continue
        spread = float(length.max() - length.min()) / med
        if spread > rel_tol:
            label = names[j] if names is not None else str(j)
            problems.append(f"bone {label} length varies by {100 * spread:.1f}% (limit {100 * rel_tol:.0f}%)")
    return problems


def feet_point_forward(joints: np.ndarray, toes: np.ndarray | None, min_cos: float = 0.3) -> list[str]:
    """3D, Y up: the toes lie ahead of the ankles along the torso's forward (from the labelled right and left
    joints). Swapped left/right names or a mirrored (left-handed) rig put the front behind the subject,
    which no 2D check can see because the camera follows the labelled sides."""
    if toes is None:
        return []
    from .body import body_frame

    fwd = body_frame(joints)[..., 0]
    cos = []
    for k, ankle in enumerate(("right_ankle", "left_ankle")):
        d = toes[:, k] - joints[:, _j(ankle)]
        d[:, 1] = 0.0
        n = np.linalg.norm(d, axis=-1)
        # stance frames only (ankle in its lowest 30%): in a run's back kick the toes point backward
        height = joints[:, _j(ankle), 1]
        ok = (n > 1e-9) & (height <= np.quantile(height, 0.3) + 1e-9)
        cos.append(np.sum(d[ok] * fwd[ok], -1) / n[ok])
    mean = float(np.mean(np.concatenate(cos))) if any(len(c) for c in cos) else 1.0
    if mean < min_cos:
        return [f"feet point backward (mean cos {mean:.2f} to the torso's front): left/right swapped or mirrored rig"]
    return []


def finite(motion: np.ndarray) -> list[str]:
    bad = ~np.isfinite(motion)
    return [f"{int(bad.any(axis=(1, 2)).sum())} frames with NaN or inf"] if bad.any() else []


def right_on_image_left(motion: np.ndarray) -> list[str]:
    """Front view, frame 0: the right shoulder and right hip have smaller x than the left ones."""
    f = motion[0]
    problems = []
    for a, b in (("right_shoulder", "left_shoulder"), ("right_hip", "left_hip")):
        if not f[_j(a), 0] < f[_j(b), 0]:
            problems.append(f"left/right swapped: {a} x={f[_j(a), 0]:.3f} is not left of {b} x={f[_j(b), 0]:.3f}")
    return problems


def upright(motion: np.ndarray) -> list[str]:
    """y is down: over most frames the neck is above the mid-hip and the hips above the ankles."""
    mid_hip = 0.5 * (motion[:, _j("right_hip"), 1] + motion[:, _j("left_hip"), 1])
    ankles = 0.5 * (motion[:, _j("right_ankle"), 1] + motion[:, _j("left_ankle"), 1])
    problems = []
    if np.mean(motion[:, _j("neck"), 1] < mid_hip) < 0.5:
        problems.append("not upright: neck below mid-hip in most frames (y must point down)")
    if np.mean(mid_hip < ankles) < 0.5:
        problems.append("not upright: hips below ankles in most frames")
    return problems


def not_frozen(motion: np.ndarray, max_run: int = 10, eps: float = 1e-5) -> list[str]:
    """No run of more than ``max_run`` consecutive frames identical to the previous one, and not static."""
    if motion.shape[0] < 2:
        return ["fewer than 2 frames"]
    still = np.abs(np.diff(motion, axis=0)).max(axis=(1, 2)) < eps
    run = best = 0
    for s in still:
        run = run + 1 if s else 0
        best = max(best, run)
    problems = []
    if best > max_run:
        problems.append(f"{best} consecutive frozen frames (limit {max_run})")
    if np.ptp(motion, axis=0).max() < 1e-3:
        problems.append("static clip: no joint moves")
    return problems


def mirrors(motion: np.ndarray, mirrored: np.ndarray, atol: float = 1e-6) -> list[str]:
    """``mirrored`` is ``motion`` mirrored: equals mirror_motion(motion), mirroring it again gives ``motion``
    back, and it still faces the camera (a mirrored front view is a front view: its right side, which was
    the source's left, is still on image left; negating x without swapping joints would fail here)."""
    problems = []
    if mirrored.shape != motion.shape or not np.allclose(mirrored, mirror_motion(motion), atol=atol):
        problems.append("mirrored clip is not the mirror of its source")
    if not np.allclose(mirror_motion(mirrored), motion, atol=atol):
        problems.append("mirroring twice does not give the source back")
    if not right_on_image_left(motion) and right_on_image_left(mirrored):
        problems.append("mirrored clip has its right side on image right: joints were not swapped")
    return problems


def clip_2d_checks(motion: np.ndarray, mirrored: np.ndarray | None = None, front_view: bool = True,
                   max_frozen_run: int = 10) -> list[str]:
    problems = finite(motion)
    if problems:
        return problems
    if front_view:
        problems += right_on_image_left(motion)
    problems += upright(motion)
    problems += not_frozen(motion, max_run=max_frozen_run)
    if mirrored is not None:
        problems += mirrors(motion, mirrored)
    return problems


def require(problems: list[str], what: str = "clip") -> None:
    if problems:
        raise CheckError(f"{what}: " + "; ".join(problems))
