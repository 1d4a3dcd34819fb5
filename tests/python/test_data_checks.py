"""The checks catch broken conversions: swapped sides, upside down, NaN, frozen frames, stretching bones."""
import numpy as np
import pytest

from motionscribe.data import checks
from motionscribe.data.bvh import bvh_to_coco3d, parse_bvh
from motionscribe.data.mirror import mirror_motion
from motionscribe.data.pipeline import convert_bvh_text
from motionscribe.data.project import project
from motionscribe.skeleton import JOINTS
from test_data_helpers import RIG_NAMES, humanoid_bvh, swing, walking_root

J = JOINTS.index
CHECKS = {"bone_rel_tol": 0.02, "max_frozen_run": 10, "min_frames": 8}


def walk_text(T=45, names=None):
    return humanoid_bvh(T, names=names or RIG_NAMES["cmu"], root_pos=walking_root(T),
                        rotations={"r_upleg": swing(T), "l_upleg": -swing(T), "r_arm": -swing(T), "l_arm": swing(T)})


def good_motion():
    return project(bvh_to_coco3d(parse_bvh(walk_text()))).motion


def test_a_good_conversion_passes_every_check():
    per_yaw, c3, problems = convert_bvh_text(walk_text(), [0.0], 20.0, CHECKS)
    assert problems == []
    assert c3.toes is not None  # the feet's End Sites stand in for toe joints
    assert checks.clip_2d_checks(per_yaw[0.0].motion, mirror_motion(per_yaw[0.0].motion)) == []


def test_swapped_left_right_names_are_caught():
    swapped = {k: v.replace("Left", "TMP").replace("Right", "Left").replace("TMP", "Right")
               for k, v in RIG_NAMES["cmu"].items()}
    _, _, problems = convert_bvh_text(walk_text(names=swapped), [0.0], 20.0, CHECKS)
    assert any("left/right swapped" in p for p in problems)


def test_x_flipped_projection_is_caught():
    m = good_motion()
    flipped = m * np.array([-1, 1], np.float32)
    assert checks.right_on_image_left(m) == []
    assert any("left/right swapped" in p for p in checks.right_on_image_left(flipped))
    with pytest.raises(checks.CheckError):
        checks.require(checks.clip_2d_checks(flipped), "clip")


def test_upside_down_is_caught():
    m = good_motion()
    assert any("not upright" in p for p in checks.upright(m * np.array([1, -1], np.float32)))


def test_nan_and_frozen_frames_are_caught():
    m = good_motion()
    bad = m.copy()
    bad[3, 4, 0] = np.nan
    assert checks.finite(bad)
    frozen = np.concatenate([m[:5], np.repeat(m[5:6], 15, axis=0), m[6:]])
    assert any("frozen" in p for p in checks.not_frozen(frozen))
    assert any("static" in p for p in checks.not_frozen(np.repeat(m[:1], 20, axis=0), max_run=100))
    assert checks.not_frozen(m) == []


def test_mirror_check_in_the_pipeline_uses_the_real_mirror():
    T = 20
    raise_right = np.zeros((T, 3))
    raise_right[:, 2] = np.linspace(0, -120, T)  # right arm out to the side (about Z)
    m = project(bvh_to_coco3d(parse_bvh(humanoid_bvh(T, "cmu", rotations={"r_arm": raise_right})))).motion
    assert m[-1, J("right_wrist"), 1] < m[-1, J("right_shoulder"), 1]  # the right hand is up
    assert m[-1, J("right_wrist"), 0] < m[-1, J("neck"), 0]  # on image left
    assert checks.mirrors(m, mirror_motion(m)) == []
    assert checks.mirrors(m, m)  # an unmirrored copy is not a mirror
