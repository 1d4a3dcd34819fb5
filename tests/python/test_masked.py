import pytest
import torch

from motionscribe.models import config_path
from motionscribe.models.length_estimator import LengthConfig, LengthEstimator
from motionscribe.models.mask_transformer import MaskedConfig, MaskedTransformer, random_masking


@pytest.fixture
def model():
    torch.manual_seed(0)
    return MaskedTransformer(MaskedConfig.load(config_path("masked_tiny"))).eval()


def _text(batch=2, length=4):
    torch.manual_seed(1)
    mask = torch.ones(batch, length, dtype=torch.long)
    mask[-1] = 0
    return torch.randn(batch, length, 384), mask


def test_logits_shape_and_empty_text_mask(model):
    cfg = model.config
    tokens = torch.randint(0, cfg.codebook_size + 1, (2, 7, cfg.columns))
    states, mask = _text()
    with torch.no_grad():
        logits = model(tokens, states, mask)["logits"]
    assert logits.shape == (2, 7, cfg.columns, cfg.codebook_size)
    assert torch.isfinite(logits).all()


def test_padded_time_steps_do_not_affect_real_ones(model):
    cfg = model.config
    tokens = torch.randint(0, cfg.codebook_size, (1, 9, cfg.columns))
    padded = tokens.clone()
    padded[:, 5:] = cfg.special_tokens["pad"]
    states, mask = _text(1)
    with torch.no_grad():
        short = model(tokens[:, :5], states, mask)["logits"]
        long = model(padded, states, mask)["logits"][:, :5]
    torch.testing.assert_close(short, long, atol=1e-5, rtol=0)


def test_both_axes_mix_information(model):
    """Changing one cell changes logits in its own time step (spatial) and its own column (temporal)."""
    cfg = model.config
    tokens = torch.randint(0, cfg.codebook_size, (1, 6, cfg.columns))
    other = tokens.clone()
    other[0, 2, 1] = (tokens[0, 2, 1] + 1) % cfg.codebook_size
    states, mask = _text(1)
    with torch.no_grad():
        delta = (model(tokens, states, mask)["logits"] - model(other, states, mask)["logits"]).abs().amax(-1)[0]
    assert delta[2, 4] > 1e-4 and delta[5, 1] > 1e-4 and delta[4, 4] > 1e-4


def test_random_masking_and_loss(model):
    cfg = model.config
    gen = torch.Generator().manual_seed(0)
    codes = torch.randint(0, cfg.codebook_size, (3, 8, cfg.columns), generator=gen)
    lengths = torch.tensor([8, 5, 1])
    inputs, chosen = random_masking(codes, lengths, cfg, generator=gen)
    assert (inputs[1, 5:] == cfg.special_tokens["pad"]).all() and not chosen[1, 5:].any()
    assert chosen.flatten(1).sum(1).min() >= 1
    assert (inputs[~chosen & (inputs != cfg.special_tokens["pad"])] == codes[~chosen & (inputs != cfg.special_tokens["pad"])]).all()
    states, mask = _text(3)
    out = model.train()(inputs, states, mask, targets=codes, loss_mask=chosen)
    assert out["loss"].dim() == 0 and torch.isfinite(out["loss"])
    out["loss"].backward()


def test_length_estimator():
    torch.manual_seed(0)
    est = LengthEstimator(LengthConfig.load(config_path("length_estimator_tiny")))
    emb = torch.nn.functional.normalize(torch.randn(4, 384), dim=-1)
    out = est(emb, lengths=torch.tensor([1, 10, 49, 20]))
    assert out["length_logits"].shape == (4, 49) and torch.isfinite(out["loss"])
    with pytest.raises(IndexError):
        est(emb, lengths=torch.tensor([0, 10, 50, 20]))  # lengths are 1..max_tokens
