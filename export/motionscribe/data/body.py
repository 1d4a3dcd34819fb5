"""Body-level geometry on 3D COCO-18 joints in the canonical world (right-handed, Y up)."""
from __future__ import annotations

import numpy as np

from ..skeleton import JOINTS

_UP_TO_Y = {  # rotation taking a rig's up axis to +Y, keeping a right-handed frame
    "+y": np.eye(3),
    "-y": np.diag([1.0, -1.0, -1.0]),
    "+z": np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]]),
    "-z": np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]]),
    "+x": np.array([[0, 1.0, 0], [-1.0, 0, 0], [0, 0, 1.0]]),
    "-x": np.array([[0, -1.0, 0], [1.0, 0, 0], [0, 0, 1.0]]),
}


def up_to_y(up: str) -> np.ndarray:
    return _UP_TO_Y[up]


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(n, 1e-9)


def _j(name: str) -> int:
    return JOINTS.index(name)


def body_frame(joints: np.ndarray) -> np.ndarray:
    """Per-frame torso frame [T, 3, 3] whose columns are forward, up, right (world, unit).

    up: mid-hip to neck; right: the subject's right, from the shoulder and hip lines; forward = up x right
    (right-handed: a subject facing +Z with Y up has their right toward -X).
    """
    mid_hip = 0.5 * (joints[:, _j("right_hip")] + joints[:, _j("left_hip")])
    up = _unit(joints[:, _j("neck")] - mid_hip)
    side = (joints[:, _j("right_shoulder")] - joints[:, _j("left_shoulder")]) + (
        joints[:, _j("right_hip")] - joints[:, _j("left_hip")]
    )
    right = _unit(side - np.sum(side * up, -1, keepdims=True) * up)
    forward = np.cross(up, right)
    return np.stack([forward, up, right], axis=-1)


def initial_front(joints: np.ndarray, frames: int = 1) -> np.ndarray:
    """Horizontal unit vector [3] the subject faces over its first ``frames`` frames (world Y up)."""
    j = joints[:frames]
    side = (j[:, _j("right_shoulder")] - j[:, _j("left_shoulder")]) + (j[:, _j("right_hip")] - j[:, _j("left_hip")])
    side = side.mean(0)
    side[1] = 0.0
    if np.linalg.norm(side) < 1e-9:
        raise ValueError("cannot find the subject's front: shoulders and hips are vertical at the start")
    right = side / np.linalg.norm(side)
    return np.cross(np.array([0.0, 1.0, 0.0]), right)


def body_height(joints: np.ndarray, head: np.ndarray) -> float:
    """Pose-independent body size: leg (hip-knee-ankle, mean of both sides) + mid-hip to neck + neck to head
    joint, each a median over frames. For a person standing straight this is the ankle-to-head-joint height."""
    def seg(a, b):
        return np.linalg.norm(a - b, axis=-1)

    leg = 0.5 * (
        seg(joints[:, _j("right_hip")], joints[:, _j("right_knee")])
        + seg(joints[:, _j("right_knee")], joints[:, _j("right_ankle")])
        + seg(joints[:, _j("left_hip")], joints[:, _j("left_knee")])
        + seg(joints[:, _j("left_knee")], joints[:, _j("left_ankle")])
    )
    mid_hip = 0.5 * (joints[:, _j("right_hip")] + joints[:, _j("left_hip")])
    torso = seg(mid_hip, joints[:, _j("neck")])
    neck = seg(joints[:, _j("neck")], head)
    return float(np.median(leg) + np.median(torso) + np.median(neck))
