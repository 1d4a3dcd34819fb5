import os

import numpy as np
import pytest
import torch
import torch.multiprocessing as mp

from motionscribe.synthetic import synthetic_motion
from motionscribe.models import config_path
from motionscribe.models.vq import EMAQuantizer, VQConfig, build_tokenizer
from motionscribe.models.vq.joint2d import check_groups

TINY = ["vq_conv1d_tiny", "vq_conv2d_tiny", "vq_joint2d_c6_tiny", "vq_joint2d_c18_tiny"]


def tiny(name):
    torch.manual_seed(0)
    return build_tokenizer(VQConfig.load(config_path(name)))


@pytest.mark.parametrize("name", TINY)
def test_encode_decode_shapes(name):
    vq = tiny(name).eval()
    motion = torch.randn(2, 12, 18, 2)
    tokens = vq.encode(motion)
    columns = len(vq.config.joint_groups) if vq.config.kind == "joint2d" else 1
    assert tokens.shape == ((2, 3) if columns == 1 else (2, 3, columns))
    assert tokens.dtype == torch.long and 0 <= int(tokens.min()) and int(tokens.max()) < vq.config.codebook_size
    assert vq.decode(tokens).shape == (2, 12, 18, 2)
    with pytest.raises(ValueError):
        vq.encode(torch.randn(2, 10, 18, 2))  # T not a multiple of 4


@pytest.mark.parametrize("name", TINY)
def test_forward_returns_losses_and_stats(name):
    vq = tiny(name).train()
    out = vq(torch.from_numpy(synthetic_motion(16, 0, batch=2)))
    for key in ("loss", "recon_loss", "velocity_loss", "commit_loss", "perplexity", "usage"):
        assert out[key].dim() == 0 and torch.isfinite(out[key])
    assert out["recon"].shape == (2, 16, 18, 2)
    out["loss"].backward()
    assert all(p.grad is not None for p in vq.parameters())


def test_normalisation_is_inside_the_model():
    vq = tiny("vq_conv2d_tiny").eval()
    tokens = torch.randint(0, 32, (1, 4))
    before = vq.decode(tokens)
    mean = torch.randn(18, 2)
    vq.set_normalisation(mean, torch.ones(18, 2))
    torch.testing.assert_close(vq.decode(tokens) - before, mean.expand_as(before), atol=1e-5, rtol=0)
    assert {"mean", "std"} <= set(vq.state_dict())
    # encoding a shifted motion with a shifted mean gives the same tokens
    motion = torch.randn(1, 8, 18, 2)
    vq.set_normalisation(torch.zeros(18, 2), torch.ones(18, 2))
    tokens = vq.encode(motion)
    vq.set_normalisation(mean, torch.ones(18, 2))
    assert torch.equal(vq.encode(motion + mean), tokens)


def test_training_reduces_reconstruction_loss():
    vq = tiny("vq_conv1d_tiny").train()
    data = torch.from_numpy(synthetic_motion(32, 1, batch=4))
    vq.set_normalisation(data.mean((0, 1)), data.std((0, 1)))
    opt = torch.optim.Adam(vq.parameters(), lr=3e-3)
    losses = []
    for _ in range(40):
        out = vq(data)
        opt.zero_grad()
        out["loss"].backward()
        opt.step()
        losses.append(out["recon_loss"].item())
    assert losses[-1] < 0.6 * losses[0]


def test_bad_joint_groups_are_rejected():
    check_groups([[j] for j in range(18)])
    with pytest.raises(ValueError):
        check_groups([[0, 1], [1, 2]] + [[j] for j in range(3, 18)])
    cfg = VQConfig.load(config_path("vq_joint2d_c6_tiny"))
    cfg.joint_groups = cfg.joint_groups[:-1]
    with pytest.raises(ValueError):
        build_tokenizer(cfg)


# --- quantizer ---

def test_straight_through_passes_gradients():
    q = EMAQuantizer(8, 4).train()
    z = torch.randn(32, 4, requires_grad=True)
    q(z)["quantized"].sum().backward()          # training step: codebook init + EMA update
    torch.testing.assert_close(z.grad, torch.ones_like(z))
    z.grad = None
    out = q.eval()(z)
    out["quantized"].pow(2).sum().backward()    # forward value = codes, gradient = as if identity
    torch.testing.assert_close(out["quantized"], q.dequantize(out["ids"]), atol=1e-6, rtol=0)
    torch.testing.assert_close(z.grad, 2 * out["quantized"].detach())


def test_ema_converges_to_cluster_centres():
    torch.manual_seed(0)
    centres = torch.tensor([[3.0, 0.0], [-3.0, 0.0], [0.0, 3.0], [0.0, -3.0]])
    q = EMAQuantizer(4, 2, decay=0.8, dead_after=1000).train()
    for _ in range(60):
        z = centres.repeat(64, 1) + 0.1 * torch.randn(256, 2)
        out = q(z)
    found = torch.cdist(centres, q.codebook).min(1).values
    assert found.max() < 0.2, q.codebook
    assert out["usage"].item() == 1.0
    assert abs(out["perplexity"].item() - 4.0) < 0.05
    assert out["commit_loss"].item() < 0.05


def test_dead_codes_are_reseeded_from_the_batch():
    torch.manual_seed(0)
    q = EMAQuantizer(8, 2, dead_after=3, init_from_data=False).train()
    with torch.no_grad():
        q.codebook.copy_(torch.randn(8, 2) * 0.1)
        q.codebook[7] = torch.tensor([100.0, 100.0])   # far away: never chosen
        q.ema_sum.copy_(q.codebook * q.ema_count[:, None])
    z = torch.randn(64, 2)
    for _ in range(3):
        q(z)
    assert q.codebook[7].abs().max() < 10, "unused code should have been replaced by a batch latent"
    assert (torch.cdist(q.codebook[7:], z).min() < 1e-5)
    assert int(q.steps_unused[7]) == 0


def test_eval_mode_leaves_the_codebook_alone():
    q = EMAQuantizer(8, 4).eval()
    before = q.codebook.clone()
    q(torch.randn(16, 4))
    assert torch.equal(before, q.codebook)


def test_ddp_keeps_one_codebook(tmp_path):
    import _ddp_quantizer_worker

    world = 2
    data = torch.randn(4, world, 16, 3)
    data[:, 1] += 5.0   # the ranks see different data
    port = 29500 + os.getpid() % 1000
    mp.spawn(_ddp_quantizer_worker.run, args=(world, port, data, str(tmp_path)), nprocs=world, join=True)
    a, b = (torch.load(tmp_path / f"rank{r}.pt") for r in range(world))
    torch.testing.assert_close(a, b, atol=1e-6, rtol=0)
    assert not torch.allclose(a, torch.zeros_like(a))
