import json

import numpy as np
import pytest
import torch

from motionscribe import skeleton
from motionscribe.skeleton import JOINTS, LIMBS, MIRROR, NUM_JOINTS, load_skeleton, mirror_motion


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


def test_mirror_motion_swaps_sides_and_reflects_x():
    rng = np.random.default_rng(0)
    motion = rng.normal(size=(3, 5, 18, 2)).astype(np.float32)
    out = mirror_motion(motion, centre_x=0.5)
    rw, lw = JOINTS.index("right_wrist"), JOINTS.index("left_wrist")
    np.testing.assert_allclose(out[..., lw, 0], 1.0 - motion[..., rw, 0], rtol=0, atol=1e-6)
    np.testing.assert_array_equal(out[..., lw, 1], motion[..., rw, 1])
    np.testing.assert_allclose(mirror_motion(out, centre_x=0.5), motion, atol=1e-6)
    assert np.shares_memory(out, motion) is False


def test_mirror_motion_torch_and_shape_check():
    motion = torch.randn(2, 4, 18, 2)
    np.testing.assert_allclose(mirror_motion(motion).numpy(), mirror_motion(motion.numpy()), atol=0)
    with pytest.raises(ValueError):
        mirror_motion(torch.randn(4, 17, 2))
