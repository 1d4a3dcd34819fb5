import json

import pytest

from motionscribe import skeleton
from motionscribe.skeleton import JOINTS, LIMBS, MIRROR, NUM_JOINTS, load_skeleton


def test_contract_loads_and_is_consistent():
    assert NUM_JOINTS == 18 and len(JOINTS) == 18 and len(LIMBS) == 17
    assert len(skeleton.COLORS) >= 18
    assert all(MIRROR[MIRROR[i]] == i for i in range(18))
    assert MIRROR[JOINTS.index("right_wrist")] == JOINTS.index("left_wrist")
    assert MIRROR[JOINTS.index("nose")] == JOINTS.index("nose")


def _write(tmp_path, **changes):
    raw = json.loads(skeleton.DEFAULT_SKELETON_PATH.read_text())
    raw.update(changes)
    path = tmp_path / "skeleton.json"
    path.write_text(json.dumps(raw))
    return path


def test_bad_contracts_are_rejected(tmp_path):
    raw = json.loads(skeleton.DEFAULT_SKELETON_PATH.read_text())
    load_skeleton(_write(tmp_path))  # unchanged copy is fine
    not_involution = list(raw["mirror"])
    not_involution[2], not_involution[3] = 3, 2   # right_shoulder -> right_elbow breaks mirror[mirror[i]] == i
    with pytest.raises(ValueError, match="involution|permutation"):
        load_skeleton(_write(tmp_path, mirror=not_involution))
    with pytest.raises(ValueError, match="limbs"):
        load_skeleton(_write(tmp_path, limbs=raw["limbs"][:-1]))
    with pytest.raises(ValueError, match="joints"):
        load_skeleton(_write(tmp_path, joints=raw["joints"][:-1]))

