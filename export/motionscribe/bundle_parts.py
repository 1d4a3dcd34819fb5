"""Pieces every bundle writer shares (the fixture bundle in fixtures.py, shipped bundles in bundle.py): ONNX
export of models into a bundle folder, their manifest entries, the motion block, and float rounding.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from . import onnx_export
from .models.ar.transformer import ARStep, ARTransformer
from .models.length_estimator import LengthEstimator
from .models.mask_transformer.transformer import MaskedTransformer
from .models.vq import DOWNSAMPLE, MotionVQ
from .skeleton import NUM_JOINTS


def tokenizer_entry(tok_id: str, vq: MotionVQ, encoder: dict, decoder: dict) -> dict:
    cfg = vq.config
    entry = {"id": tok_id, "kind": cfg.kind, "codebook_size": cfg.codebook_size, "downsample": DOWNSAMPLE,
             "columns": vq.columns}
    if cfg.kind == "joint2d":
        entry["joint_groups"] = cfg.joint_groups
    entry.update(parameters=vq.parameter_count(), encoder=encoder, decoder=decoder)
    return entry


def export_tokenizers(out_dir: Path, vqs: dict[str, MotionVQ]) -> list[dict]:
    """tokenizer_<id>_{encoder,decoder}.onnx for each tokenizer (ORT-checked), and their manifest entries."""
    entries = []
    for tok_id, vq in vqs.items():
        enc, dec = onnx_export.export_tokenizer(vq, out_dir / f"tokenizer_{tok_id}_encoder.onnx",
                                                out_dir / f"tokenizer_{tok_id}_decoder.onnx")
        entries.append(tokenizer_entry(tok_id, vq, enc, dec))
    return entries


def export_autoregressive(out_dir: Path, gen_id: str, title: str, tokenizer_id: str, model: ARTransformer,
                          length: LengthEstimator | None, defaults: dict) -> dict:
    """generator_<id>.onnx (one decoding step with its key/value cache), generator_<id>_text.onnx (the
    prompt's cross-attention keys/values, once per generation), the length estimator that sets its
    auto-duration floor (when given) and their manifest entry."""
    cfg = model.config
    step_file, text_file = onnx_export.export_ar(model, out_dir / f"generator_{gen_id}.onnx",
                                                 out_dir / f"generator_{gen_id}_text.onnx")
    entry = {"id": gen_id, "title": title, "kind": "autoregressive", "tokenizer": tokenizer_id,
             "special_tokens": cfg.special_tokens, "max_tokens": cfg.max_tokens,
             "parameters": _parameters(model, length), "cache": ARStep(model).cache_info, "onnx": step_file,
             "text_onnx": text_file}
    return {**entry, **_length_estimator(out_dir, gen_id, length), "defaults": defaults}


def export_masked(out_dir: Path, gen_id: str, title: str, tokenizer_id: str, model: MaskedTransformer,
                  length: LengthEstimator | None, defaults: dict) -> dict:
    """generator_<id>.onnx, its length estimator generator_<id>_length.onnx (when given) and the entry."""
    cfg = model.config
    onnx_file = onnx_export.export_masked(model, out_dir / f"generator_{gen_id}.onnx")
    entry = {"id": gen_id, "title": title, "kind": "masked", "tokenizer": tokenizer_id,
             "special_tokens": cfg.special_tokens, "max_tokens": cfg.max_tokens,
             "parameters": _parameters(model, length), "onnx": onnx_file}
    return {**entry, **_length_estimator(out_dir, gen_id, length), "defaults": defaults}


def _parameters(model, length: LengthEstimator | None) -> int:
    """A generator's parameters, its length estimator's included."""
    return model.parameter_count() + (0 if length is None else length.parameter_count())


def _length_estimator(out_dir: Path, gen_id: str, length: LengthEstimator | None) -> dict:
    """The manifest key of a generator's length estimator (generator_<id>_length.onnx), when it has one."""
    if length is None:
        return {}
    return {"length_estimator": onnx_export.export_length_estimator(length, out_dir / f"generator_{gen_id}_length.onnx")}


def motion_block(fps: float, max_frames: int, min_frames: int, origin: str, unit: str, y_axis: str = "down",
                 mean: np.ndarray | None = None, std: np.ndarray | None = None) -> dict:
    normalisation = {"origin": origin, "unit": unit, "y_axis": y_axis}
    if mean is not None:
        normalisation["mean"] = np.asarray(mean, np.float32).reshape(NUM_JOINTS, 2).tolist()
    if std is not None:
        normalisation["std"] = np.asarray(std, np.float32).reshape(NUM_JOINTS, 2).tolist()
    return {"fps": fps, "max_frames": max_frames, "min_frames": min_frames, "joints": NUM_JOINTS,
            "normalisation": normalisation}


def round_floats(obj):
    """float32 values (mean/std) as their shortest float32 decimals, so the JSON stays readable."""
    if isinstance(obj, float):
        return float(np.format_float_positional(np.float32(obj), unique=True, trim="-"))
    if isinstance(obj, list):
        return [round_floats(v) for v in obj]
    if isinstance(obj, dict):
        return {k: round_floats(v) for k, v in obj.items()}
    return obj
