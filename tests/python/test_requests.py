"""Generation requests keep the browser's rules (web/engine/text.ts, duration.ts, engine.ts,
samplingSettings.ts) in the Python API, the samplers and the evaluation text encoder: each bad input is
refused with a RequestError naming the limit, before any model runs; good inputs still generate."""
import math

import numpy as np
import pytest

from motionscribe import sampling
from motionscribe.api import Bundle
from motionscribe.paths import MODELS_DIR
from motionscribe.requests import RequestError, check_sampling
from motionscribe.sampling import SamplerSettings

LONG = " ".join(["walk"] * 2000)


@pytest.fixture(scope="module")
def bundle():
    return Bundle(MODELS_DIR / "fixtures")


def test_request_error_is_a_value_error():
    assert issubclass(RequestError, ValueError)


@pytest.mark.parametrize("text", ["", "   ", "\n\t"])
@pytest.mark.parametrize("generator", ["ar_conv2d", "masked_joint2d"])
def test_blank_prompt_is_refused(bundle, text, generator):
    with pytest.raises(RequestError, match="Type a description of the motion first"):
        bundle.generate(text, generator=generator, token_count=3)
    with pytest.raises(RequestError, match="Type a description"):
        bundle.encode_text(text)


def test_prompt_over_the_text_encoders_limit_is_refused_not_cut(bundle):
    limit = bundle.manifest["text_encoder"]["max_tokens"]
    with pytest.raises(RequestError, match=rf"2002 tokens long; this model reads at most {limit} "):
        bundle.generate(LONG, token_count=3)
    at_limit = " ".join(["walk"] * (limit - 2))            # + [CLS] and [SEP]: exactly the limit
    assert bundle.encode_text(at_limit).ids.shape == (1, limit)
    with pytest.raises(RequestError, match=f"{limit + 1} tokens long; this model reads at most {limit}"):
        bundle.encode_text(at_limit + " walk")


@pytest.mark.parametrize("seconds", [0, -1, -0.5, math.inf, -math.inf, math.nan, "3", True])
def test_seconds_must_be_positive_and_finite(bundle, seconds):
    with pytest.raises(RequestError, match="positive number of seconds"):
        bundle.generate("a person waves", generator="masked_joint2d", seconds=seconds)


def test_long_and_short_seconds_clamp_as_the_browser_does_and_say_so(bundle):
    gen = bundle.generator("masked_joint2d")
    long = bundle.generate("a person waves", generator="masked_joint2d", seconds=10_000 / 20, seed=1)
    assert len(long.tokens) == gen["max_tokens"] and long.clamped_from == 500.0
    short = bundle.generate("a person waves", generator="masked_joint2d", seconds=0.01, seed=1)
    assert len(short.tokens) == 1 and short.clamped_from == 0.01
    kept = bundle.generate("a person waves", generator="masked_joint2d", seconds=2.0, seed=1)
    assert len(kept.tokens) == 10 and kept.clamped_from is None


@pytest.mark.parametrize("generator", ["ar_conv2d", "masked_joint2d"])
@pytest.mark.parametrize("count", [0, -1, 50, 2.0, True])
def test_token_count_outside_one_to_max_is_refused(bundle, generator, count):
    with pytest.raises(RequestError, match=r"Token count must be a whole number in 1\.\.49"):
        bundle.generate("a person waves", generator=generator, token_count=count)


@pytest.mark.parametrize("seed", [1.5, "7", None])
def test_seed_must_be_whole(bundle, seed):
    with pytest.raises(RequestError, match="Seed must be a whole number"):
        bundle.generate("a person waves", token_count=3, seed=seed)


BAD_SETTINGS = [
    ({"temperature": -0.1}, "Temperature must be 0 or more"),
    ({"temperature": math.nan}, "Temperature must be 0 or more"),
    ({"top_k": -1}, "Top-k must be a whole number, 0 or more"),
    ({"top_k": 2.5}, "Top-k must be a whole number, 0 or more"),
    ({"top_p": 0}, r"Top-p must be in \(0, 1\]"),
    ({"top_p": 1.5}, r"Top-p must be in \(0, 1\]"),
    ({"guidance_scale": -1}, "Guidance must be 0 or more"),
    ({"steps": 0}, "Steps must be a whole number, 1 or more"),
    ({"steps": 2.5}, "Steps must be a whole number, 1 or more"),
]


@pytest.mark.parametrize("overrides,message", BAD_SETTINGS, ids=lambda v: str(v))
def test_sampling_settings_out_of_range_are_refused(bundle, overrides, message):
    with pytest.raises(RequestError, match=message):
        check_sampling(SamplerSettings(**overrides))
    with pytest.raises(RequestError, match=message):
        bundle.generate("a person waves", generator="masked_joint2d", token_count=3, **overrides)


def test_edge_settings_are_allowed(bundle):
    check_sampling(SamplerSettings(temperature=0, top_k=0, top_p=1, guidance_scale=0, steps=1))
    motion = bundle.generate("a person waves", generator="masked_joint2d", token_count=3, seed=np.int64(4),
                             temperature=0, top_p=1.0, guidance_scale=0.0, steps=1)
    assert len(motion.tokens) == 3 and np.isfinite(motion.frames).all()


def _never(*_):
    raise AssertionError("the model ran")


@pytest.mark.parametrize("count", [0, -1, 50])
def test_samplers_refuse_token_counts_before_the_model_runs(count):
    with pytest.raises(RequestError, match=r"Token count must be a whole number in 1\.\.49"):
        sampling.generate_masked(_never, n_tokens=count, columns=1, codebook_size=3,
                                 special_tokens={"mask": 3, "pad": 4}, seed=0, settings=SamplerSettings(),
                                 max_tokens=49)
    with pytest.raises(RequestError, match=r"Token count must be a whole number in 1\.\.49"):
        sampling.generate_autoregressive(_never, special_tokens={"end": 3, "begin": 4, "pad": 5}, max_tokens=49,
                                         seed=0, settings=SamplerSettings(), n_tokens=count)


@pytest.mark.parametrize("count", [0, -1])
def test_masked_sampler_without_a_max_still_needs_one_token(count):
    with pytest.raises(RequestError, match="Token count must be a whole number 1 or more"):
        sampling.generate_masked(_never, n_tokens=count, columns=1, codebook_size=3,
                                 special_tokens={"mask": 3, "pad": 4}, seed=0, settings=SamplerSettings())


def test_samplers_refuse_settings_before_the_model_runs():
    with pytest.raises(RequestError, match="Steps must be a whole number, 1 or more"):
        sampling.generate_masked(_never, n_tokens=2, columns=1, codebook_size=3,
                                 special_tokens={"mask": 3, "pad": 4}, seed=0, settings=SamplerSettings(steps=0))
    with pytest.raises(RequestError, match=r"Top-p must be in \(0, 1\]"):
        sampling.generate_autoregressive(_never, special_tokens={"end": 3, "begin": 4, "pad": 5}, max_tokens=49,
                                         seed=0, settings=SamplerSettings(top_p=0), n_tokens=2)


def test_batched_samplers_check_counts_as_the_single_ones():
    from motionscribe.batched_sampling import check_counts

    assert check_counts(np.array([1, 49]), 49).tolist() == [1, 49]
    for bad in ([0, 3], [3, 50], [-1]):
        with pytest.raises(RequestError, match=r"Token count must be a whole number in 1\.\.49"):
            check_counts(bad, 49)
