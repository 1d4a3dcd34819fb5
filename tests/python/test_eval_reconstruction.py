"""Reconstruction evaluation and its tables on a tiny synthetic test split with tiny random tokenizers."""
import json

import numpy as np
import pytest
import torch

from motionscribe.checkpoints import load_tokenizer
from motionscribe.data.dataset import MotionDataset
from motionscribe.data.store import write_dataset
from motionscribe.eval import reconstruction, reconstruction_tables
from motionscribe.skeleton import JOINTS

from tiny_tokenizers import tokenizer_checkpoint


def _dataset(root, clips=4, frames=72):  # 72 = a multiple of 4: no trimming, one 64-frame window a clip
    rng = np.random.default_rng(1)
    motions, visibles, entries = {}, {}, []
    for c in range(clips):
        key = f"clip{c}"
        motions[key] = rng.normal(0, 0.3, (frames, 18, 2)).astype(np.float32)
        visibles[key] = np.ones((frames, 18), np.uint8)
        entries.append({"block": key, "id": key, "source_id": key, "mirror": False, "yaw": 0, "content": "sway",
                        "style": "normal", "dataset": 0, "captions": ["someone sways"], "split": "test"})
    write_dataset(root, entries, motions, visibles, {"fps": 20, "joints": 18})




@pytest.fixture(scope="module")
def results(tmp_path_factory):
    torch.set_num_threads(1)
    tmp = tmp_path_factory.mktemp("recon")
    _dataset(tmp / "ds")
    out = tmp / "reconstruction.json"
    reconstruction.main(["--tokenizer", f"conv2d={tokenizer_checkpoint(tmp, 'vq_conv2d_tiny', 7)}",
                         "--tokenizer", f"joint2d={tokenizer_checkpoint(tmp, 'vq_joint2d_c6_tiny', 9)}",
                         "--data", str(tmp / "ds"), "--repeats", "3", "--out", str(out)])
    return out, json.loads(out.read_text())


@pytest.fixture(scope="module")
def test_split(results):
    return MotionDataset(results[0].parent / "ds", "test")


def test_rows_hold_mpjpe_in_units_and_pixels(results):
    _, doc = results
    assert set(doc["rows"]) == {"conv2d", "joint2d"} and doc["clips"] == 4 and doc["windows"] == 4
    for row in doc["rows"].values():
        assert row["mpjpe"] > 0 and row["mpjpe_px"] == pytest.approx(row["mpjpe"] * 409.6)
        assert set(row["per_joint_mpjpe"]) == set(JOINTS)
        assert np.mean(list(row["per_joint_mpjpe"].values())) == pytest.approx(row["mpjpe"], rel=1e-5)
        assert 1 <= row["codebook_perplexity"] <= row["codebook_size"] and 0 < row["codebook_used"] <= 1
    assert doc["rows"]["conv2d"]["steps"] == 7 and doc["rows"]["joint2d"]["steps"] == 9


def test_mpjpe_matches_a_direct_computation(results, test_split):
    _, doc = results
    model, _ = load_tokenizer(doc["checkpoints"]["conv2d"])
    motions = [test_split.motion(i) for i in range(len(test_split))]
    errors = [np.linalg.norm(reconstruction.reconstruct(model, m) - m, axis=-1).mean() for m in motions]
    assert doc["rows"]["conv2d"]["mpjpe"] == pytest.approx(float(np.mean(errors)), rel=1e-5)


def test_every_model_is_measured_with_every_extractor(results):
    _, doc = results
    for extractor in ("conv2d", "joint2d"):
        assert set(doc["by_extractor"][extractor]) == {"ground truth", "conv2d", "joint2d"}
        assert doc["by_extractor"][extractor]["ground truth"]["fid"] == pytest.approx(0, abs=1e-3)


def test_tables_are_generated_from_the_file(results, tmp_path):
    path, doc = results
    md = reconstruction_tables.reconstruction_markdown(path, ablation=path, columns=path)
    assert f"{doc['rows']['conv2d']['mpjpe']:.4f}" in md and f"{doc['rows']['joint2d']['mpjpe_px']:.1f}" in md
    assert md.count(f"\n| {JOINTS[4]} |") == 1 and "Table 3" in md
    assert f"| joint2d | 6 | {doc['rows']['joint2d']['parameters'] / 1e6:.2f} M |" in md
    assert "do not edit by hand" in md.splitlines()[0]
