"""3D COCO-18 to the 2D motion tensor: front-view orthographic camera, resampling, normalisation.

Camera: orthographic, looking horizontally at the subject from the direction the subject faces in the
first frame (torso front from the shoulder and hip lines), so the subject's right side is on image LEFT,
as OpenPose sees a person facing the camera. ``yaw_deg`` swings the camera about the vertical axis
(positive: counter-clockwise seen from above, toward the subject's left side).

Normalisation (motion units): origin = mid-hip of the first output frame; unit = body height
(body.body_height: leg + mid-hip-to-neck + neck-to-head, about 0.87 of stature); x to image right, y down.
Travel across the frame is kept: nothing is re-centred per frame.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..skeleton import JOINTS
from .body import initial_front
from .convert import Coco3D
from .face import face_visibility

UP = np.array([0.0, 1.0, 0.0])


@dataclass
class Motion2D:
    motion: np.ndarray  # float32 [T, 18, 2]
    visible: np.ndarray  # uint8 [T, 18]
    fps: float
    yaw_deg: float = 0.0


def resample(x: np.ndarray, fps_in: float, fps_out: float) -> np.ndarray:
    """Linear resampling along axis 0, keeping the first frame and every output time inside the clip."""
    T = x.shape[0]
    if abs(fps_in - fps_out) < 1e-6 or T < 2:
        return x.copy()
    n = int(np.floor((T - 1) * fps_out / fps_in + 1e-3)) + 1  # "Frame Time: 0.0333333" is 30 fps
    src = np.arange(n) * (fps_in / fps_out)
    i0 = np.minimum(np.floor(src).astype(np.int64), T - 1)
    i1 = np.minimum(i0 + 1, T - 1)
    w = (src - i0).reshape((n,) + (1,) * (x.ndim - 1))
    return (1.0 - w) * x[i0] + w * x[i1]


def camera_axes(front: np.ndarray, yaw_deg: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(to_camera, image_x, image_y) unit vectors in the world for a camera facing the subject."""
    a = np.deg2rad(yaw_deg)
    c, s = np.cos(a), np.sin(a)
    rot_y = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    to_cam = rot_y @ front
    image_x = np.cross(UP, to_cam)  # subject's left for a frontal camera
    return to_cam, image_x, -UP


def project(c3: Coco3D, fps_out: float = 20.0, yaw_deg: float = 0.0) -> Motion2D:
    joints = resample(c3.joints, c3.fps, fps_out)
    frame = resample(c3.face_frame, c3.fps, fps_out)
    frame = frame / np.maximum(np.linalg.norm(frame, axis=-2, keepdims=True), 1e-9)
    to_cam, ix, iy = camera_axes(initial_front(c3.joints), yaw_deg)
    mid_hip0 = 0.5 * (joints[0, JOINTS.index("right_hip")] + joints[0, JOINTS.index("left_hip")])
    rel = (joints - mid_hip0) / c3.height
    motion = np.stack([rel @ ix, rel @ iy], axis=-1).astype(np.float32)
    visible = np.ones(motion.shape[:2], dtype=np.uint8)
    for name, vis in face_visibility(frame, to_cam).items():
        visible[:, JOINTS.index(name)] = vis
    return Motion2D(motion=motion, visible=visible, fps=fps_out, yaw_deg=yaw_deg)
