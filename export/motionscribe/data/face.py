"""Face points (nose, eyes, ears) for rigs that have none, placed from the head joint.

The head's face frame (forward, up, right) comes from the head joint's world rotation when the rig has
rotations (BVH), calibrated once per clip: the mean rotation taking the head's local axes to the torso
frame. Rigs store joint orients differently, so the head's local axes mean nothing on their own; this
calibration assumes only that the head looks, on average over the clip, where the torso faces. Where
there are only positions (HumanML3D), the face frame is built from the neck-to-head line and the torso's
forward. Offsets are fixed [forward, up, right] vectors in that frame, scaled by body height.
"""
from __future__ import annotations

import json
from functools import lru_cache

import numpy as np

from ..paths import CONFIG_DIR
from .coco import FACE_JOINTS

FACE_CONFIG = CONFIG_DIR / "data_face.json"


@lru_cache(maxsize=1)
def face_config() -> dict:
    return json.loads(FACE_CONFIG.read_text())


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)


def nearest_rotation(m: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(m)
    d = np.sign(np.linalg.det(u @ vt))
    return u @ np.diag([1.0, 1.0, d]) @ vt


def face_frame_from_rotation(head_rot: np.ndarray, torso: np.ndarray) -> np.ndarray:
    """[T, 3, 3] face frame (columns forward, up, right) from the head's world rotation [T, 3, 3]."""
    calib = nearest_rotation(np.einsum("tji,tjk->ik", head_rot, torso) / len(head_rot))
    return head_rot @ calib


def face_frame_from_positions(neck: np.ndarray, head: np.ndarray, torso: np.ndarray) -> np.ndarray:
    """[T, 3, 3] face frame from neck and head positions [T, 3] and the torso frame."""
    up = _unit(head - neck)
    fwd = torso[..., 0]
    fwd = _unit(fwd - np.sum(fwd * up, -1, keepdims=True) * up)
    right = np.cross(fwd, up)
    return np.stack([fwd, up, right], axis=-1)


def face_points(head: np.ndarray, frame: np.ndarray, height: float, offsets: dict | None = None) -> dict[str, np.ndarray]:
    """World positions [T, 3] of each face joint."""
    offsets = offsets or face_config()["face_offsets"]
    return {
        name: head + height * np.einsum("tij,j->ti", frame, np.asarray(offsets[name], dtype=np.float64))
        for name in FACE_JOINTS
    }


def face_visibility(frame: np.ndarray, to_camera: np.ndarray, thresholds: dict | None = None) -> dict[str, np.ndarray]:
    """Per face joint a bool [T]: visible unless the face (or that side of the head) points away from the
    camera. ``to_camera``: unit vector [3] from the subject toward the camera."""
    th = thresholds or face_config()["visibility"]
    fwd = frame[..., 0] @ to_camera
    right = frame[..., 2] @ to_camera
    return {
        "nose": fwd > th["nose_forward_min"],
        "right_eye": (fwd > th["eye_forward_min"]) & (right > th["eye_side_min"]),
        "left_eye": (fwd > th["eye_forward_min"]) & (-right > th["eye_side_min"]),
        "right_ear": right > th["ear_side_min"],
        "left_ear": -right > th["ear_side_min"],
    }
