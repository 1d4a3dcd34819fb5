"""Projection: front view (right side on image LEFT), y down, origin and unit, travel, resampling, yaw,
face points and their visibility."""
import numpy as np
import pytest

from motionscribe.data.bvh import bvh_to_coco3d, parse_bvh
from motionscribe.data.project import project, resample
from motionscribe.skeleton import JOINTS
from test_data_helpers import humanoid_bvh, walking_root

J = JOINTS.index


def c3_of(T=30, heading=0.0, root=None, rotations=None):
    rotations = dict(rotations or {})
    rotations.setdefault("hips", np.tile([0.0, heading, 0.0], (T, 1)))
    return bvh_to_coco3d(parse_bvh(humanoid_bvh(T, "cmu", root_pos=root, rotations=rotations)))


@pytest.mark.parametrize("heading", [0.0, 90.0, -135.0, 180.0])
def test_front_view_puts_right_side_on_image_left_whatever_the_heading(heading):
    m = project(c3_of(heading=heading)).motion
    assert m[0, J("right_shoulder"), 0] < m[0, J("left_shoulder"), 0]
    assert m[0, J("right_hip"), 0] < m[0, J("left_hip"), 0]
    assert m[0, J("right_wrist"), 0] < m[0, J("left_wrist"), 0]


def test_y_down_origin_mid_hip_unit_height():
    c3 = c3_of()
    m = project(c3).motion
    mid_hip0 = 0.5 * (m[0, J("right_hip")] + m[0, J("left_hip")])
    np.testing.assert_allclose(mid_hip0, [0, 0], atol=1e-6)
    assert m[0, J("nose"), 1] < m[0, J("neck"), 1] < 0 < m[0, J("right_ankle"), 1]
    # humanoid: legs 80 cm, mid-hip to neck 5+10+15+22 = 52 cm, neck to head 8 cm -> height 140 cm
    assert c3.height == pytest.approx(140.0, rel=1e-6)
    assert m[0, J("right_ankle"), 1] == pytest.approx(80 / 140, rel=1e-5)
    assert m[0, J("left_shoulder"), 0] == pytest.approx(18 / 140, rel=1e-5)


def test_travel_is_kept():
    T = 30
    # walking to its own left (+X for a subject facing +Z): moves to image right in a front view
    side = project(c3_of(T, root=walking_root(T, (1.0, 0.0, 0.0)))).motion
    mid = 0.5 * (side[:, J("right_hip"), 0] + side[:, J("left_hip"), 0])
    # 30 frames at 30 fps -> 20 at 20 fps; the last is source frame 28.5
    assert mid[-1] == pytest.approx(4.0 * 28.5 / 140, rel=1e-4) and np.all(np.diff(mid) > 0)
    # walking forward: toward the camera, no sideways travel
    fwd = project(c3_of(T, root=walking_root(T, (0.0, 0.0, 1.0)))).motion
    assert np.abs(fwd[:, J("neck"), 0]).max() < 1e-6


def test_resample_30_to_20_fps():
    x = np.arange(31, dtype=float)[:, None]  # 1 s at 30 fps
    y = resample(x, 30, 20)
    assert y.shape == (21, 1)
    np.testing.assert_allclose(y[:, 0], np.arange(21) * 1.5)
    m = project(c3_of(31)).motion
    assert m.shape == (21, 18, 2) and m.dtype == np.float32


def test_camera_yaw_swings_round_the_subject():
    c3 = c3_of()
    front = project(c3)
    left_view = project(c3, yaw_deg=90.0)  # camera on the subject's left side
    m = left_view.motion
    assert abs(m[0, J("right_shoulder"), 0] - m[0, J("left_shoulder"), 0]) < 1e-5  # shoulders in line
    assert m[0, J("nose"), 0] < m[0, J("neck"), 0]  # the face points to image left from there
    v = left_view.visible[0]
    assert v[J("left_ear")] == 1 and v[J("right_ear")] == 0 and v[J("right_eye")] == 0
    assert front.visible.min() == 1


def test_face_turned_away_is_not_visible():
    T = 40
    head = np.zeros((T, 3))
    head[30:, 1] = 160.0  # the head turns 160 deg for the last quarter
    p = project(c3_of(T, rotations={"head": head}))
    nose = p.visible[:, J("nose")]
    assert nose[:15].all() and not nose[-3:].any()
    assert p.visible[-1, J("right_eye")] == 0 and p.visible[-1, J("left_eye")] == 0


def test_face_points_sit_on_the_head():
    m = project(c3_of()).motion[0]
    assert m[J("right_eye"), 0] < m[J("nose"), 0] < m[J("left_eye"), 0]
    assert m[J("right_ear"), 0] < m[J("right_eye"), 0] and m[J("left_eye"), 0] < m[J("left_ear"), 0]
    assert m[J("nose"), 1] < m[J("neck"), 1]
