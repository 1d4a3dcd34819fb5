"""Deterministic motion-like data for tests, fixtures and goldens: a standing COCO-18 pose swaying its limbs."""
from __future__ import annotations

import math

import numpy as np

from .skeleton import JOINTS, MIRROR, NUM_JOINTS

FPS = 20

# A standing pose (origin mid-hip, unit standing height, y down); the subject faces the camera, so its
# right side is at negative x. Left joints are the mirror images of the right ones.
_RIGHT_SIDE = {"right_shoulder": (-0.11, -0.34), "right_elbow": (-0.15, -0.18), "right_wrist": (-0.16, -0.02),
               "right_hip": (-0.06, 0.0), "right_knee": (-0.07, 0.23), "right_ankle": (-0.07, 0.45),
               "right_eye": (-0.02, -0.46), "right_ear": (-0.045, -0.45)}
_CENTRE = {"nose": (0.0, -0.44), "neck": (0.0, -0.35)}


def standing_pose() -> np.ndarray:
    pose = np.zeros((NUM_JOINTS, 2), np.float32)
    for name, (x, y) in _CENTRE.items():
        pose[JOINTS.index(name)] = (x, y)
    for name, (x, y) in _RIGHT_SIDE.items():
        j = JOINTS.index(name)
        pose[j] = (x, y)
        pose[MIRROR[j]] = (-x, y)
    return pose


def pose_std() -> np.ndarray:
    std = np.full((NUM_JOINTS, 2), 0.05, np.float32)
    for name in ("right_wrist", "left_wrist", "right_ankle", "left_ankle"):
        std[JOINTS.index(name)] = 0.1
    return std


def synthetic_motion(frames: int, seed: int, batch: int = 1) -> np.ndarray:
    """Deterministic motion-like data: the standing pose swaying and swinging its limbs, plus noise."""
    rng = np.random.default_rng(seed)
    base = standing_pose()
    t = np.arange(frames, dtype=np.float64)[None, :, None] / FPS
    phase = rng.uniform(0, 2 * math.pi, (batch, 1, NUM_JOINTS))
    rate = rng.uniform(0.5, 2.0, (batch, 1, 1))
    swing = 0.04 * np.sin(2 * math.pi * rate * t + phase)
    motion = np.repeat(base[None, None], frames, 1).repeat(batch, 0).astype(np.float64)
    motion[..., 0] += swing
    motion[..., 1] += 0.5 * swing
    motion += rng.normal(0, 0.005, motion.shape)
    return motion.astype(np.float32)
