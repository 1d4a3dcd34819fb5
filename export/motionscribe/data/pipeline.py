"""One clip from source text to checked 2D motion: the work each build worker does."""
from __future__ import annotations

import numpy as np

from .bvh import forward_kinematics, parse_bvh
from .checks import bone_lengths_constant, clip_2d_checks, feet_point_forward
from .convert import Coco3D, from_world
from .mirror import mirror_motion
from .project import Motion2D, project
from .rigmap import RigMap, choose_rig_map


def stage_front_camera_yaw(c3: Coco3D, stage_front: np.ndarray) -> float:
    """Yaw (degrees) that turns a camera on the subject's initial front onto the stage front."""
    from .body import initial_front

    f = initial_front(c3.joints)
    s = np.asarray(stage_front, dtype=np.float64)
    s = s / np.linalg.norm(s)
    return float(np.degrees(np.arctan2(np.cross(f, s)[1], f @ s)))


def convert_bvh_text(text: str, yaws: list[float], fps: float, checks: dict, rig_maps: list[RigMap] | None = None,
                     stage_front: list[float] | None = None) -> tuple[dict[float, Motion2D], Coco3D, list[str]]:
    """Parse, FK, map to COCO-18, project at each camera yaw and run the checks.

    Returns (2D motion per yaw, 3D COCO-18, problems). ``stage_front``: aim the yaw-0 camera at this world
    direction instead of the subject's initial front."""
    bvh = parse_bvh(text)
    rig, found = choose_rig_map(bvh.skeleton.names, rig_maps)
    pos, rot = forward_kinematics(bvh)
    problems = bone_lengths_constant(pos, bvh.skeleton.parents, checks.get("bone_rel_tol", 0.02),
                                     bvh.skeleton.names)
    c3 = from_world(pos, rot, found, rig, bvh.fps)
    problems += feet_point_forward(c3.joints, c3.toes)
    # the side and upright checks run on the subject-front view, whatever camera the output uses
    front = project(c3, fps, 0.0)
    if front.motion.shape[0] < checks.get("min_frames", 8):
        problems.append(f"only {front.motion.shape[0]} frames at {fps:g} fps")
    problems += clip_2d_checks(front.motion, mirror_motion(front.motion), front_view=True,
                               max_frozen_run=checks.get("max_frozen_run", 10))
    base = stage_front_camera_yaw(c3, np.asarray(stage_front)) if stage_front is not None else 0.0
    out = {}
    for yaw in yaws:
        m2 = front if base + yaw == 0.0 else project(c3, fps, base + yaw)
        m2.yaw_deg = yaw
        out[yaw] = m2
        if m2 is not front:
            problems += [f"yaw {yaw:g}: {p}" for p in clip_2d_checks(m2.motion, front_view=False)]
    return out, c3, problems
