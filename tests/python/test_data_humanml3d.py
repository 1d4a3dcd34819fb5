"""HumanML3D import on arrays the test makes: SMPL-22 mapping, camera, captions with time ranges, splits."""
import numpy as np

from motionscribe.data.dataset import MotionDataset
from motionscribe.data.humanml3d import build_humanml3d, convert_joints, parse_texts, segments
from motionscribe.skeleton import JOINTS
from test_data_helpers import smpl22_walk

J = JOINTS.index


def test_parse_texts_and_segments():
    caps = parse_texts("a man walks forward.#a/DET man/NOUN#0.0#0.0\n"
                       "he waves#he/PRON#1.0#2.5\n\nsomeone strolls#x#nan#nan\n")
    assert caps == [("a man walks forward.", 0.0, 0.0), ("he waves", 1.0, 2.5), ("someone strolls", 0.0, 0.0)]
    seg = segments(caps, 80)
    assert seg == {(0, 80): ["a man walks forward.", "someone strolls"], (20, 50): ["he waves"]}


def test_smpl_walk_projects_like_bvh():
    for heading in (0.0, 120.0):
        m2, problems = convert_joints(smpl22_walk(60, heading))
        assert problems == []
        m = m2.motion
        assert m.shape == (60, 18, 2)
        assert m[0, J("right_shoulder"), 0] < m[0, J("left_shoulder"), 0]
        assert m[0, J("nose"), 1] < m[0, J("neck"), 1] < 0 < m[0, J("right_ankle"), 1]
        assert np.abs(m[:, J("neck"), 0]).max() < 1e-4  # walks toward the camera: no sideways travel


def test_mirrored_smpl_is_caught():
    j = smpl22_walk(30)
    j[..., 0] *= -1  # a left-handed copy: left and right joints trade sides
    _, problems = convert_joints(j)
    assert any("left/right swapped" in p for p in problems)


def test_build_humanml3d(tmp_path):
    root = tmp_path / "HumanML3D"
    (root / "new_joints").mkdir(parents=True)
    (root / "texts").mkdir()
    for k in range(6):
        np.save(root / "new_joints" / f"{k:06d}.npy", smpl22_walk(60 + k, heading_deg=30.0 * k).astype(np.float32))
        (root / "texts" / f"{k:06d}.txt").write_text(
            f"a person walks forward.#a/DET#0.0#0.0\nthe person swings the right arm.#x#0.0#0.0\n"
            f"the person raises their left hand#x#0.5#2.0\n")
    np.save(root / "new_joints" / "M000000.npy", smpl22_walk(60))  # HumanML3D's own mirror: skipped
    (root / "texts" / "M000000.txt").write_text("a person walks forward.#x#0.0#0.0\n")
    np.save(root / "new_joints" / "000099.npy", np.zeros((40, 21, 3)))  # wrong shape: rejected
    (root / "texts" / "000099.txt").write_text("nothing#x#0.0#0.0\n")
    (root / "train.txt").write_text("000000\n000001\n000002\n000003\n")
    (root / "test.txt").write_text("000004\n000005\n")
    index = build_humanml3d(root, tmp_path / "out", progress=False)
    assert [r["id"] for r in index["rejected"]] == ["000099"]
    ds = MotionDataset(tmp_path / "out")
    assert len(ds) == 6 * 2 * 2  # whole clip + one segment, each with its mirror
    assert "M000000" not in {c["clip"] for c in ds.items}
    i = ds.index_of("000001")
    assert ds.captions(i) == ["a person walks forward.", "the person swings the right arm."]
    seg = ds.index_of("000001_10-40")
    assert ds.length(seg) == 30 and ds.captions(seg) == ["the person raises their left hand"]
    np.testing.assert_allclose(0.5 * (ds.motion(seg)[0, 8] + ds.motion(seg)[0, 11]), [0, 0], atol=1e-6)
    mirror = ds.index_of("000001_10-40_M")
    assert ds.captions(mirror) == ["the person raises their right hand"]
    assert {ds.meta(k)["split"] for k in range(len(ds)) if ds.meta(k)["clip"] == "000004"} == {"test"}
    assert {ds.meta(k)["split"] for k in range(len(ds)) if ds.meta(k)["clip"] == "000000"} == {"train"}
