"""The free-text bounds study (motionscribe.eval.free_text_bounds) end to end on the fixture bundle, a tiny
synthetic train split and a tiny random evaluator (tiny sizes: this checks the code, not the figures), and its
seeding on the fixture generators: what is kept or given as prefix is the clip's, code for code."""

import numpy as np
import pytest

from motionscribe.api import Bundle
from motionscribe.data.store import write_dataset
from motionscribe.eval import free_text_bounds as study
from motionscribe.paths import MODELS_DIR
from motionscribe.sampling import SamplerSettings

from tiny_world import swaying_clip, tiny_evaluator

CAPTIONS = [["a person walks forward"], ["a person runs", "someone runs fast"], ["a person bows politely"],
            ["a person waves the left hand."]]


@pytest.fixture(scope="module")
def bundle():
    return Bundle(MODELS_DIR / "fixtures")


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    root = tmp_path_factory.mktemp("free_text_bounds")
    rng = np.random.default_rng(0)
    motions, visibles, entries = {}, {}, []
    for c in range(8):
        frames = 30 + 9 * c
        key = f"clip{c}"
        motions[key] = swaying_clip(rng, c, frames)
        visibles[key] = np.ones((frames, 18), np.uint8)
        entries.append({"block": key, "id": key, "source_id": key, "mirror": False, "yaw": 0, "content": "walk",
                        "style": "normal", "dataset": 0, "split": "train" if c < 6 else "test",
                        "captions": CAPTIONS[c % len(CAPTIONS)]})
    write_dataset(root / "ds", entries, motions, visibles, {"fps": 20, "joints": 18})
    return {"data": root / "ds", "evaluator": tiny_evaluator(root)}


def test_the_study_runs_on_the_fixture_bundle(world):
    document = study.run(MODELS_DIR / "fixtures", world["data"], world["evaluator"], repeats=2, prompts_per_set=3,
                         log=lambda _: None)
    generators = document["generators"]
    assert document["retrieval"]["clips"] == 6 and document["retrieval"]["captions"] == 5
    assert len(document["rows"]) == 2 + sum(1 + len(study.seedings(g["kind"])) for g in generators.values())
    for row in document["rows"]:
        for summary in row["sets"].values():
            assert len(summary["top3"]["values"]) == 2 and 0 <= summary["top1"]["mean"] <= summary["top3"]["mean"] <= 1
        if "seeding" in row:
            assert all(0 <= v <= 1 for v in row["copied_share"].values())
    halves = [r for r in document["rows"] if r.get("seeding") in ({"keep_every": 2}, {"prefix_share": 0.5})]
    assert len(halves) == 2 and all(v >= 0.4 for r in halves for v in r["copied_share"].values())
    table = study.bounds_markdown(document, "results/free_text_bounds.json")
    assert all(row["name"] in table for row in document["rows"])


@pytest.mark.parametrize("generator, seeding", [("masked_joint2d", {"keep_every": 2}),
                                                ("masked_joint2d", {"keep_every": 0}),
                                                ("ar_conv2d", {"prefix_share": 0.5})])
def test_seeding_keeps_the_clips_codes(bundle, generator, seeding):
    gen = bundle.generator(generator)
    settings = SamplerSettings.from_defaults(gen["defaults"])
    motion = np.random.default_rng(3).normal(0, 0.3, (38, 18, 2)).astype(np.float32)
    clip = bundle.encode(gen["tokenizer"], motion)                       # 10 token steps
    codes = study.seeded_codes(bundle, gen, settings, bundle.encode_text("a person bows"), clip, seeding, seed=5)
    assert codes.shape == clip.shape
    if gen["kind"] == "masked" and seeding["keep_every"]:
        assert codes[::2].tolist() == clip[::2].tolist()
    elif gen["kind"] == "autoregressive":
        assert codes[:5].tolist() == clip[:5].tolist()
