"""Synthetic motion the data tests write for themselves (never copied from a dataset): a small humanoid
BVH in any of the supported rigs' names, and SMPL-22 joint arrays like HumanML3D's new_joints."""
from __future__ import annotations

import numpy as np

# generic joint -> (parent, offset) for a humanoid facing +Z, Y up, its right side toward -X (cm)
HUMANOID = [
    ("hips", None, (0, 0, 0)),
    ("spine", "hips", (0, 10, 0)),
    ("chest", "spine", (0, 15, 0)),
    ("neck", "chest", (0, 22, 0)),
    ("head", "neck", (0, 8, 0)),
    ("r_arm", "chest", (-18, 18, 0)),
    ("r_forearm", "r_arm", (0, -28, 0)),
    ("r_hand", "r_forearm", (0, -25, 0)),
    ("l_arm", "chest", (18, 18, 0)),
    ("l_forearm", "l_arm", (0, -28, 0)),
    ("l_hand", "l_forearm", (0, -25, 0)),
    ("r_upleg", "hips", (-9, -5, 0)),
    ("r_leg", "r_upleg", (0, -40, 0)),
    ("r_foot", "r_leg", (0, -40, 0)),
    ("l_upleg", "hips", (9, -5, 0)),
    ("l_leg", "l_upleg", (0, -40, 0)),
    ("l_foot", "l_leg", (0, -40, 0)),
]
ENDS = {"head": (0, 15, 0), "r_hand": (0, -8, 0), "l_hand": (0, -8, 0), "r_foot": (0, -5, 12), "l_foot": (0, -5, 12)}

RIG_NAMES = {
    "bandai": {"hips": "Hips", "spine": "Spine", "chest": "Chest", "neck": "Neck", "head": "Head",
               "r_arm": "UpperArm_R", "r_forearm": "LowerArm_R", "r_hand": "Hand_R",
               "l_arm": "UpperArm_L", "l_forearm": "LowerArm_L", "l_hand": "Hand_L",
               "r_upleg": "UpperLeg_R", "r_leg": "LowerLeg_R", "r_foot": "Foot_R",
               "l_upleg": "UpperLeg_L", "l_leg": "LowerLeg_L", "l_foot": "Foot_L"},
    "cmu": {"hips": "Hips", "spine": "Spine", "chest": "Spine1", "neck": "Neck", "head": "Head",
            "r_arm": "RightArm", "r_forearm": "RightForeArm", "r_hand": "RightHand",
            "l_arm": "LeftArm", "l_forearm": "LeftForeArm", "l_hand": "LeftHand",
            "r_upleg": "RightUpLeg", "r_leg": "RightLeg", "r_foot": "RightFoot",
            "l_upleg": "LeftUpLeg", "l_leg": "LeftLeg", "l_foot": "LeftFoot"},
}
RIG_NAMES["mixamo"] = {k: "mixamorig:" + v for k, v in RIG_NAMES["cmu"].items()}


def humanoid_bvh(frames: int = 30, rig: str = "cmu", names: dict | None = None, order: str = "ZXY",
                 root_pos=None, rotations: dict | None = None, frame_time: float = 1 / 30) -> str:
    """BVH text. ``root_pos``: [T, 3] hips positions (default standing at y=90). ``rotations``: generic joint
    -> [T, 3] Euler degrees about (X, Y, Z); they are written in ``order``. Every joint gets rotation
    channels; the root also gets positions."""
    names = names or RIG_NAMES[rig]
    rotations = rotations or {}
    root_pos = np.tile([0.0, 90.0, 0.0], (frames, 1)) if root_pos is None else np.asarray(root_pos, float)
    children: dict[str, list[str]] = {}
    for j, p, _ in HUMANOID:
        children.setdefault(p, []).append(j)
    offsets = {j: o for j, _, o in HUMANOID}
    lines = ["HIERARCHY"]
    cols: list[np.ndarray] = []
    rot_chans = " ".join(f"{a}rotation" for a in order)

    def emit(j: str, depth: int):
        pad = "\t" * depth
        kind = "ROOT" if depth == 0 else "JOINT"
        lines.append(f"{pad}{kind} {names[j]}")
        lines.append(pad + "{")
        o = offsets[j]
        lines.append(f"{pad}\tOFFSET {o[0]:.4f} {o[1]:.4f} {o[2]:.4f}")
        if depth == 0:
            lines.append(f"{pad}\tCHANNELS 6 Xposition Yposition Zposition {rot_chans}")
            cols.extend(root_pos.T)
        else:
            lines.append(f"{pad}\tCHANNELS 3 {rot_chans}")
        r = np.asarray(rotations.get(j, np.zeros((frames, 3))), float)
        cols.extend(r[:, "XYZ".index(a)] for a in order)
        for c in children.get(j, []):
            emit(c, depth + 1)
        if j in ENDS:
            e = ENDS[j]
            lines.extend([f"{pad}\tEnd Site", pad + "\t{", f"{pad}\t\tOFFSET {e[0]} {e[1]} {e[2]}", pad + "\t}"])
        lines.append(pad + "}")

    emit("hips", 0)
    lines += ["MOTION", f"Frames: {frames}", f"Frame Time: {frame_time:.7f}"]
    data = np.stack(cols, axis=1)
    lines += [" ".join(f"{v:.5f}" for v in row) for row in data]
    return "\n".join(lines) + "\n"


def walking_root(frames: int, direction=(0.0, 0.0, 1.0), speed_cm: float = 4.0) -> np.ndarray:
    d = np.asarray(direction, float)
    return np.array([0.0, 90.0, 0.0]) + np.arange(frames)[:, None] * speed_cm * d


def swing(frames: int, amplitude: float = 30.0, period: float = 20.0) -> np.ndarray:
    """[T, 3] rotation about X swinging back and forth (a leg or arm in a walk)."""
    r = np.zeros((frames, 3))
    r[:, 0] = amplitude * np.sin(2 * np.pi * np.arange(frames) / period)
    return r


# SMPL-22 rest positions (metres), facing +Z, left side toward +X, Y up
SMPL22_REST = np.array([
    [0.0, 0.90, 0.0], [0.09, 0.85, 0.0], [-0.09, 0.85, 0.0], [0.0, 1.00, 0.0],
    [0.09, 0.47, 0.0], [-0.09, 0.47, 0.0], [0.0, 1.12, 0.0], [0.09, 0.08, 0.0],
    [-0.09, 0.08, 0.0], [0.0, 1.25, 0.0], [0.09, 0.02, 0.10], [-0.09, 0.02, 0.10],
    [0.0, 1.45, 0.0], [0.07, 1.40, 0.0], [-0.07, 1.40, 0.0], [0.0, 1.60, 0.02],
    [0.17, 1.40, 0.0], [-0.17, 1.40, 0.0], [0.20, 1.12, 0.0], [-0.20, 1.12, 0.0],
    [0.22, 0.87, 0.0], [-0.22, 0.87, 0.0],
])


def smpl22_walk(frames: int = 60, heading_deg: float = 0.0, speed: float = 0.04) -> np.ndarray:
    """[T, 22, 3] rigid SMPL skeleton walking along its facing direction, with the right arm swinging."""
    a = np.deg2rad(heading_deg)
    rot = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    out = np.zeros((frames, 22, 3))
    for t in range(frames):
        pose = SMPL22_REST.copy()
        b = np.deg2rad(40 * np.sin(2 * np.pi * t / 20))  # right arm about the shoulder's X axis
        rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
        for j in (19, 21):
            pose[j] = SMPL22_REST[17] + rx @ (SMPL22_REST[j] - SMPL22_REST[17])
        out[t] = (pose @ rot.T) + rot @ np.array([0, 0, speed * t])
    return out
