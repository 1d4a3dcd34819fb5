"""Rig maps: Bandai, CMU and Mixamo names map to the same COCO-18 pose; missing joints are named."""
import json

import numpy as np
import pytest

from motionscribe.data.bvh import bvh_to_coco3d, parse_bvh
from motionscribe.data.rigmap import RigMapError, builtin_rig_maps, choose_rig_map, load_rig_map
from test_data_helpers import RIG_NAMES, humanoid_bvh, swing


@pytest.mark.parametrize("rig", ["bandai", "cmu", "mixamo"])
def test_each_rig_maps_to_the_same_coco_pose(rig):
    T = 12
    rots = {"r_arm": swing(T, 50), "l_leg": swing(T, 20)}
    ref = bvh_to_coco3d(parse_bvh(humanoid_bvh(T, "cmu", rotations=rots)))
    got = bvh_to_coco3d(parse_bvh(humanoid_bvh(T, rig, rotations=rots)))
    assert got.rig == rig
    np.testing.assert_allclose(got.joints, ref.joints, atol=1e-6)


def test_mixamo_namespace_variant_matches():
    names = {k: v.replace("mixamorig:", "mixamorig1:") for k, v in RIG_NAMES["mixamo"].items()}
    c3 = bvh_to_coco3d(parse_bvh(humanoid_bvh(5, names=names)))
    assert c3.rig == "mixamo"


def test_unknown_rig_lists_missing_joints():
    names = dict(RIG_NAMES["cmu"], l_forearm="LeftElbowJoint", r_hand="R_Wrist")
    with pytest.raises(RigMapError) as err:
        bvh_to_coco3d(parse_bvh(humanoid_bvh(5, names=names)))
    msg = str(err.value)
    cmu_line = next(line for line in msg.splitlines() if line.strip().startswith("cmu:"))
    assert "LeftForeArm" in cmu_line and "RightHand" in cmu_line and "LeftArm" not in cmu_line
    assert "bandai: missing" in msg and "--rig-map" in msg


def test_user_map_file(tmp_path):
    names = {k: f"jnt_{k}" for k in RIG_NAMES["cmu"]}
    spec = {"name": "studio", "up": "+y", "joints": {
        "neck": "jnt_neck", "head": "jnt_head",
        "right_shoulder": "jnt_r_arm", "right_elbow": "jnt_r_forearm", "right_wrist": "jnt_r_hand",
        "left_shoulder": "jnt_l_arm", "left_elbow": "jnt_l_forearm", "left_wrist": "jnt_l_hand",
        "right_hip": "jnt_r_upleg", "right_knee": "jnt_r_leg", "right_ankle": "jnt_r_foot",
        "left_hip": "jnt_l_upleg", "left_knee": "jnt_l_leg", "left_ankle": "jnt_l_foot"}}
    p = tmp_path / "studio.json"
    p.write_text(json.dumps(spec))
    c3 = bvh_to_coco3d(parse_bvh(humanoid_bvh(5, names=names)), [load_rig_map(p)])
    assert c3.rig == "studio"
    ref = bvh_to_coco3d(parse_bvh(humanoid_bvh(5, "cmu")))
    np.testing.assert_allclose(c3.joints, ref.joints, atol=1e-6)


def test_map_file_must_map_every_joint(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({"joints": {"neck": "Neck"}}))
    with pytest.raises(ValueError, match="does not map: .*head"):
        load_rig_map(p)


def test_index_maps_are_never_auto_selected():
    assert "smpl22" not in [m.name for m in builtin_rig_maps()]
    with pytest.raises(RigMapError):
        choose_rig_map([f"j{i}" for i in range(30)])


def test_z_up_rig_is_turned_upright(tmp_path):
    spec = json.loads(load_rig_map("cmu").source and open(load_rig_map("cmu").source).read())
    spec["up"] = "+z"
    p = tmp_path / "cmu_z.json"
    p.write_text(json.dumps(spec))
    # rotate the whole humanoid so that +Z is up: root rotation of +90 deg about X maps Y to Z
    T = 3
    text = humanoid_bvh(T, "cmu", root_pos=np.tile([0.0, 0.0, 90.0], (T, 1)), rotations={"hips": np.tile([90.0, 0, 0], (T, 1))})
    c3 = bvh_to_coco3d(parse_bvh(text), [load_rig_map(p)])
    ref = bvh_to_coco3d(parse_bvh(humanoid_bvh(T, "cmu")))
    head_above_ankle = c3.joints[0, 1, 1] - c3.joints[0, 10, 1]
    assert head_above_ankle > 0
    np.testing.assert_allclose(head_above_ankle, ref.joints[0, 1, 1] - ref.joints[0, 10, 1], atol=1e-6)
