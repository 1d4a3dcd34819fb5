"""The batched torch sampler (what the evaluation and the Python API run) holds to the contract sampler
(motionscribe.sampling, what the app runs, bit for bit with TypeScript): on the same seeds it writes the
same tokens, for both generator kinds, guided and filtered, fixed and auto duration."""
import numpy as np
import pytest
import torch

from motionscribe import batched_sampling, sampling, step_functions
from motionscribe.models.ar.transformer import ARConfig, ARStep, ARTextKV, ARTransformer
from motionscribe.models.length_estimator import LengthConfig, LengthEstimator
from motionscribe.models.mask_transformer.transformer import MaskedConfig, MaskedTransformer
from motionscribe.models import config_path
from motionscribe.sampling import Mulberry32, SamplerSettings

SEEDS = [7, 2**32 - 1, 123456789, 0, 42]
LENGTHS = [6, 3, 9, 1, 5]
TEXT_LENGTHS = [5, 3, 7, 2, 6]


def _sharpened(model, scale=4.0):
    """Random weights give near-uniform logits; a larger head gives peaked ones, as a trained model has."""
    with torch.no_grad():
        model.head.weight.mul_(scale)
    return model.eval()


@pytest.fixture(scope="module")
def text():
    g = torch.Generator().manual_seed(0)
    states = torch.randn(len(SEEDS), max(TEXT_LENGTHS), 384, generator=g)
    mask = (torch.arange(max(TEXT_LENGTHS))[None] < torch.tensor(TEXT_LENGTHS)[:, None]).long()
    states = states * mask[..., None]
    sentence = torch.nn.functional.normalize(torch.randn(len(SEEDS), 384, generator=g), dim=-1).numpy()
    return states, mask, sentence


def _row(text, i):
    states, mask, sentence = text
    n = TEXT_LENGTHS[i]
    return states[i:i + 1, :n].numpy(), mask[i:i + 1, :n].numpy(), sentence[i:i + 1]


def _estimated(estimator, sentence):
    with torch.no_grad():
        return estimator(torch.from_numpy(sentence))["length_logits"][0].numpy()


def _batched(sampler, text, duration):
    """The sampler's output for all rows, and each row's (seed, its text, fixed token count or None)."""
    n_tokens = LENGTHS if duration == "fixed" else None
    rows = [(seed, _row(text, i), None if n_tokens is None else n_tokens[i]) for i, seed in enumerate(SEEDS)]
    return sampler(*text, n_tokens, SEEDS), rows


@pytest.fixture(scope="module")
def ar():
    torch.manual_seed(1)
    return _sharpened(ARTransformer(ARConfig.load(config_path("ar_tiny"))))


@pytest.fixture(scope="module")
def masked():
    torch.manual_seed(2)
    return _sharpened(MaskedTransformer(MaskedConfig.load(config_path("masked_tiny"))))


@pytest.fixture(scope="module")
def length_estimator():
    torch.manual_seed(3)
    model = LengthEstimator(LengthConfig.load(config_path("length_estimator_tiny"))).eval()
    with torch.no_grad():
        model.net[-1].bias.copy_(torch.linspace(3, -3, model.config.max_tokens))   # short lengths likelier
    return model


AR_SETTINGS = [SamplerSettings(), SamplerSettings(guidance_scale=2.5, top_p=0.9),
               SamplerSettings(temperature=0.8, top_k=5, guidance_scale=1.5), SamplerSettings(temperature=0),
               SamplerSettings(guidance_scale=2.0, min_length_quantile=0.3)]


@pytest.mark.parametrize("settings", AR_SETTINGS, ids=str)
@pytest.mark.parametrize("duration", ["fixed", "auto"])
def test_batched_autoregressive_writes_the_contract_codes_on_the_same_seeds(ar, length_estimator, text, settings,
                                                                             duration):
    sampler = batched_sampling.ARSampler(ar, settings, length_estimator=length_estimator)
    batched, rows = _batched(sampler, text, duration)
    floors = sampler.floors(text[2], len(SEEDS))
    step = ARStep(ar)
    for i, (seed, (states, mask, sentence), n) in enumerate(rows):
        fn = step_functions.TorchAutoregressiveStep(step, ARTextKV(ar), states, mask, settings.guidance_scale != 1)
        floor = sampling.min_auto_tokens(_estimated(length_estimator, sentence), settings.min_length_quantile,
                                         ar.config.max_tokens)
        assert floor == int(floors[i])
        want = sampling.generate_autoregressive(fn, special_tokens=ar.config.special_tokens,
                                                max_tokens=ar.config.max_tokens, seed=seed, settings=settings,
                                                n_tokens=n, min_tokens=floor)
        assert batched[i].tolist() == want, f"row {i} (seed {seed})"
        assert len(want) == n if n else len(want) >= floor


MASKED_SETTINGS = [SamplerSettings(steps=4), SamplerSettings(steps=5, guidance_scale=2.0, top_k=13),
                   SamplerSettings(steps=3, temperature=0.7, top_p=0.8, guidance_scale=3.0),
                   SamplerSettings(steps=4, temperature=0)]


@pytest.mark.parametrize("settings", MASKED_SETTINGS, ids=str)
@pytest.mark.parametrize("duration", ["fixed", "auto"])
def test_batched_masked_writes_the_contract_maps_on_the_same_seeds(masked, length_estimator, text, settings,
                                                                   duration):
    sampler = batched_sampling.MaskedSampler(masked, settings, length_estimator)
    batched, rows = _batched(sampler, text, duration)
    cfg = masked.config
    for i, (seed, (states, mask, sentence), n) in enumerate(rows):
        n = n or sampling.auto_length(_estimated(length_estimator, sentence), cfg.max_tokens)
        fn = step_functions.TorchMaskedModel(masked, states, mask, settings.guidance_scale != 1)
        want = sampling.generate_masked(fn, n_tokens=n, columns=cfg.columns, codebook_size=cfg.codebook_size,
                                        special_tokens=cfg.special_tokens, seed=seed, settings=settings)
        np.testing.assert_array_equal(batched[i], want, err_msg=f"row {i} (seed {seed})")


def test_row_streams_are_the_contract_prng():
    streams = batched_sampling.RowStreams(SEEDS)
    drawing = torch.tensor([[True, False, True], [True, True, True], [False, False, False],
                            [True, True, False], [False, True, False]])
    first = streams.uniforms(drawing)
    second = streams.uniforms(torch.ones(len(SEEDS), 2, dtype=torch.bool))
    for i, seed in enumerate(SEEDS):
        rng = Mulberry32(seed)
        want = [rng.next() for _ in range(int(drawing[i].sum()) + 2)]
        got = first[i][drawing[i]].tolist() + second[i].tolist()
        assert got == want


def test_the_batched_draw_follows_the_contract_draw_for_every_filter():
    rand = np.random.default_rng(4)
    cases = [SamplerSettings(), SamplerSettings(temperature=0.5), SamplerSettings(top_k=3),
             SamplerSettings(top_p=0.6), SamplerSettings(top_k=5, top_p=0.7, temperature=1.3)]
    for settings in cases:
        logits = rand.normal(0, 2, (64, 16))
        logits[:8, 3] = float("-inf")                          # banned ids
        logits[8:16, :4] = 1.5                                  # ties at the top
        streams = batched_sampling.RowStreams(range(64))
        got = batched_sampling.draw(torch.tensor(logits)[:, None], settings,
                                    streams.uniforms(torch.ones(64, 1, dtype=torch.bool)))[:, 0]
        want = [sampling.sample(row.tolist(), settings.temperature, settings.top_k, settings.top_p, Mulberry32(seed))
                for seed, row in enumerate(logits)]
        assert got.tolist() == want, settings


def test_auto_duration_floor_bans_end_until_the_length_estimators_quantile():
    logits = [0.0] * 10
    assert sampling.min_auto_tokens(logits, 0.05, 49) == 1             # uniform over 10 lengths: 0.1 at 1
    assert sampling.min_auto_tokens(logits, 0.25, 49) == 3
    assert sampling.min_auto_tokens(logits, 0.25, 2) == 2               # never past max_tokens
    assert sampling.min_auto_tokens(logits, 0.0, 49) == 1
    assert sampling.min_auto_tokens(None, 0.5, 49) == 1
    assert sampling.auto_length([0.0, 2.0, 2.0, 1.0], 49) == 2          # most likely, lowest on ties
    assert sampling.auto_length([0.0, 2.0, 2.0, 1.0], 1) == 1
