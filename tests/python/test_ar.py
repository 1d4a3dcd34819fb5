import pytest
import torch

from motionscribe.models import config_path
from motionscribe.models.ar import ARConfig, ARStep, ARTransformer, make_ar_batch
from motionscribe.models.ar.transformer import ARTextKV
from motionscribe.step_functions import write_slot


@pytest.fixture
def model():
    torch.manual_seed(0)
    cfg = ARConfig.load(config_path("ar_tiny"))
    cfg.max_tokens = 10
    return ARTransformer(cfg).eval()


def _text(batch=2, length=5):
    torch.manual_seed(1)
    states = torch.randn(batch, length, 384)
    mask = torch.ones(batch, length, dtype=torch.long)
    mask[0, 3:] = 0
    mask[-1] = 0  # an unconditional (classifier-free guidance) row
    return states, mask


def _run_cached(model, seq, states, mask, step_offset=0):
    step = ARStep(model)
    ck, cv = step.empty_cache(seq.shape[0])
    out = []
    with torch.no_grad():
        cross = ARTextKV(model)(states, mask)
        for s in range(seq.shape[1]):
            logits, new_k, new_v = step(seq[:, s:s + 1], torch.tensor([s + step_offset]), *cross, ck, cv)
            write_slot(ck, new_k, s + step_offset)
            write_slot(cv, new_v, s + step_offset)
            out.append(logits)
    return torch.stack(out, 1)


def _sequence(model, batch=2):
    cfg = model.config
    seq = torch.randint(0, cfg.codebook_size, (batch, cfg.max_tokens + 1))
    seq[:, 0] = cfg.special_tokens["begin"]
    return seq


def test_cached_steps_match_full_forward(model):
    states, mask = _text()
    seq = _sequence(model)
    with torch.no_grad():
        full = model(seq, states, mask)["logits"]
    cached = _run_cached(model, seq, states, mask)
    assert (cached - full).abs().max().item() <= 1e-5


def test_a_wrong_cache_position_is_caught(model):
    states, mask = _text()
    seq = _sequence(model)
    with torch.no_grad():
        full = model(seq, states, mask)["logits"]
    shifted = _run_cached(model, seq[:, :-1], states, mask, step_offset=1)
    assert (shifted - full[:, :-1]).abs().max().item() > 1e-3


def test_stale_cache_slots_beyond_step_are_ignored(model):
    states, mask = _text()
    step = ARStep(model)
    token = torch.full((2, 1), model.config.special_tokens["begin"])
    ck, cv = step.empty_cache(2)
    with torch.no_grad():
        cross = ARTextKV(model)(states, mask)
        a, _, _ = step(token, torch.tensor([0]), *cross, ck, cv)
        b, new_k, _ = step(token, torch.tensor([0]), *cross, torch.randn_like(ck) * 10, torch.randn_like(cv))
    torch.testing.assert_close(a, b, atol=1e-6, rtol=0)
    assert new_k.shape == ck.shape[:3] + (1,) + ck.shape[4:]


def test_masked_text_positions_do_not_matter_and_null_slot_makes_empty_mask_valid(model):
    states, mask = _text()
    seq = _sequence(model)
    changed = states.clone()
    changed[0, 3:] = 100.0
    changed[1] = -50.0
    with torch.no_grad():
        a = model(seq, states, mask)["logits"]
        b = model(seq, changed, mask)["logits"]
    assert torch.isfinite(a).all()
    torch.testing.assert_close(a, b, atol=1e-5, rtol=0)


def test_batch_building_and_loss(model):
    cfg = model.config
    inputs, targets = make_ar_batch([torch.tensor([1, 2, 3]), torch.tensor([4])], cfg)
    sp = cfg.special_tokens
    assert inputs.tolist() == [[sp["begin"], 1, 2, 3], [sp["begin"], 4, sp["pad"], sp["pad"]]]
    assert targets.tolist() == [[1, 2, 3, sp["end"]], [4, sp["end"], sp["pad"], sp["pad"]]]
    model.train()
    states, mask = _text()
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    first = None
    for _ in range(30):
        out = model(inputs, states, mask, targets=targets)
        opt.zero_grad()
        out["loss"].backward()
        opt.step()
        first = first if first is not None else out["loss"].item()
    assert out["loss"].item() < 0.3 * first and out["accuracy"].item() == 1.0
