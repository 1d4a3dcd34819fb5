"""The editing measurements (motionscribe.eval.editing) end to end on the fixture bundle, a tiny synthetic test
split and a tiny random evaluator (tiny sizes: this checks the code, not the figures), and its statistics on
hand-made motions."""
import math

import numpy as np
import pytest

from motionscribe.data.store import write_dataset
from motionscribe.eval import editing as study
from motionscribe.eval import motion_views as views
from motionscribe.eval.editing_tables import editing_markdown
from motionscribe.paths import MODELS_DIR
from motionscribe.skeleton import JOINTS

from tiny_world import swaying_clip, tiny_evaluator

CONTENTS = ["walk", "run", "wave-left-hand", "raise-up-both-hands", "bow"]
CAPTIONS = {"walk": ["a person walks forward", "someone turns left while walking"], "run": ["a person runs"],
            "wave-left-hand": ["a person waves the left hand."], "raise-up-both-hands": ["someone raises both hands"],
            "bow": ["a person bows politely"]}


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    root = tmp_path_factory.mktemp("editing_eval")
    rng = np.random.default_rng(0)
    motions, visibles, entries = {}, {}, []
    for c in range(10):
        content, frames = CONTENTS[c % len(CONTENTS)], 40 + 7 * c
        key = f"clip{c}"
        motions[key], visibles[key] = swaying_clip(rng, c, frames), np.ones((frames, 18), np.uint8)
        entries.append({"block": key, "id": key, "source_id": key, "mirror": False, "yaw": 0, "content": content,
                        "style": "normal", "dataset": 0, "split": "test" if c < 8 else "train",
                        "captions": CAPTIONS[content]})
    write_dataset(root / "ds", entries, motions, visibles, {"fps": 20, "joints": 18})
    return {"data": root / "ds", "evaluator": tiny_evaluator(root)}


def test_the_study_runs_on_the_fixture_bundle(world):
    document = study.run(MODELS_DIR / "fixtures", world["data"], world["evaluator"], locality_motions=3,
                         chain_count=2, compositions=2, log=lambda _: None)
    loc = document["locality"]
    assert loc["motions"] == 3 and 0 < loc["reach_frames"] <= len(loc["max_change_by_distance"])
    assert all(v == 0 for v in loc["max_change_by_distance"][loc["reach_frames"]:])
    assert sum(p["edits"] for p in loc["parts"].values()) == 3
    for name, p in loc["parts"].items():
        if p["edits"] and name != "torso":     # a torso edit carries the other parts along (by the contract)
            assert p["composited_outside_max"] == 0 and p["composited_outside_mean"] == 0
    seams = document["seams"]
    assert seams["seams"] == 3                                              # chains of 2 and 3 segments
    assert set(seams["variants"]) == {"chained", "no_inbetween", "naive", "naive_root_aligned"}
    for v in seams["variants"].values():
        assert 0 <= v["both_within_real_p95"] <= 1 and v["speed_max"] >= v["speed_median"] >= 0
    content = document["chained_content"]
    assert content["segments"] == 5 and 0 <= content["chained"]["top3"] <= 1
    comp = document["composition"]
    assert comp["compositions"] == 2 and comp["locomotion_contents"] == ["walk", "run"]
    assert all(e["base"] != "someone turns left while walking" for e in comp["examples"])   # no 'while' of its own
    assert set(comp["rows"]) == {"composed", "composed_whole_decode", "joined", "base_only", "part_only"}
    assert document["run"]["generations"] > 0 and document["sizes"]["chains"] == 2
    table = editing_markdown(document, "results/editing.json")
    for heading in ("### Locality", "### Seams", "### Chained content", "### Composition"):
        assert heading in table


def test_change_by_distance_counts_frames_from_the_span():
    change = np.zeros((12, 18))
    change[3, 4], change[9, 0], change[5, 1] = 0.5, 0.2, 9.0      # frame 5 is inside the span [4, 8)
    assert views.by_distance(change, 4, 8) == {1: 0.5, 2: 0.2, 3: 0.0, 4: 0.0}


def test_window_statistics_see_a_jump():
    still = np.zeros((20, 18, 2))
    jump = still.copy()
    jump[10:] += 1.0
    assert views.window_stats(still, 2, 18) == (0.0, 0.0)
    speed, accel = views.window_stats(jump, 2, 18)
    assert speed == pytest.approx(math.sqrt(2)) and accel == pytest.approx(math.sqrt(2))
    assert views.sliding_window_stats(jump, 16).shape == (5, 2)
    assert views.sliding_window_stats(jump, 30).shape == (0, 2)


def test_part_views_freeze_the_other_part():
    rng = np.random.default_rng(1)
    motion = rng.normal(size=(6, 18, 2)).astype(np.float32)
    neutral = rng.normal(size=(18, 2)).astype(np.float32)
    arms = views.arms_view(motion, neutral)
    others = [j for j in range(18) if j not in views.ARM_JOINTS]
    assert np.allclose(arms[:, others], neutral[others])                    # the body stands still
    neck = JOINTS.index("neck")
    assert np.allclose(arms[:, views.ARM_JOINTS] - arms[:, neck: neck + 1],
                       motion[:, views.ARM_JOINTS] - motion[:, neck: neck + 1], atol=1e-6)
    legs = views.legs_view(motion, neutral)
    hands = [j for pair in views.SHOULDERS.values() for j in pair]
    kept = [j for j in range(18) if j not in hands]
    assert np.array_equal(legs[:, kept], motion[:, kept])
    wrist, shoulder = JOINTS.index("left_wrist"), JOINTS.index("left_shoulder")
    assert np.allclose(legs[:, wrist] - legs[:, shoulder], neutral[wrist] - neutral[shoulder], atol=1e-6)


def test_the_committed_table_is_generated_from_the_committed_results():
    import json

    from motionscribe.paths import DOCS_RESULTS_DIR, RESULTS_DIR

    document = json.loads((RESULTS_DIR / "editing.json").read_text())
    assert (DOCS_RESULTS_DIR / "editing.md").read_text() == editing_markdown(document, "export/results/editing.json")
    assert document["sizes"] == {"locality_motions": 48, "span_tokens": 4, "chains": 60, "compositions": 72}
