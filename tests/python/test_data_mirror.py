"""Left-right mirror of motion, captions and content labels."""
import numpy as np
import pytest

from motionscribe.data.captions import clip_captions, load_bank
from motionscribe.data.checks import mirrors
from motionscribe.data.mirror import mirror_label, mirror_motion, mirror_text, mirror_visibility
from motionscribe.skeleton import JOINTS

J = JOINTS.index


def test_mirror_motion_swaps_sides_and_negates_x():
    rng = np.random.default_rng(0)
    m = rng.normal(size=(5, 18, 2)).astype(np.float32)
    mm = mirror_motion(m)
    np.testing.assert_array_equal(mm[:, J("left_wrist"), 0], -m[:, J("right_wrist"), 0])
    np.testing.assert_array_equal(mm[:, J("left_wrist"), 1], m[:, J("right_wrist"), 1])
    np.testing.assert_array_equal(mm[:, J("nose")], m[:, J("nose")] * [-1, 1])
    np.testing.assert_array_equal(mirror_motion(mm), m)
    assert mirrors(m, mm) == []
    v = np.zeros((5, 18), np.uint8)
    v[:, J("right_ear")] = 1
    assert mirror_visibility(v)[:, J("left_ear")].all() and not mirror_visibility(v)[:, J("right_ear")].any()


def test_negating_x_without_swapping_joints_is_caught():
    m = np.zeros((3, 18, 2), np.float32)
    m[:, J("right_shoulder"), 0], m[:, J("left_shoulder"), 0] = -0.1, 0.1
    m[:, J("right_hip"), 0], m[:, J("left_hip"), 0] = -0.05, 0.05
    wrong = m * np.array([-1, 1], np.float32)
    problems = mirrors(m, wrong)
    assert any("not the mirror" in p for p in problems)
    assert any("joints were not swapped" in p for p in problems)


@pytest.mark.parametrize("text,expected", [
    ("A person waves with the left hand.", "A person waves with the right hand."),
    ("Left hand up, then the RIGHT one.", "Right hand up, then the LEFT one."),
    ("turns right, then left", "turns left, then right"),
    ("spins clockwise and then counter-clockwise", "spins counterclockwise and then clockwise"),
    ("the bright leftover light", "the bright leftover light"),
    ("walks leftward", "walks rightward"),
])
def test_mirror_text(text, expected):
    assert mirror_text(text) == expected


@pytest.mark.parametrize("label,expected", [
    ("walk-left", "walk-right"), ("walk-turn-right", "walk-turn-left"), ("wave-left-hand", "wave-right-hand"),
    ("raise-up-right-hand", "raise-up-left-hand"), ("walk", "walk"), ("raise-up-both-hands", "raise-up-both-hands"),
])
def test_mirror_label(label, expected):
    assert mirror_label(label) == expected


def test_mirrored_captions_match_the_mirrored_content():
    bank = load_bank()
    for content in bank["contents"]:
        assert mirror_label(content) in bank["contents"], f"mirror of {content} has no phrase bank"
        caps = clip_captions("c1", content, "happy", 8)
        side = "left" if "left" in content else "right" if "right" in content else None
        for c in caps:
            m = mirror_text(c)
            if side:
                other = "right" if side == "left" else "left"
                assert side in c.lower() and other in m.lower() and side not in m.lower()
            else:
                assert m == c
