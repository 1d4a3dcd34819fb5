"""BVH parser and forward kinematics: hierarchy, channel orders, hand-computed FK, errors."""
import numpy as np
import pytest

from motionscribe.data.bvh import BvhError, bvh_to_coco3d, forward_kinematics, parse_bvh
from motionscribe.data.checks import bone_lengths_constant
from test_data_helpers import humanoid_bvh, swing

CHAIN = """HIERARCHY
ROOT A
{{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition {root_chans}
  JOINT B
  {{
    OFFSET 0 1 0
    CHANNELS 3 {b_chans}
    JOINT C
    {{
      OFFSET 1 0 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {{
        OFFSET 0 0 2
      }}
    }}
  }}
}}
MOTION
Frames: {n}
Frame Time: 0.0333333
{rows}
"""


def chain(root_chans="Zrotation Xrotation Yrotation", b_chans="Zrotation Xrotation Yrotation", rows=("0 " * 12,)):
    return CHAIN.format(root_chans=root_chans, b_chans=b_chans, n=len(rows), rows="\n".join(rows))


def test_hierarchy_and_end_sites():
    b = parse_bvh(chain())
    assert b.skeleton.names == ["A", "B", "C", "C_End"]
    assert b.skeleton.parents.tolist() == [-1, 0, 1, 2]
    assert b.skeleton.end_site.tolist() == [False, False, False, True]
    assert b.motion.shape == (1, 12)
    assert abs(b.fps - 30.0) < 1e-3


def test_fk_hand_computed_two_levels():
    # root at (1,2,3) turned 90 deg about Y; B turned 90 deg about Z.
    # B = root + Ry90 (0,1,0) = (1,3,3); C = B + Ry90 Rz90 (1,0,0) = B + Ry90 (0,1,0) = (1,4,3)
    # C_End = C + Ry90 Rz90 (0,0,2) = C + Ry90 (0,0,2) = C + (2,0,0) = (3,4,3)
    row = "1 2 3  0 0 90   90 0 0   0 0 0"  # root: pos, Z X Y; B: Z X Y; C: Z X Y
    pos, _ = forward_kinematics(parse_bvh(chain(rows=(row,))))
    np.testing.assert_allclose(pos[0], [[1, 2, 3], [1, 3, 3], [1, 4, 3], [3, 4, 3]], atol=1e-9)


@pytest.mark.parametrize("order,values,expected_c", [
    # R = Rz90 Rx90: (1,0,0) -> Rx90 -> (1,0,0) -> Rz90 -> (0,1,0): C = B + (0,1,0)
    ("Zrotation Xrotation Yrotation", "90 90 0", [0, 2, 0]),
    # R = Rx90 Rz90: (1,0,0) -> Rz90 -> (0,1,0) -> Rx90 -> (0,0,1)
    ("Xrotation Zrotation Yrotation", "90 90 0", [0, 1, 1]),
    # R = Ry90 Rx0 Rz0 written Y X Z: (1,0,0) -> (0,0,-1)
    ("Yrotation Xrotation Zrotation", "90 0 0", [0, 1, -1]),
])
def test_channel_order_is_multiplication_order(order, values, expected_c):
    row = f"0 0 0  0 0 0  {values}  0 0 0"
    pos, _ = forward_kinematics(parse_bvh(chain(b_chans=order, rows=(row,))))
    np.testing.assert_allclose(pos[0, 2], expected_c, atol=1e-9)


def test_position_channels_replace_offset():
    text = chain(rows=("5 6 7 0 0 0 0 0 0 0 0 0",))
    pos, _ = forward_kinematics(parse_bvh(text))
    np.testing.assert_allclose(pos[0, 0], [5, 6, 7])
    np.testing.assert_allclose(pos[0, 1], [5, 7, 7])


@pytest.mark.parametrize("text,msg", [
    ("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Wrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0\n", "unknown channel"),
    ("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n", "unclosed"),
    ("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0\n", "expected 2 x 3"),
    ("ROOT A\n{\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n", "HIERARCHY"),
    ("HIERARCHY\nROOT A\n{\n}\n", "no MOTION"),
])
def test_malformed_files_raise(text, msg):
    with pytest.raises(BvhError, match=msg):
        parse_bvh(text)


def test_humanoid_fk_keeps_bone_lengths():
    T = 40
    text = humanoid_bvh(T, "cmu", rotations={"r_upleg": swing(T), "l_arm": swing(T, 60), "spine": swing(T, 10)})
    b = parse_bvh(text)
    pos, rot = forward_kinematics(b)
    assert bone_lengths_constant(pos, b.skeleton.parents) == []
    np.testing.assert_allclose(np.einsum("tjik,tjil->tjkl", rot, rot), np.broadcast_to(np.eye(3), rot.shape), atol=1e-9)


def test_stretching_bone_is_caught():
    # C gets position channels (as in rigs that animate every joint) whose length drifts 10%
    text = chain(rows=tuple(f"0 0 0 0 0 0 0 0 0 {1 + 0.01 * t} 0 0 0 0 0" for t in range(11)))
    text = text.replace("CHANNELS 3 Zrotation Xrotation Yrotation\n      End",
                        "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n      End")
    b = parse_bvh(text)
    pos, _ = forward_kinematics(b)
    problems = bone_lengths_constant(pos, b.skeleton.parents, 0.02, b.skeleton.names)
    assert len(problems) == 1 and problems[0].startswith("bone C ")


def test_same_euler_numbers_in_another_order_give_another_pose():
    T = 10
    rots = {"r_arm": np.tile([30.0, 20.0, 50.0], (T, 1))}
    a = bvh_to_coco3d(parse_bvh(humanoid_bvh(T, "cmu", order="ZXY", rotations=rots)))
    b = bvh_to_coco3d(parse_bvh(humanoid_bvh(T, "cmu", order="ZXY", rotations={"r_arm": np.tile([30.0, 20.0, 50.0], (T, 1))})))
    c = bvh_to_coco3d(parse_bvh(humanoid_bvh(T, "cmu", order="XYZ", rotations=rots)))
    np.testing.assert_allclose(a.joints, b.joints)
    # the same Euler numbers in another order are another rotation: the elbow lands elsewhere
    assert np.abs(a.joints[0, 3] - c.joints[0, 3]).max() > 1.0
