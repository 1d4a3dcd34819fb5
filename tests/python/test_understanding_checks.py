"""The free-text checks' parts: broken-skeleton check, style classifier, tables and the app's example prompts."""
import json
from pathlib import Path

import numpy as np
import pytest

from motionscribe.eval import free_text_tables
from motionscribe.eval.bones import BODY_LIMBS, BoneCheck, bone_lengths
from motionscribe.eval.style import StyleClassifier, accuracy, pose_features
from motionscribe.skeleton import JOINTS

REPO = Path(__file__).resolve().parents[2]
RESULTS = REPO / "export" / "results" / "free_text.json"


def _standing(frames: int = 10) -> np.ndarray:
    """A plausible standing body in motion units (about one body height tall), slightly swaying."""
    pose = np.zeros((18, 2))
    at = {"nose": (0, -0.45), "neck": (0, -0.33), "right_shoulder": (-0.07, -0.31), "right_elbow": (-0.14, -0.2),
          "right_wrist": (-0.15, -0.15), "left_shoulder": (0.07, -0.31), "left_elbow": (0.14, -0.2),
          "left_wrist": (0.15, -0.15), "right_hip": (-0.05, 0), "right_knee": (-0.06, 0.29), "right_ankle": (-0.05, 0.57),
          "left_hip": (0.05, 0), "left_knee": (0.06, 0.29), "left_ankle": (0.05, 0.57), "right_eye": (-0.02, -0.46),
          "left_eye": (0.02, -0.46), "right_ear": (-0.05, -0.44), "left_ear": (0.05, -0.44)}
    for name, xy in at.items():
        pose[JOINTS.index(name)] = xy
    sway = np.linspace(0, 0.02, frames)[:, None, None] * np.array([1.0, 0.0])
    return (pose[None] + sway).astype(np.float32)


def test_bone_lengths_leave_the_face_out():
    assert len(BODY_LIMBS) == 12
    lengths = bone_lengths(_standing(3))
    assert lengths.shape == (3, 12) and np.all(lengths > 0)


def test_a_stretched_arm_is_flagged_in_its_frame_only():
    body = _standing(10)
    check = BoneCheck.from_motions([body])
    assert not check.broken_frames(body).any()
    broken = body.copy()
    broken[4, JOINTS.index("right_wrist")] += (-0.6, 0.3)       # the forearm several times its length
    flags = check.broken_frames(broken)
    assert flags.tolist() == [i == 4 for i in range(10)]
    summary = check.summary([body, broken], ["walk", "kick"])
    assert summary["broken_motions"] == 0.5 and summary["broken_frames"] == pytest.approx(1 / 20)
    assert summary["by_content"]["kick"] == {"motions": 1, "frames": 10, "broken_frames": 0.1, "broken_motions": 1.0}
    assert summary["by_content"]["walk"]["broken_motions"] == 0.0


def test_style_classifier_learns_separable_styles_and_accuracy_is_balanced():
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.normal(0, 1, (40, 5)), rng.normal(3, 1, (40, 5))]).astype(np.float32)
    labels = ["tired"] * 40 + ["happy"] * 40
    clf = StyleClassifier.fit(x, labels, ["happy", "tired"], "pose", 1e-3)
    assert accuracy(clf.predict(x), labels)["accuracy"] > 0.95
    got = accuracy(["a", "a", "a", "b"], ["a", "a", "a", "a"][:3] + ["c"])
    assert got["accuracy"] == 0.75 and got["balanced_accuracy"] == 0.5 and got["by_style"] == {"a": 1.0, "c": 0.0}


def test_pose_features_describe_a_motion_of_any_length():
    features = pose_features([_standing(10), _standing(1)])
    assert features.shape == (2, 18 * 2 * 4 + 1) and np.isfinite(features).all()


@pytest.mark.skipif(not RESULTS.exists(), reason="run motionscribe.eval.free_text first")
def test_tables_render_and_the_app_examples_are_the_results_picks():
    doc = json.loads(RESULTS.read_text())
    text = free_text_tables.markdown(doc)
    for row in doc["rows"]:
        assert row["name"] in text
    assert "## Broken skeletons" in text and "(weak)" in text
    generators = [r for r in doc["rows"] if r["key"] != "retrieval"]
    assert generators and all("paraphrase_nearest_caption" in r and "style_menu_test_clips" in r for r in generators)
    assert "## Conditioning means" in text and "that caption's recorded motion" in text and "style menu, same prompts" in text
    picks = free_text_tables.example_prompts(doc)
    committed = json.loads((REPO / "web" / "app" / "examplePrompts.json").read_text())
    assert committed["prompts"] == picks["prompts"], "rerun python -m motionscribe.eval.free_text_tables"
    weak = free_text_tables.weak_contents()
    assert len(picks["prompts"]) == free_text_tables.EXAMPLES and not {p["content"] for p in picks["prompts"]} & weak
    lowest = [p["lowest_top3"] for p in picks["prompts"]]
    rows = {r["key"]: r for r in doc["rows"]}
    others = [min(rows[k]["paraphrase"]["free-text (216)"]["by_content"][c]["top3"] for k in free_text_tables.SHIPPED)
              for c in rows["ar_conv2d"]["paraphrase"]["free-text (216)"]["by_content"]
              if c not in weak and c not in {p["content"] for p in picks["prompts"]}]
    assert min(lowest) >= max(others)
