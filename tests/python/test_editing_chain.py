"""Chained and composed generation through the fixture bundle (Bundle.chain): the committed editing goldens
are what the code writes now, and the contract's promises hold on them (kept columns, seam windows, seeds,
one decode of the whole map), and bad requests are refused before a model runs."""
import json

import numpy as np
import pytest

from motionscribe import editing_goldens, goldens
from motionscribe.api import Bundle
from motionscribe.editing_bundle import Segment
from motionscribe.manifest import sha256_file
from motionscribe.paths import MODELS_DIR, REPO_ROOT
from motionscribe.requests import RequestError

from closeness import assert_close_json

GOLDEN_PATH = goldens.GOLDEN_DIR / "fixture_editing.json"
GOLDEN = json.loads(GOLDEN_PATH.read_text())


@pytest.fixture(scope="module")
def bundle():
    return Bundle(MODELS_DIR / "fixtures")


def test_editing_goldens_are_current():
    assert GOLDEN["manifest_sha256"] == sha256_file(MODELS_DIR / "fixtures" / "manifest.json")
    assert_close_json(GOLDEN, editing_goldens.build_editing_goldens(MODELS_DIR / "fixtures"))


def test_goldens_cover_the_contract_cases():
    names = {c["name"] for c in GOLDEN["chains"]}
    assert {"composed_single_segment", "past_max_tokens_one_token_segments"} <= names
    long = next(c for c in GOLDEN["chains"] if c["name"] == "past_max_tokens_one_token_segments")
    assert len(long["tokens"]) > 49 and long["frame_count"] == 4 * len(long["tokens"])
    assert any(s["editable"][0] == s["editable"][1] for s in long["seams"])   # two one-token neighbours
    assert {p["name"] for p in GOLDEN["prefixes"]} == {"auto_from_a_generation", "fixed_duration", "one_code_left"}


@pytest.mark.parametrize("case", GOLDEN["chains"], ids=lambda c: c["name"])
def test_chain_keeps_what_the_contract_keeps(case):
    tokens = np.asarray(case["tokens"])
    editable = np.zeros(len(tokens), bool)
    for seam in case["seams"]:
        editable[seam["editable"][0]: seam["editable"][1]] = True
    n = len(case["segments"])
    for i, seg in enumerate(case["segments"]):
        start, end = seg["span"]
        before, after = np.asarray(seg["base_tokens"]), np.asarray(seg["tokens"])
        kept_columns = [c for c in range(tokens.shape[1]) if c not in seg["columns"]]
        assert (before[:, kept_columns] == after[:, kept_columns]).all()       # the part touches its columns only
        outside = ~editable[start:end]
        assert (tokens[start:end][outside] == after[outside]).all()            # seams touch their windows only
    seeds = [s["seed"] for s in case["seams"]]
    assert seeds == [(case["seed"] + 2 * n + j) % 2**32 for j in range(n - 1)]


def test_one_plain_segment_is_a_plain_generation(bundle):
    plain = bundle.generate("a person bows", generator="masked_joint2d", seed=11, seconds=2.0)
    chained = bundle.chain("a person bows", seed=11, seconds=2.0)
    assert np.array_equal(plain.tokens, chained.tokens) and np.array_equal(plain.frames, chained.frames)
    ar = bundle.generate("a person bows", generator="ar_conv2d", seed=4)
    assert np.array_equal(bundle.chain("a person bows", generator="ar_conv2d", seed=4).tokens, ar.tokens)


def test_each_segments_base_is_the_plain_generation_with_its_seed(bundle):
    # what the editing measurements rely on: a segment's base tokens are its caption generated alone
    motion = bundle.chain([Segment("walk", seconds=1.0), Segment("bow", seconds=1.6)], seed=2**32 - 1)
    for r in motion.segments:
        alone = bundle.generate(r.segment.base, generator="masked_joint2d", seed=r.seed, seconds=r.segment.seconds)
        assert np.array_equal(alone.tokens, r.base_tokens)
    assert [r.seed for r in motion.segments] == [2**32 - 1, 1]


def test_the_map_is_decoded_once(bundle):
    case = GOLDEN["chains"][0]
    motion = bundle.chain(case["request"]["prompt"], seed=case["seed"])
    assert np.array_equal(motion.frames, bundle.decode("joint2d", motion.tokens))
    separately = np.concatenate([bundle.decode("joint2d", motion.tokens[a:b])
                                 for a, b in (r.span for r in motion.segments)])
    assert separately.shape == motion.frames.shape and not np.array_equal(separately, motion.frames)


def test_chain_request_errors(bundle):
    with pytest.raises(RequestError, match="need a masked generator; ar_conv2d is autoregressive"):
        bundle.chain("walk, then bow", generator="ar_conv2d")
    with pytest.raises(RequestError, match="need a masked generator"):
        bundle.chain("walk while waving", generator="ar_conv2d")
    with pytest.raises(RequestError, match="at most 8 can be chained"):
        bundle.chain(", ".join(["walk"] * 9))
    with pytest.raises(RequestError, match="Unknown body part 'tail'"):
        bundle.chain([Segment("walk", "wag", ("tail",))])
    with pytest.raises(RequestError, match="Duration must be a positive number"):
        bundle.chain("walk, then bow", seconds=-1)
    with pytest.raises(RequestError, match="Type a description"):
        bundle.chain(" , then ")
    with pytest.raises(RequestError, match="Type a description"):
        bundle.chain([Segment("walk"), Segment("  ")])
    with pytest.raises(RequestError, match="Seed must be a whole number"):
        bundle.chain("walk, then bow", seed=1.5)


def test_segment_seconds_clamp_as_a_plain_request_does(bundle):
    motion = bundle.chain([Segment("walk", seconds=30.0), Segment("bow", seconds=0.4)], seed=1)
    assert [r.span for r in motion.segments] == [(0, 49), (49, 51)]
    assert motion.segments[0].clamped_from == 30.0 and motion.clamped_from == 30.0
    assert motion.frames.shape == (4 * 51, 18, 2)


def _schema_validator():
    import jsonschema

    schema = json.loads((REPO_ROOT / "contracts" / "motion.schema.json").read_text())
    return jsonschema.Draft7Validator(schema)


def test_chain_provenance_is_a_valid_motion_file_provenance(bundle):
    motion = bundle.chain("walk forward while waving the right hand, then bow", seed=2**32 - 1, seconds=1.2)
    prov = motion.provenance
    assert prov["prompt"] == "walk forward while waving the right hand, then bow"
    assert prov["generator"] == {"id": "masked_joint2d", "title": bundle.generator("masked_joint2d")["title"],
                                 "kind": "masked"}
    assert prov["duration"] == pytest.approx(2.4) and prov["token_count"] == len(motion.tokens) == 12
    assert prov["chain"]["segments"] == [
        {"prompt": "walk forward", "duration": 1.2, "seed": 2**32 - 1, "start_frame": 0, "end_frame": 24,
         "part": {"prompt": "waving the right hand", "parts": ["right arm"], "seed": 0}},
        {"prompt": "bow", "duration": 1.2, "seed": 1, "start_frame": 24, "end_frame": 48}]
    assert prov["chain"]["seams"] == [{"start_frame": 16, "end_frame": 32, "seed": 3}]   # (s + 2n + j) mod 2^32
    document = {"format": "motionscribe.motion", "format_version": 1, "fps": motion.fps, "y_axis": "down",
                "frames": motion.frames[:2].tolist(), "provenance": prov}
    errors = list(_schema_validator().iter_errors(document))
    assert not errors, [e.message for e in errors]
