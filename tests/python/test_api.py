"""The Python API runs a bundle as the app does: the committed fixture bundle's goldens (which the browser
engine reproduces in tests/web/parity.test.ts) come out of Bundle.generate."""
import json

import numpy as np
import pytest

from motionscribe.api import Bundle, token_count_for_seconds
from motionscribe.paths import MODELS_DIR, REPO_ROOT
from motionscribe.sampling import SamplerSettings

GOLDEN = json.loads((REPO_ROOT / "tests" / "fixtures" / "golden" / "fixture_bundle.json").read_text())


@pytest.fixture(scope="module")
def bundle():
    return Bundle(MODELS_DIR / "fixtures")


@pytest.mark.parametrize("case", [g for g in GOLDEN["generations"] if "kept" not in g],
                         ids=lambda g: f"{g['generator']}-{g['seed']}")
def test_generate_gives_the_golden_tokens(bundle, case):
    motion = bundle.generate(GOLDEN["text"]["caption"], generator=case["generator"], token_count=case["n_tokens"],
                             seed=case["seed"], **case["settings"])
    assert motion.tokens.reshape(-1).tolist() == np.asarray(case["tokens"]).reshape(-1).tolist()
    assert motion.frames.shape == (4 * len(motion.tokens), 18, 2) and np.isfinite(motion.frames).all()
    assert motion.fps == bundle.manifest["motion"]["fps"] and motion.generator == case["generator"]


def test_auto_duration_ar_keeps_to_its_floor_and_seconds_become_tokens(bundle):
    gen = bundle.generator("ar_conv2d")
    text = bundle.encode_text("a person bows politely")
    floor = bundle.min_auto_tokens(gen, text, SamplerSettings.from_defaults(gen["defaults"]))
    assert floor > 1                                   # the fixture's length estimator puts little mass on 1 token
    for seed in range(4):
        assert len(bundle.generate("a person bows politely", generator="ar_conv2d", seed=seed).tokens) >= floor
    assert len(bundle.generate("a person bows", generator="masked_joint2d", seconds=2.0, seed=1).tokens) == 10
    assert token_count_for_seconds(0.01, 20, 4, 49) == 1 and token_count_for_seconds(100, 20, 4, 49) == 49


def test_unknown_generator_names_the_ones_there_are(bundle):
    with pytest.raises(ValueError, match="no generator 'nope' \\(it has ar_conv2d, masked_joint2d\\)"):
        bundle.generate("a person bows", generator="nope")


@pytest.mark.parametrize("case", GOLDEN["tokenizers"], ids=lambda t: t["id"])
def test_encode_gives_the_golden_codes_and_pads_with_the_last_frame(bundle, case):
    motion = np.asarray(case["encoder_input"]["data"], np.float32).reshape(case["encoder_input"]["shape"])[0]
    columns = bundle.tokenizer(case["id"])["columns"]
    codes = bundle.encode(case["id"], motion)
    assert codes.shape == (len(motion) // 4, columns)
    assert codes.reshape(-1).tolist() == case["encoder_tokens"]["data"]
    short = motion[:13]                              # 13 frames: padded to 16 by repeating frame 12
    padded = np.concatenate([short, np.repeat(short[-1:], 3, 0)])
    assert bundle.encode(case["id"], short).tolist() == bundle.encode(case["id"], padded).tolist()
