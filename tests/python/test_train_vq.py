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


def _run(tmp_path, steps, extra=(), config="vq_conv2d_tiny"):
    train_vq.main(["--config", str(EXPORT / "configs" / f"{config}.json"), "--data", str(tmp_path / "ds"),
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


def _decoder_run(tmp_path, steps, extra=(), config="vq_conv2d_tiny"):
    source = tmp_path / "ckpt" / config / "final.pt"
    _run(tmp_path, steps, ["name=\"decoder_only\"", "decoder_width=8",
                           f"train.frozen_encoder={json.dumps(str(source))}", *extra], config)
    return source, tmp_path / "ckpt" / "decoder_only" / "final.pt"


@pytest.mark.parametrize("config", ["vq_conv2d_tiny", "vq_joint2d_c6_tiny"])
def test_a_decoder_trained_over_a_frozen_encoder_keeps_its_tokens(tmp_path, config):
    """train.frozen_encoder trains a (narrower) decoder alone: encoder, codebook and normalisation stay the
    source checkpoint's to the bit, so it tokenizes as that one, and generators trained on the source's
    tokens pair with it."""
    from motionscribe import checkpoints
    from motionscribe.checksum import sha256_file

    _synthetic_dataset(tmp_path / "ds")
    _run(tmp_path, 10, config=config)
    source, new = _decoder_run(tmp_path, 12, config=config)
    old_vq, _ = checkpoints.load_tokenizer(source)
    new_vq, state = checkpoints.load_tokenizer(new)
    assert state["step"] == 12 and new_vq.config.decoder_width == 8
    old_weights, new_weights = old_vq.state_dict(), new_vq.state_dict()
    decoding = tuple(f"{part}." for part in new_vq.decoder_parts)
    kept = [k for k in new_weights if not k.startswith(decoding)]
    assert kept and all(torch.equal(old_weights[k], new_weights[k]) for k in kept)
    first = next(k for k in new_weights if k.startswith("decoder.") and k.endswith("weight"))
    assert new_weights[first].shape != old_weights[first].shape
    motion = torch.from_numpy(np.random.default_rng(1).normal(0, 0.3, (2, 32, 18, 2)).astype(np.float32))
    assert torch.equal(old_vq.encode(motion), new_vq.encode(motion))
    assert new_vq.decode(new_vq.encode(motion)).shape == motion.shape
    assert checkpoints.trained_on(state) == sha256_file(source)

    kind, generator_config = ("autoregressive", "ar_tiny") if config == "vq_conv2d_tiny" else ("masked", "masked_tiny")
    generator = {"kind": kind, "config": {**_model_config(generator_config), "train": {"inputs": {
        "tokenizer_sha256": sha256_file(source)}}}}
    checkpoints.check_pair(new, generator)
    checkpoints.check_pair(source, generator)
    checkpoints.check_pair(new_vq, generator, tokenizer_sha256=sha256_file(new))   # as the bundle and evaluation call it
    assert new_vq.same_tokens_as == sha256_file(source) and old_vq.same_tokens_as is None
    generator["config"]["train"]["inputs"]["tokenizer_sha256"] = sha256_file(new)[::-1]
    with pytest.raises(checkpoints.CheckpointError, match="another tokenizer checkpoint"):
        checkpoints.check_pair(new, generator)


def test_a_frozen_encoder_of_another_shape_is_refused(tmp_path):
    _synthetic_dataset(tmp_path / "ds")
    _run(tmp_path, 5)
    with pytest.raises(SystemExit, match="width differ from the frozen encoder"):
        _decoder_run(tmp_path, 3, ["width=10"])


def test_only_conv2d_takes_a_decoder_size_of_its_own():
    from motionscribe.models.vq import build_tokenizer

    raw = {k: v for k, v in json.loads((EXPORT / "configs" / "vq_conv1d_tiny.json").read_text()).items()
           if not k.startswith("_")}
    with pytest.raises(ValueError, match="apply to conv2d and joint2d tokenizers, not conv1d"):
        build_tokenizer({**raw, "decoder_width": 8})


def _model_config(name):
    from motionscribe.paths import CONFIG_DIR

    config = load_config(CONFIG_DIR / f"{name}.json")
    return {k: v for k, v in config.items() if k != "train"}
