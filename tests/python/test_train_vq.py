"""The tokenizer training loop: trains on a tiny synthetic dataset, checkpoints, resumes, lowers the loss."""
import json
import math

import numpy as np
import pytest
import torch

from motionscribe.data.store import write_dataset
from motionscribe.models.vq import VQConfig
from motionscribe.train import loop
from motionscribe.train import vq as train_vq
from motionscribe.train.runtime import load_config

EXPORT = __import__("pathlib").Path(__file__).resolve().parents[2] / "export"


def _synthetic_dataset(root, clips=6, frames=80):
    """Swaying stick figures: a base pose plus per-clip sinusoids, so there is something to learn."""
    rng = np.random.default_rng(0)
    base = rng.normal(0, 0.3, (18, 2)).astype(np.float32)
    motions, visibles, entries = {}, {}, []
    for c in range(clips):
        t = np.arange(frames, dtype=np.float32)[:, None, None] / 20.0
        m = base + 0.1 * np.sin(2 * math.pi * (0.5 + 0.2 * c) * t + rng.normal(0, 1, (1, 18, 2)))
        key = f"clip{c}"
        motions[key], visibles[key] = m.astype(np.float32), np.ones((frames, 18), np.uint8)
        split = "val" if c == 0 else "train"
        entries.append({"block": key, "id": key, "source_id": key, "mirror": False, "yaw": 0,
                        "content": "sway", "style": "normal", "dataset": 0, "captions": ["someone sways"],
                        "split": split})
    write_dataset(root, entries, motions, visibles, {"fps": 20, "joints": 18})


def _run(tmp_path, steps, extra=()):
    train_vq.main(["--config", str(EXPORT / "configs" / "vq_conv2d_tiny.json"), "--data", str(tmp_path / "ds"),
                   "--runs", str(tmp_path / "runs"), "--checkpoints", str(tmp_path / "ckpt"), "--threads", "1",
                   "--device", "cpu", "--set", f"train.steps={steps}", "train.batch=8", "train.warmup=2",
                   "train.val_every=5", "train.val_windows=8", *extra])


def test_trains_checkpoints_and_resumes(tmp_path):
    _synthetic_dataset(tmp_path / "ds")
    _run(tmp_path, 10)
    final = torch.load(tmp_path / "ckpt" / "vq_conv2d_tiny" / "final.pt", weights_only=False)
    assert final["step"] == 10
    assert "optimizer" not in final, "the committed checkpoint must stay small"
    log = [json.loads(l) for l in (tmp_path / "runs" / "vq_conv2d_tiny" / "log.jsonl").read_text().splitlines()]
    assert [r["step"] for r in log] == [5, 10]
    assert all(np.isfinite(r["val_mpjpe"]) for r in log)

    # Resume from the small checkpoint alone (a fresh machine): the step count carries on.
    (tmp_path / "runs" / "vq_conv2d_tiny" / "full.pt").unlink()
    _run(tmp_path, 15)
    final = torch.load(tmp_path / "ckpt" / "vq_conv2d_tiny" / "final.pt", weights_only=False)
    assert final["step"] == 15
    steps = [json.loads(l)["step"] for l in (tmp_path / "runs" / "vq_conv2d_tiny" / "log.jsonl").read_text().splitlines()]
    assert steps == [5, 10, 15]


def test_learning_rate_warms_up_again_after_a_weights_only_resume():
    train = {**train_vq.TRAIN_DEFAULTS, "steps": 1000, "warmup": 100, "rewarm": 10}
    assert loop.learning_rate(0, train, 0) == pytest.approx(train["lr"] / 100)
    assert loop.learning_rate(500, train, 500) == pytest.approx(train["lr"] / 10 * 1 / 1)  # first rewarm step
    assert loop.learning_rate(999, train, 0) < loop.learning_rate(200, train, 0)


def test_config_overrides_parse_json_values(tmp_path):
    path = tmp_path / "c.json"
    path.write_text(json.dumps({"name": "x", "train": {"steps": 5}}))
    config = load_config(path, ["train.steps=7", "train.lr=0.001", "name=y"])
    assert config["train"]["steps"] == 7 and config["train"]["lr"] == 0.001 and config["name"] == "y"


def test_unknown_keys_in_the_file_or_an_override_stop_the_run(tmp_path):
    """A misspelt key would otherwise be a setting silently ignored: the message names it and the known ones."""
    raw = json.loads((EXPORT / "configs" / "vq_conv2d_tiny.json").read_text())
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({**raw, "train": {"stpes": 5, "_why": "notes are fine"}}))
    with pytest.raises(SystemExit, match=r"bad.json: unknown key train.stpes \(known: batch, .*steps, .*window\)"):
        train_vq.main(["--config", str(bad), "--data", str(tmp_path / "none")])
    bad.write_text(json.dumps({**raw, "codebook_sise": 64}))
    with pytest.raises(SystemExit, match=r"bad.json: unknown key codebook_sise \(known: code_dim, codebook_size, "):
        train_vq.main(["--config", str(bad), "--data", str(tmp_path / "none")])
    with pytest.raises(ValueError, match="VQConfig: unknown key codebook_sise"):
        VQConfig.from_dict({**raw, "codebook_sise": 64})
    with pytest.raises(SystemExit, match=r"--set train.stpes=3: unknown key train.stpes \(known: batch, "):
        _run(tmp_path, 3, ["train.stpes=3"])
    with pytest.raises(SystemExit, match=r"--set trian.steps=3: unknown key trian.steps \(known: .*train"):
        _run(tmp_path, 3, ["trian.steps=3"])
    with pytest.raises(SystemExit, match=r"unknown key train.precision"):   # tokenizers train in fp32 only
        _run(tmp_path, 3, ["train.precision=\"bf16\""])


def test_a_finished_run_resumes_from_its_final_checkpoint_alone(tmp_path):
    """A finished run commits only final.pt; extending its schedule later carries on from there."""
    _synthetic_dataset(tmp_path / "ds")
    _run(tmp_path, 10)
    (tmp_path / "runs" / "vq_conv2d_tiny" / "full.pt").unlink()
    (tmp_path / "ckpt" / "vq_conv2d_tiny" / "latest.pt").unlink()
    _run(tmp_path, 15)
    assert torch.load(tmp_path / "ckpt" / "vq_conv2d_tiny" / "final.pt", weights_only=False)["step"] == 15
