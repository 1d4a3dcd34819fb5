"""From a rig's world joints to COCO-18 in 3D (canonical world: right-handed, Y up, source units)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..skeleton import JOINTS
from .body import body_frame, body_height, up_to_y
from .coco import BODY_JOINTS, FACE_JOINTS
from .face import face_frame_from_positions, face_frame_from_rotation, face_points
from .rigmap import RigMap


@dataclass
class Coco3D:
    joints: np.ndarray  # float64 [T, 18, 3]
    face_frame: np.ndarray  # float64 [T, 3, 3], columns forward, up, right of the head
    height: float  # body size in source units (see body.body_height)
    fps: float
    rig: str = ""
    toes: np.ndarray | None = None  # [T, 2, 3] right and left toe, where the rig has them


def from_world(
    world_pos: np.ndarray,
    world_rot: np.ndarray | None,
    found: dict[str, int],
    rig: RigMap,
    fps: float,
) -> Coco3D:
    """Map a rig's world joints [T, J, 3] (and world rotations [T, J, 3, 3], if known) to COCO-18."""
    a = up_to_y(rig.up)
    pos = world_pos @ a.T
    T = pos.shape[0]
    joints = np.zeros((T, len(JOINTS), 3))
    for name in BODY_JOINTS:
        joints[:, JOINTS.index(name)] = pos[:, found[name]]
    head = pos[:, found["head"]]
    torso = body_frame(joints)
    height = body_height(joints, head)
    if world_rot is not None:
        frame = face_frame_from_rotation(a @ world_rot[:, found["head"]], torso)
    else:
        frame = face_frame_from_positions(joints[:, JOINTS.index("neck")], head, torso)
    placed = face_points(head, frame, height, rig.face_offsets)
    for name in FACE_JOINTS:
        joints[:, JOINTS.index(name)] = pos[:, found[name]] if name in found else placed[name]
    toes = np.stack([pos[:, found["right_toe"]], pos[:, found["left_toe"]]], 1) \
        if "right_toe" in found and "left_toe" in found else None
    return Coco3D(joints=joints, face_frame=frame, height=height, fps=fps, rig=rig.name, toes=toes)
