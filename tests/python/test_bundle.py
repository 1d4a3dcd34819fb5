"""Shipped bundles from checkpoints (motionscribe.bundle), with tiny random checkpoints saved in tmp."""
import json

import numpy as np
import pytest
import torch

from motionscribe import onnx_export
from motionscribe.bundle import BundleError, build_bundle, collect_metrics, update_index
from motionscribe.checkpoints import load_tokenizer
from motionscribe.manifest import validate_bundle
from motionscribe.models import config_path
from motionscribe.models.ar.transformer import ARConfig, ARTransformer
from motionscribe.models.length_estimator import LengthConfig, LengthEstimator
from motionscribe.models.mask_transformer.transformer import MaskedConfig, MaskedTransformer
from motionscribe.models.vq import VQConfig, build_tokenizer
from motionscribe.paths import CONFIG_DIR, EXPORT_DIR, MODELS_DIR
from motionscribe.synthetic import pose_std, standing_pose, synthetic_motion

MINILM = MODELS_DIR / "minilm"


def _save(path, model, config_name, step=7):
    raw = json.loads(config_path(config_name).read_text())
    raw["train"] = {"steps": step}  # as train/vq.py saves it: the schedule rides along
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"model": model.state_dict(), "step": step, "config": raw}, path)
    return path


def _tiny_tokenizer(config_name, seed):
    torch.manual_seed(seed)
    vq = build_tokenizer(VQConfig.load(config_path(config_name)))
    vq.set_normalisation(standing_pose(), pose_std())
    vq.train()
    with torch.no_grad():  # seeds the codebook from encoder outputs, as training would
        vq(torch.from_numpy(synthetic_motion(32, seed, batch=2)))
    return vq.eval()


@pytest.fixture
def workspace(tmp_path):
    """tmp/checkpoints/... and tmp/models/{minilm -> the real MiniLM bundle, <new bundle>}."""
    ckpt = tmp_path / "checkpoints"
    _save(ckpt / "vq_conv2d_tiny" / "final.pt", _tiny_tokenizer("vq_conv2d_tiny", 1), "vq_conv2d_tiny")
    _save(ckpt / "vq_joint2d_c6_tiny" / "final.pt", _tiny_tokenizer("vq_joint2d_c6_tiny", 2), "vq_joint2d_c6_tiny")
    models = tmp_path / "models"
    models.mkdir()
    (models / "minilm").symlink_to(MINILM, target_is_directory=True)
    (models / "index.json").write_text(json.dumps(
        {"default": "fixtures", "bundles": [{"id": "fixtures", "path": "fixtures/manifest.json", "title": "F"}]}))
    config = {
        "id": "tiny", "title": "Tiny trained bundle", "default": False,
        "motion": {"fps": 20, "max_frames": 196, "min_frames": 4, "origin": "mid-hip", "unit": "body height"},
        "text_encoder": str(models / "minilm"),
        "tokenizers": [{"id": "conv2d", "checkpoint": str(ckpt / "vq_conv2d_tiny" / "final.pt")},
                       {"id": "joint2d", "checkpoint": str(ckpt / "vq_joint2d_c6_tiny" / "final.pt")}],
        "generators": [
            {"id": "ar_conv2d", "kind": "autoregressive", "title": "AR", "tokenizer": "conv2d",
             "checkpoint": str(ckpt / "ar_tiny" / "final.pt"), "defaults": {"temperature": 1.0}},
            {"id": "masked_joint2d", "kind": "masked", "title": "Masked", "tokenizer": "joint2d",
             "checkpoint": str(ckpt / "masked_tiny" / "final.pt"),
             "length_estimator": str(ckpt / "length_estimator_tiny" / "final.pt"), "defaults": {"steps": 4}}],
        "metrics": {"files": [str(tmp_path / "reconstruction.json"), str(tmp_path / "absent.json")],
                    "keys": ["mpjpe", "mpjpe_px"]},
        "provenance": {"data": "Bandai-Namco-Research-Motiondataset", "licence": "CC BY-NC 4.0",
                       "commercial_use": False, "licence_url": "https://creativecommons.org/licenses/by-nc/4.0/"},
    }
    return {"root": tmp_path, "ckpt": ckpt, "models": models, "out": models / "tiny", "config": config}


def test_tokenizers_only_bundle_is_valid_and_non_commercial(workspace):
    manifest = build_bundle(workspace["config"], workspace["out"])
    assert validate_bundle(workspace["out"]) == manifest
    assert manifest["generators"] == []
    assert [t["id"] for t in manifest["tokenizers"]] == ["conv2d", "joint2d"]
    assert manifest["tokenizers"][1]["columns"] == 6
    p = manifest["provenance"]
    assert (p["data"], p["licence"], p["commercial_use"]) == ("Bandai-Namco-Research-Motiondataset", "CC BY-NC 4.0", False)
    assert "generator ar_conv2d: left out" in p["notes"]
    notice = (workspace["out"] / "NOTICE").read_text()
    assert "NON-COMMERCIAL USE ONLY" in notice and "CC BY-NC 4.0" in notice
    assert "metrics" not in manifest  # no metrics file exists yet


def test_text_encoder_is_referenced_not_copied(workspace):
    manifest = build_bundle(workspace["config"], workspace["out"])
    text = manifest["text_encoder"]
    assert text["onnx"]["file"] == "../minilm/text_encoder.int8.onnx"
    assert text["tokenizer_dir"] == "../minilm"
    assert text["hidden_size"] == 384
    assert not list(workspace["out"].glob("*text*"))


def test_ort_decoder_matches_torch_decode(workspace):
    manifest = build_bundle(workspace["config"], workspace["out"])
    rng = np.random.default_rng(0)
    for entry, name in zip(manifest["tokenizers"], ("vq_conv2d_tiny", "vq_joint2d_c6_tiny")):
        vq, _ = load_tokenizer(workspace["ckpt"] / name / "final.pt")
        shape = (2, 5) if entry["columns"] == 1 else (2, 5, entry["columns"])
        tokens = rng.integers(0, entry["codebook_size"], shape).astype(np.int64)
        (got,) = onnx_export.session(workspace["out"] / entry["decoder"]["file"]).run(None, {"tokens": tokens})
        with torch.no_grad():
            want = vq.decode(torch.from_numpy(tokens)).numpy()
        assert got.shape == (2, 20, 18, 2)
        np.testing.assert_allclose(got, want, atol=1e-4, rtol=0)
        # and the encoder graph is this checkpoint's: torch's codes, up to near-ties between two codes
        onnx_export._check_encoder(vq, workspace["out"] / entry["encoder"]["file"], synthetic_motion(16, 5, batch=2))


def test_generators_are_exported_when_their_checkpoints_exist(workspace):
    ckpt = workspace["ckpt"]
    torch.manual_seed(3)
    _save(ckpt / "ar_tiny" / "final.pt", ARTransformer(ARConfig.load(config_path("ar_tiny"))), "ar_tiny")
    _save(ckpt / "masked_tiny" / "final.pt", MaskedTransformer(MaskedConfig.load(config_path("masked_tiny"))),
          "masked_tiny")
    _save(ckpt / "length_estimator_tiny" / "final.pt",
          LengthEstimator(LengthConfig.load(config_path("length_estimator_tiny"))), "length_estimator_tiny")
    manifest = build_bundle(workspace["config"], workspace["out"])
    ar, masked = manifest["generators"]
    assert (ar["id"], ar["kind"], ar["tokenizer"], ar["cache"]["length"]) == ("ar_conv2d", "autoregressive", "conv2d", 50)
    assert masked["length_estimator"]["file"] == "generator_masked_joint2d_length.onnx"
    assert masked["defaults"] == {"steps": 4}

    # a tokenizer-only rebuild drops the generator graphs it no longer names
    for name in ("ar_tiny", "masked_tiny", "length_estimator_tiny"):
        (ckpt / name / "final.pt").unlink()
    manifest = build_bundle(workspace["config"], workspace["out"])
    assert manifest["generators"] == [] and not list(workspace["out"].glob("generator_*"))


def test_generator_over_the_wrong_codebook_is_refused(workspace):
    cfg = json.loads(config_path("ar_tiny").read_text())
    cfg["codebook_size"] = 64
    model = ARTransformer(ARConfig.from_dict(cfg))
    path = workspace["ckpt"] / "ar_tiny" / "final.pt"
    path.parent.mkdir(parents=True)
    torch.save({"model": model.state_dict(), "step": 1, "config": cfg}, path)
    with pytest.raises(BundleError, match="codebook 64 != tokenizer conv2d's 32"):
        build_bundle(workspace["config"], workspace["out"])


def test_generator_trained_on_another_tokenizer_checkpoint_is_refused(workspace):
    """Same codebook size and columns, other codes: only the recorded sha256 tells them apart."""
    from motionscribe.manifest import sha256_file

    ckpt = workspace["ckpt"]
    path = _save(ckpt / "ar_tiny" / "final.pt", ARTransformer(ARConfig.load(config_path("ar_tiny"))), "ar_tiny")
    state = torch.load(path, weights_only=False)
    state["config"]["train"]["inputs"] = {"tokenizer_sha256": "0" * 64}
    torch.save(state, path)
    with pytest.raises(BundleError, match="generator ar_conv2d: trained on the tokens of another tokenizer"):
        build_bundle(workspace["config"], workspace["out"])
    state["config"]["train"]["inputs"] = {"tokenizer_sha256": sha256_file(ckpt / "vq_conv2d_tiny" / "final.pt")}
    torch.save(state, path)
    assert build_bundle(workspace["config"], workspace["out"])["generators"][0]["id"] == "ar_conv2d"


def test_missing_tokenizer_checkpoint_and_latest_fallback(workspace):
    final = workspace["ckpt"] / "vq_conv2d_tiny" / "final.pt"
    final.rename(final.with_name("latest.pt"))
    with pytest.raises(BundleError, match="tokenizer conv2d: no checkpoint .*--allow-latest"):
        build_bundle(workspace["config"], workspace["out"])
    manifest = build_bundle(workspace["config"], workspace["out"], allow_latest=True)
    assert "latest.pt, step 7 (latest.pt: training not finished)" in manifest["provenance"]["notes"]


def test_metrics_are_copied_from_files_that_exist(workspace):
    (workspace["root"] / "reconstruction.json").write_text(json.dumps({
        "created": "2026-01-01", "rows": {"conv2d": {"mpjpe": 0.05, "mpjpe_px": 20.48, "kind": "conv2d",
                                                     "per_joint_mpjpe": {"nose": 0.1}}}}))
    metrics = collect_metrics(workspace["config"]["metrics"])
    assert metrics["values"] == {"reconstruction.rows.conv2d.mpjpe": 0.05, "reconstruction.rows.conv2d.mpjpe_px": 20.48}
    assert "created 2026-01-01" in metrics["source"] and "absent" not in metrics["source"]
    manifest = build_bundle(workspace["config"], workspace["out"])
    assert manifest["metrics"] == metrics


def test_index_update_is_idempotent_and_keeps_the_default(workspace):
    index = workspace["models"] / "index.json"
    first = update_index(index, "tiny", "tiny/manifest.json", "Tiny", make_default=False)
    text = index.read_text()
    assert update_index(index, "tiny", "tiny/manifest.json", "Tiny", make_default=False) == first
    assert index.read_text() == text
    assert first["default"] == "fixtures"
    assert [b["id"] for b in first["bundles"]] == ["fixtures", "tiny"]
    renamed = update_index(index, "fixtures", "fixtures/manifest.json", "F2", make_default=False)
    assert [b["title"] for b in renamed["bundles"]] == ["F2", "Tiny"]  # replaced in place
    assert update_index(index, "tiny", "tiny/manifest.json", "Tiny", make_default=True)["default"] == "tiny"


def test_the_bandai_bundle_config_is_non_commercial_and_default_only_with_generators():
    config = json.loads((CONFIG_DIR / "bundle_bandai.json").read_text())
    p = config["provenance"]
    assert p["licence"] == "CC BY-NC 4.0" and p["commercial_use"] is False
    assert "Bandai-Namco-Research-Motiondataset" in p["data"]
    if config["default"]:  # the app's default bundle must be able to generate
        assert config["generators"] and all((EXPORT_DIR / g["checkpoint"]).is_file() for g in config["generators"])
    for item in config["tokenizers"]:   # finished runs only (export/checkpoints/README.md), never latest.pt
        assert item["checkpoint"].endswith("/final.pt") and (EXPORT_DIR / item["checkpoint"]).is_file()
    assert (EXPORT_DIR / config["text_encoder"] / "text_encoder.json").is_file()


def test_a_rebuild_keeps_the_understanding_entry_while_its_file_is_unchanged(workspace):
    from motionscribe.manifest import sha256_file, write_manifest

    out = workspace["out"]
    manifest = build_bundle(workspace["config"], out)
    (out / "understanding.json").write_text('{"kept": true}\n')
    entry = {"file": "understanding.json", "sha256": sha256_file(out / "understanding.json"),
             "bytes": (out / "understanding.json").stat().st_size}
    write_manifest(out, {**manifest, "understanding": entry})
    assert build_bundle(workspace["config"], out)["understanding"] == entry
    (out / "understanding.json").write_text('{"kept": false}\n')          # changed since: not vouched for
    assert "understanding" not in build_bundle(workspace["config"], out)
