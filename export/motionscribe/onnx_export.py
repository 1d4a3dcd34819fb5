"""ONNX export of every graph in the contract (contracts/README.md, "ONNX I/O"), with an onnxruntime
check against torch on inputs of other sizes than the traced ones (so the dynamic axes are exercised).

Each `export_*` writes single-file ONNX (opset 17, TorchScript exporter) and returns the manifest
`onnx_file` entries (motionscribe.manifest.onnx_entry) of what it wrote. Weights a model holds rounded to int8
(int8_weights.round_module_weights) are stored as int8 in the file; the values, and so the checks, are the same.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import torch
from torch import nn

from .int8_weights import store_rounded_initializers
from .manifest import onnx_entry
from .models.ar.transformer import ARStep, ARTextKV, ARTransformer
from .models.length_estimator import LengthEstimator
from .models.mask_transformer.transformer import MaskedTransformer
from .models.vq.base import DOWNSAMPLE, MotionVQ
from .skeleton import NUM_JOINTS

OPSET = 17
TOLERANCE = 1e-4


class ParityError(AssertionError):
    pass


class TokenizerPart(nn.Module):
    """A tokenizer's encode or decode as a graph's forward."""

    def __init__(self, vq: MotionVQ, part: str):
        super().__init__()
        self.vq = vq
        self.part = part

    def forward(self, x):
        return getattr(self.vq, self.part)(x)


class OutputOf(nn.Module):
    """One entry of a model's output dict as a graph's forward ("logits", "length_logits")."""

    def __init__(self, model: nn.Module, key: str):
        super().__init__()
        self.model = model
        self.key = key

    def forward(self, *inputs):
        return self.model(*inputs)[self.key]


def session(path: str | Path) -> ort.InferenceSession:
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    return ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])


def _export(module: nn.Module, args: tuple, path: Path, inputs: list[str], outputs: list[str],
            dynamic: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    module.eval()
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(module, args, str(path), input_names=inputs, output_names=outputs,
                          dynamic_axes=dynamic, opset_version=OPSET, do_constant_folding=True, dynamo=False)
        traced = module(*args)
    traced = [traced] if isinstance(traced, torch.Tensor) else list(traced)
    model = onnx.load(str(path))
    _pin_static_output_dims(model, path, outputs, traced, dynamic)
    store_rounded_initializers(model)
    onnx.checker.check_model(model)
    onnx.save(model, str(path))


def _pin_static_output_dims(model: onnx.ModelProto, path: Path, names: list[str], traced: list[torch.Tensor],
                            dynamic: dict) -> None:
    """Shape inference loses some fixed sizes behind Reshape (they come out as generated names such as
    'Addlogits_dim_2'); write the traced size into every output dim that is not a declared dynamic axis."""
    for value, name, tensor in zip(model.graph.output, names, traced):
        dims = value.type.tensor_type.shape.dim
        if len(dims) != tensor.dim():
            raise ParityError(f"{path.name}:{name} has rank {len(dims)}, torch gives {tensor.dim()}")
        for axis, dim in enumerate(dims):
            if axis in dynamic.get(name, {}):
                dim.dim_param = dynamic[name][axis]
            else:
                dim.dim_value = int(tensor.shape[axis])


def check_parity(module: nn.Module, path: Path, feeds: dict, tolerance: float = TOLERANCE) -> list[np.ndarray]:
    """Run torch and ORT on the same feeds; floats must agree to `tolerance`, integers exactly."""
    module.eval()
    with torch.no_grad():
        expected = module(*[torch.from_numpy(v) for v in feeds.values()])
    expected = [expected] if isinstance(expected, torch.Tensor) else list(expected)
    got = session(path).run(None, feeds)
    for name, want, have in zip(session(path).get_outputs(), expected, got):
        want = want.cpu().numpy()
        if want.shape != have.shape:
            raise ParityError(f"{path.name}:{name.name} shape {have.shape} != torch {want.shape}")
        if want.dtype.kind == "f":
            with np.errstate(invalid="ignore"):   # equal infinities (a -inf attention bias) count as equal
                diff = float(np.where(want == have, 0.0, np.abs(want - have)).max()) if want.size else 0.0
            if not diff <= tolerance:
                raise ParityError(f"{path.name}:{name.name} max abs diff {diff:.3g} > {tolerance}")
        elif not np.array_equal(want, have):
            raise ParityError(f"{path.name}:{name.name} differs from torch")
    return got


def _text_feeds(rng: np.random.Generator, batch: int, length: int, text_dim: int, vocab: int = 30522):
    ids = rng.integers(0, vocab, (batch, length)).astype(np.int64)
    mask = np.ones((batch, length), np.int64)
    mask[-1, length // 2:] = 0
    return ids, mask, rng.normal(0, 1, (batch, length, text_dim)).astype(np.float32)


def export_text_encoder(model: nn.Module, path: Path, seed: int = 0) -> dict:
    ids = torch.zeros(1, 6, dtype=torch.long)
    _export(model, (ids, torch.ones_like(ids)), path, ["input_ids", "attention_mask"],
            ["token_states", "sentence_embedding"],
            {"input_ids": {0: "B", 1: "L"}, "attention_mask": {0: "B", 1: "L"},
             "token_states": {0: "B", 1: "L"}, "sentence_embedding": {0: "B"}})
    ids, mask, _ = _text_feeds(np.random.default_rng(seed), 3, 9, 1)
    check_parity(model, path, {"input_ids": ids, "attention_mask": mask})
    return onnx_entry(path)


def example_motion(rng: np.random.Generator, vq: MotionVQ, batch: int, frames: int) -> np.ndarray:
    mean, std = vq.mean.cpu().numpy(), vq.std.cpu().numpy()
    return (mean + std * rng.normal(0, 1, (batch, frames, NUM_JOINTS, 2))).astype(np.float32)


TOKEN_AXES = {0: "B", 1: "N"}


def export_tokenizer(vq: MotionVQ, encoder_path: Path, decoder_path: Path, seed: int = 0) -> tuple[dict, dict]:
    vq.eval()
    encoder = TokenizerPart(vq, "encode")
    _export(encoder, (torch.zeros(1, 8, NUM_JOINTS, 2),), encoder_path, ["motion"], ["tokens"],
            {"motion": {0: "B", 1: "T"}, "tokens": TOKEN_AXES})
    rng = np.random.default_rng(seed)
    motion = example_motion(rng, vq, 2, 5 * DOWNSAMPLE)
    tokens = _check_encoder(vq, encoder_path, motion)
    return onnx_entry(encoder_path), export_decoder(vq, decoder_path, tokens)


def export_decoder(vq: MotionVQ, decoder_path: Path, tokens: np.ndarray) -> dict:
    """The tokenizer's decoder alone, checked against torch on `tokens` (int64, [B, N] or [B, N, columns])."""
    vq.eval()
    decoder = TokenizerPart(vq, "decode")
    token_shape = (1, 2) if vq.columns == 1 else (1, 2, vq.columns)
    _export(decoder, (torch.zeros(token_shape, dtype=torch.long),), decoder_path, ["tokens"], ["motion"],
            {"tokens": TOKEN_AXES, "motion": {0: "B", 1: "T"}})
    check_parity(decoder, decoder_path, {"tokens": tokens})
    return onnx_entry(decoder_path)


def _check_encoder(vq: MotionVQ, path: Path, motion: np.ndarray, tolerance: float = TOLERANCE) -> np.ndarray:
    """ORT's codes must equal torch's, except where two codes are equally near (distance gap <= tolerance,
    relative): float noise may pick either one of such a tie."""
    (got,) = session(path).run(None, {"motion": motion})
    with torch.no_grad():
        want = vq.encode(torch.from_numpy(motion)).numpy()
        if got.shape != want.shape:
            raise ParityError(f"{path.name}: tokens shape {got.shape} != torch {want.shape}")
        differ = got != want
        if differ.any():
            z = vq.encode_latents(vq.normalise(torch.from_numpy(motion)))
            z = z.reshape(want.shape + (z.shape[-1],))[torch.from_numpy(differ)]
            book = vq.quantizer.codebook
            gap = ((z - book[got[differ]]).pow(2).sum(-1) - (z - book[want[differ]]).pow(2).sum(-1)).abs()
            scale = (z - book[want[differ]]).pow(2).sum(-1).clamp_min(1.0)
            if bool((gap > tolerance * scale).any()):
                raise ParityError(f"{path.name}: {int(differ.sum())} tokens differ from torch beyond near-ties")
    return got


def export_ar(model: ARTransformer, step_path: Path, text_path: Path, seed: int = 0) -> tuple[dict, dict]:
    """The autoregressive pair: the text graph (ARTextKV, once per generation) and the step graph (ARStep,
    once per token), each checked against torch in ORT. Returns their manifest entries (step, text)."""
    model.eval()
    step, text = ARStep(model), ARTextKV(model)
    cfg = model.config
    states, mask = torch.zeros(1, 4, cfg.text_dim), torch.ones(1, 4, dtype=torch.long)
    cross_axes = {1: "B", 3: "M"}
    bias_axes = {0: "B", 3: "M"}
    _export(text, (states, mask), text_path, ["text_states", "text_mask"], ["cross_k", "cross_v", "memory_bias"],
            {"text_states": {0: "B", 1: "L"}, "text_mask": {0: "B", 1: "L"}, "cross_k": cross_axes,
             "cross_v": cross_axes, "memory_bias": bias_axes})
    cross_k, cross_v, bias = text(states, mask)
    cache_k, cache_v = step.empty_cache(1)
    args = (torch.full((1, 1), cfg.special_tokens["begin"], dtype=torch.long), torch.zeros(1, dtype=torch.long),
            cross_k, cross_v, bias, cache_k, cache_v)
    cache_axes = {1: "B"}
    _export(step, args, step_path, ["token", "step", "cross_k", "cross_v", "memory_bias", "cache_k", "cache_v"],
            ["logits", "new_k", "new_v"],
            {"token": {0: "B"}, "cross_k": cross_axes, "cross_v": cross_axes, "memory_bias": bias_axes,
             "cache_k": cache_axes, "cache_v": cache_axes, "logits": {0: "B"},
             "new_k": cache_axes, "new_v": cache_axes})
    rng = np.random.default_rng(seed)
    _, mask, states = _text_feeds(rng, 2, 7, cfg.text_dim)
    cross_k, cross_v, bias = check_parity(text, text_path, {"text_states": states, "text_mask": mask})
    shape = (cfg.layers, 2) + step.cache_shape[1:]
    feeds = {"token": rng.integers(0, cfg.codebook_size, (2, 1)).astype(np.int64),
             "step": np.array([3], np.int64), "cross_k": cross_k, "cross_v": cross_v, "memory_bias": bias,
             "cache_k": rng.normal(0, 1, shape).astype(np.float32),
             "cache_v": rng.normal(0, 1, shape).astype(np.float32)}
    check_parity(step, step_path, feeds)
    return onnx_entry(step_path), onnx_entry(text_path)


def export_masked(model: MaskedTransformer, path: Path, seed: int = 0) -> dict:
    model.eval()
    wrapper = OutputOf(model, "logits")
    cfg = model.config
    args = (torch.full((1, 3, cfg.columns), cfg.special_tokens["mask"], dtype=torch.long),
            torch.zeros(1, 4, cfg.text_dim), torch.ones(1, 4, dtype=torch.long))
    _export(wrapper, args, path, ["tokens", "text_states", "text_mask"], ["logits"],
            {"tokens": {0: "B", 1: "N"}, "text_states": {0: "B", 1: "L"}, "text_mask": {0: "B", 1: "L"},
             "logits": {0: "B", 1: "N"}})
    rng = np.random.default_rng(seed)
    _, mask, states = _text_feeds(rng, 2, 5, cfg.text_dim)
    tokens = rng.integers(0, cfg.codebook_size + 1, (2, 7, cfg.columns)).astype(np.int64)
    check_parity(wrapper, path, {"tokens": tokens, "text_states": states, "text_mask": mask})
    return onnx_entry(path)


def export_length_estimator(model: LengthEstimator, path: Path, seed: int = 0) -> dict:
    model.eval()
    wrapper = OutputOf(model, "length_logits")
    _export(wrapper, (torch.zeros(1, model.config.text_dim),), path, ["sentence_embedding"], ["length_logits"],
            {"sentence_embedding": {0: "B"}, "length_logits": {0: "B"}})
    rng = np.random.default_rng(seed)
    emb = rng.normal(0, 1, (3, model.config.text_dim)).astype(np.float32)
    check_parity(wrapper, path, {"sentence_embedding": emb / np.linalg.norm(emb, axis=1, keepdims=True)})
    return onnx_entry(path)
