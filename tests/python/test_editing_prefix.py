"""Autoregressive prefix generation (contracts/README.md, "Autoregressive prefix"): the sampling goldens'
prefix cases, the forced codes drawing nothing, the end ban past the prefix, and the request errors."""
import json

import numpy as np
import pytest

from motionscribe import sampling
from motionscribe.api import Bundle
from motionscribe.golden_io import GOLDEN_DIR, tensor_from_json
from motionscribe.paths import MODELS_DIR
from motionscribe.requests import RequestError
from motionscribe.sampling import Mulberry32, SamplerSettings

GOLDEN = json.loads((GOLDEN_DIR / "sampling.json").read_text())
K = 4
SPECIAL = {"end": K, "begin": K + 1, "pad": K + 2}


def _replay(case):
    table = tensor_from_json(case["logits"])
    calls = []

    def step_fn(token, step):
        calls.append([token, step])
        return table[step]

    codes = sampling.generate_autoregressive(
        step_fn, special_tokens=case["special_tokens"], max_tokens=case["max_tokens"], seed=case["seed"],
        settings=SamplerSettings(**case["settings"]), n_tokens=case["n_tokens"], min_tokens=case["min_tokens"],
        prefix=case["prefix"])
    return codes, calls


@pytest.mark.parametrize("case", GOLDEN["autoregressive_prefix"], ids=lambda c: c["name"])
def test_prefix_goldens(case):
    codes, calls = _replay(case)
    assert codes == case["codes"] and calls == case["calls"]
    k = len(case["prefix"])
    assert codes[:k] == case["prefix"] and len(codes) > k
    # the step graph sees the forced codes as its inputs, as if it had drawn them
    assert [t for t, _ in calls[1: k + 1]] == case["prefix"]


def _end_always(token, step):
    row = np.zeros((1, K + 3), np.float32)
    row[0, K] = 50.0             # `end` wins every draw it is allowed
    return row


def test_prefix_draws_nothing_and_bans_end_until_one_code_past_it():
    rng = Mulberry32(9)
    codes = sampling.generate_autoregressive(_end_always, special_tokens=SPECIAL, max_tokens=8, seed=9,
                                             settings=SamplerSettings(), prefix=[3, 2, 1], rng=rng)
    assert codes[:3] == [3, 2, 1] and len(codes) == 4
    fresh = Mulberry32(9)
    fresh.next(), fresh.next()
    assert rng.state == fresh.state          # two draws (the code after the prefix, then `end`), none for it


def test_prefix_request_errors_name_the_limit():
    settings = SamplerSettings()
    run = lambda **kw: sampling.generate_autoregressive(_end_always, special_tokens=SPECIAL, max_tokens=5, seed=0,
                                                        settings=settings, **kw)
    with pytest.raises(RequestError, match="prefix is 5 tokens long.*at most 5"):
        run(prefix=[0] * 5)
    with pytest.raises(RequestError, match=r"token count \(3\) must exceed it"):
        run(prefix=[0, 1, 2], n_tokens=3)
    with pytest.raises(RequestError, match=r"whole numbers in 0\.\.3"):
        run(prefix=[0, 4])
    with pytest.raises(RequestError, match=r"whole numbers in 0\.\.3"):
        run(prefix=[0.5])
    assert len(run(prefix=[0, 1, 2], n_tokens=4)) == 4


@pytest.fixture(scope="module")
def bundle():
    return Bundle(MODELS_DIR / "fixtures")


def test_bundle_prefix_keeps_the_codes_and_refuses_masked(bundle):
    full = bundle.generate("a person bows", generator="ar_conv2d", seed=2)
    again = bundle.generate("a person bows", generator="ar_conv2d", seed=2, prefix=full.tokens[:5, 0].tolist())
    assert again.tokens[:5, 0].tolist() == full.tokens[:5, 0].tolist() and len(again.tokens) > 5
    assert again.frames.shape == (4 * len(again.tokens), 18, 2)
    with pytest.raises(RequestError, match="prefix needs an autoregressive generator; masked_joint2d is masked"):
        bundle.generate("a person bows", generator="masked_joint2d", seed=2, prefix=[1, 2])
    with pytest.raises(RequestError, match="prefix is 49 tokens long"):
        bundle.generate("a person bows", generator="ar_conv2d", prefix=[0] * 49)


def test_generation_provenance_records_the_prefix_and_fits_the_motion_schema(bundle):
    import jsonschema

    from motionscribe.paths import REPO_ROOT

    schema = jsonschema.Draft7Validator(json.loads((REPO_ROOT / "contracts" / "motion.schema.json").read_text()))
    plain = bundle.generate("a person bows", generator="masked_joint2d", seed=3, token_count=10)
    prov = plain.provenance
    assert (prov["prompt"], prov["seed"], prov["duration"], prov["token_count"]) == ("a person bows", 3, 2.0, 10)
    assert prov["sampling"]["steps"] == 10 and "edits" not in prov
    assert bundle.generate("a person bows", generator="ar_conv2d", seed=3).provenance["duration"] == "auto"
    continued = bundle.generate("a person bows", generator="ar_conv2d", seed=5, seconds=2.4, prefix=[1, 2, 3])
    assert continued.provenance["edits"] == [{"kind": "resample_from", "start_step": 3, "token_count": 12,
                                              "prompt": "a person bows", "seed": 5}]
    assert "steps" not in continued.provenance["sampling"] and continued.provenance["duration"] == 2.4
    for motion in (plain, continued):
        document = {"format": "motionscribe.motion", "format_version": 1, "fps": motion.fps, "y_axis": "down",
                    "frames": motion.frames[:1].tolist(), "provenance": motion.provenance}
        errors = [e.message for e in schema.iter_errors(document)]
        assert not errors, errors
