import json
import math

import numpy as np
import pytest

from motionscribe import sampling
from motionscribe.goldens import GOLDEN_DIR, build_sampling_goldens
from motionscribe.sampling import Mulberry32, SamplerSettings, draw, masked_schedule

GOLDEN = json.loads((GOLDEN_DIR / "sampling.json").read_text())


def test_mulberry32_known_values():
    # reference values of the classic JS mulberry32 (seed 0)
    rng = Mulberry32(0)
    assert [rng.next_uint32() for _ in range(3)] == [1144304738, 1416247, 958946056]
    assert Mulberry32(2**32 + 5).next() == Mulberry32(5).next()  # seed is taken mod 2^32


def test_committed_goldens_are_current():
    """The golden file must be what the code produces now (otherwise the TS twin tests a stale spec)."""
    assert build_sampling_goldens() == GOLDEN


def test_temperature_zero_is_argmax_without_drawing():
    rng = Mulberry32(3)
    assert draw([0.0, 2.0, 2.0, 1.0], None, SamplerSettings(temperature=0), rng) == 1
    assert rng.state == Mulberry32(3).state


def test_top_k_and_top_p_restrict_the_support():
    logits = [0.0, 3.0, 1.0, 2.5, -1.0]
    rng = Mulberry32(11)
    seen_k = {draw(logits, None, SamplerSettings(top_k=2), rng) for _ in range(200)}
    assert seen_k == {1, 3}
    p = [math.exp(v) for v in logits]
    p = [v / sum(p) for v in p]
    assert p[1] < 0.6 < p[1] + p[3]
    seen_p = {draw(logits, None, SamplerSettings(top_p=0.6), rng) for _ in range(200)}
    assert seen_p == {1, 3}


def test_guidance_extrapolates_away_from_uncond():
    cond, uncond = [1.0, 0.0], [2.0, 0.0]
    assert sampling.guide(cond, uncond, 3.0) == [-1.0, 0.0]
    assert sampling.guide(cond, uncond, 1.0) == cond
    assert draw(cond, uncond, SamplerSettings(temperature=0, guidance_scale=3.0), Mulberry32(0)) == 1


def test_draw_frequencies_follow_softmax():
    logits = [0.0, 1.0, 2.0]
    rng = Mulberry32(5)
    counts = np.bincount([draw(logits, None, SamplerSettings(), rng) for _ in range(6000)], minlength=3)
    expected = np.exp(logits) / np.exp(logits).sum()
    np.testing.assert_allclose(counts / counts.sum(), expected, atol=0.02)


def test_masked_schedule():
    assert masked_schedule(10, 4) == [10, 9, 7, 4]
    for m, s in ((49, 10), (7, 3), (1, 1)):
        sched = masked_schedule(m, s)
        assert sched[0] == m and all(a >= b for a, b in zip(sched, sched[1:]))


def test_autoregressive_fixed_duration_never_ends_early_and_bans_specials():
    K = 4

    def step_fn(token, step):  # end is by far the likeliest, begin/pad even more
        row = np.zeros((1, K + 3), np.float32)
        row[0, K:] = [20.0, 30.0, 30.0]
        return row

    special = {"end": K, "begin": K + 1, "pad": K + 2}
    codes = sampling.generate_autoregressive(step_fn, special_tokens=special, max_tokens=8, seed=1,
                                             settings=SamplerSettings(temperature=0), n_tokens=5)
    assert len(codes) == 5 and all(0 <= c < K for c in codes)
    auto = sampling.generate_autoregressive(step_fn, special_tokens=special, max_tokens=8, seed=1,
                                            settings=SamplerSettings(temperature=0))
    assert len(auto) == 1                       # auto duration: `end` is banned before the first code
    floor = sampling.generate_autoregressive(step_fn, special_tokens=special, max_tokens=8, seed=1,
                                             settings=SamplerSettings(temperature=0), min_tokens=4)
    assert len(floor) == 4


def test_masked_decoding_fills_everything_and_keeps_kept_tokens():
    N, C, K = 6, 3, 5
    rng = np.random.default_rng(0)
    calls = []

    def model_fn(ids):
        calls.append(ids.copy())
        return rng.normal(size=(1, N, C, K)).astype(np.float32)

    kept = rng.integers(0, K, (N, C))
    editable = np.zeros((N, C), bool)
    editable[2:4] = True
    trace = []
    out = sampling.generate_masked(model_fn, n_tokens=N, columns=C, codebook_size=K,
                                   special_tokens={"mask": K, "pad": K + 1}, seed=3,
                                   settings=SamplerSettings(steps=4), kept=kept, editable=editable, trace=trace)
    assert out.shape == (N, C) and out.max() < K
    np.testing.assert_array_equal(out[~editable], kept[~editable])
    assert [len(t["masked"]) for t in trace] == masked_schedule(int(editable.sum()), 4)
    assert (calls[0][editable] == K).all() and (calls[0][~editable] == kept[~editable]).all()
    # a position fixed at one step is never re-masked later (MoMask): masked sets shrink as subsets
    for earlier, later in zip(trace, trace[1:]):
        assert set(later["masked"]) <= set(earlier["masked"])


def test_masked_needs_kept_tokens_for_inpainting():
    with pytest.raises(ValueError):
        sampling.generate_masked(lambda ids: None, n_tokens=2, columns=1, codebook_size=3,
                                 special_tokens={"mask": 3, "pad": 4}, seed=0,
                                 settings=SamplerSettings(), editable=np.array([[True], [False]]))
