"""The evaluator model and its training pieces on tiny synthetic inputs."""

import numpy as np
import pytest
import torch

from motionscribe.eval.evaluator import Evaluator, EvaluatorConfig, EvaluatorModel, frame_features, pad_motions, save_weights
from motionscribe.eval.train_evaluator import contrastive_loss, negative_mask, random_crop

torch.set_num_threads(1)
SMALL = EvaluatorConfig(version="test", width=32, layers=1, heads=2, embed_dim=16, text_hidden=32, max_frames=64)


def test_frame_features():
    motion = torch.zeros(1, 3, 18, 2)
    motion[0, :, :, 0] = torch.arange(3.0)[:, None]  # the whole body moves right one unit a frame
    f = frame_features(motion)[0]
    assert f.shape == (3, 74)
    assert torch.all(f[:, :36] == 0)  # root-relative pose does not change
    assert torch.equal(f[:, 36], torch.tensor([0.0, 1.0, 2.0]))  # root trajectory x
    assert torch.all(f[1:, 38::2] == 1) and torch.all(f[0, 38:] == 0)  # x velocity


def test_motion_features_ignore_padding_and_are_unit():
    torch.manual_seed(0)
    model = EvaluatorModel(SMALL).eval()
    short, long = np.random.default_rng(0).normal(size=(2, 40, 18, 2)).astype(np.float32)
    batch, lengths = pad_motions([short[:23], long], SMALL.max_frames)
    with torch.no_grad():
        together = model.motion(batch, lengths)
        alone = model.motion(*pad_motions([short[:23]], SMALL.max_frames))
    torch.testing.assert_close(together[0], alone[0], atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(together.norm(dim=-1), torch.ones(2))


def test_pad_motions_centre_crops():
    motion = np.arange(100, dtype=np.float32)[:, None, None] * np.ones((1, 18, 2), np.float32)
    batch, lengths = pad_motions([motion], 64)
    assert lengths.tolist() == [64] and batch[0, 0, 0, 0] == 18


def test_weights_round_trip_with_version_and_sha(tmp_path):
    model = EvaluatorModel(SMALL)
    sha = save_weights(model, tmp_path / "ev.safetensors")
    loaded = Evaluator(tmp_path / "ev.safetensors", sentence_encoder=object())
    assert loaded.version == "test" and loaded.sha256 == sha and len(sha) == 64
    loaded._sentence_cache["walk"] = np.ones(384, np.float32)
    features = loaded.encode_texts(["walk"])
    assert features.shape == (1, 16) and np.isclose(np.linalg.norm(features), 1.0, atol=1e-5)


def test_negative_mask_filters_same_label_caption_and_paraphrase():
    sentences = torch.nn.functional.normalize(torch.tensor([[1.0, 0, 0], [0, 1.0, 0], [0, 0.999, 0.04], [0, 0, 1.0]]), dim=-1)
    ignore = negative_mask(["a", "a", "b", "c"], torch.tensor([0, 1, 2, 3]), sentences, threshold=0.9)
    expected = torch.zeros(4, 4, dtype=torch.bool)
    expected[0, 1] = expected[1, 0] = True  # same label
    expected[1, 2] = expected[2, 1] = True  # paraphrase
    assert torch.equal(ignore, expected)


def test_contrastive_loss_prefers_aligned_pairs_and_skips_ignored():
    x = torch.nn.functional.normalize(torch.randn(8, 16, generator=torch.Generator().manual_seed(0)), dim=-1)
    none = torch.zeros(8, 8, dtype=torch.bool)
    aligned = contrastive_loss(x, x, none, 0.1)
    shuffled = contrastive_loss(x, x.roll(1, 0), none, 0.1)
    assert aligned < shuffled
    # Ignoring every negative leaves only the positive: zero loss.
    everything = ~torch.eye(8, dtype=torch.bool)
    assert contrastive_loss(x, x.roll(1, 0), everything, 0.1) == pytest.approx(0.0, abs=1e-6)


def test_random_crop_bounds():
    rng = np.random.default_rng(0)
    motion = np.zeros((300, 18, 2))
    for _ in range(20):
        crop = random_crop(motion, rng, 0.7, 256)
        assert 0.7 * 256 - 1 <= len(crop) <= 256
    assert len(random_crop(motion[:5], rng, 0.7, 256)) == 5
