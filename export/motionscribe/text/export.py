"""Export the frozen MiniLM text encoder to ONNX: fp32 for Python, weight-only int8 for the browser.

    uv run python -m motionscribe.text.export                      # both, default paths
    uv run python -m motionscribe.text.export --fp32 /tmp/m.onnx --bundle-dir /tmp/minilm

Why weight-only int8 rather than onnxruntime's quantize_dynamic: dynamic quantisation also rounds every
activation to uint8 with one scale per tensor, and MiniLM's feed-forward activations have outlier
channels, so per-tensor activation scales cost sentence-embedding cosine (measured 0.972 per-tensor,
0.989 per-channel weights, on motion captions; the contract asks >= 0.995). Storing only the weights as
int8 (symmetric, one scale per output channel; the word-embedding table one scale per row) keeps
activations in fp32: cosine stays >= 0.999. The matrices are onnxruntime's MatMulNBits at 8 bits computing in
float32 (int8_weights.store_int8_matmul; no MatMulInteger / DynamicQuantizeLinear), from a file a quarter of
the size. They were Cast + Mul on initializers, which onnxruntime constant-folds into float32 matrices at
every session creation: the page starts sooner and holds 8-bit matrices, each caption's run costs more
(docs/evaluation.md gives the trade). The embedding tables gather their int8 rows first and dequantise only
those (int8_weights.store_int8_table).
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import numpy as np
import onnx
import torch
from onnx import numpy_helper

from motionscribe.checksum import sha256_file
from motionscribe.int8_weights import store_int8_matmul, store_int8_table, symmetric_int8
from motionscribe.paths import MODELS_DIR, REPO_ROOT
from motionscribe.text.minilm import HIDDEN_SIZE, MAX_TOKENS, NAME, load_encoder, model_dir

DEFAULT_FP32 = REPO_ROOT / "data" / "minilm-fp32.onnx"
DEFAULT_BUNDLE = MODELS_DIR / "minilm"
INT8_FILE = "text_encoder.int8.onnx"
OPSET = 17
INPUTS = ["input_ids", "attention_mask"]
OUTPUTS = ["token_states", "sentence_embedding"]
# Tensors smaller than this stay fp32: biases, norms, positions; int8 would save little and cost accuracy.
MIN_QUANTISED_ELEMENTS = 100_000


def export_fp32(path: Path) -> Path:
    encoder = load_encoder()
    ids = torch.tensor([[101, 1037, 2711, 7365, 102, 0], [101, 2619, 14523, 2091, 2067, 102]])
    mask = (ids != 0).long()
    path.parent.mkdir(parents=True, exist_ok=True)
    dynamic = {"input_ids": {0: "B", 1: "L"}, "attention_mask": {0: "B", 1: "L"},
               "token_states": {0: "B", 1: "L"}, "sentence_embedding": {0: "B"}}
    torch.onnx.export(encoder, (ids, mask), str(path), input_names=INPUTS, output_names=OUTPUTS,
                      dynamic_axes=dynamic, opset_version=OPSET, dynamo=False)
    onnx.checker.check_model(str(path))
    return path


def large_weights(model: onnx.ModelProto) -> dict[str, int]:
    """The weights worth storing smaller, by initializer name, each with the axis that keeps its own scale:
    MatMul B is [in, out] (per output, axis 1); a Gather table [rows, H] (per row, axis 0). Only 2-D float32
    tensors of at least MIN_QUANTISED_ELEMENTS: biases, norms and positions stay as they are."""
    initializers = {init.name: init for init in model.graph.initializer}
    targets: dict[str, int] = {}
    for node in model.graph.node:
        if node.op_type == "MatMul" and node.input[1] in initializers:
            targets[node.input[1]] = 1
        elif node.op_type == "Gather" and node.input[0] in initializers:
            targets[node.input[0]] = 0
    large = lambda init: (len(init.dims) == 2 and init.data_type == onnx.TensorProto.FLOAT
                          and int(np.prod(init.dims)) >= MIN_QUANTISED_ELEMENTS)
    return {name: axis for name, axis in targets.items() if large(initializers[name])}


def quantise_weights(model: onnx.ModelProto) -> onnx.ModelProto:
    """Replace large MatMul weights (per output column) by 8-bit MatMulNBits, and Gather tables (per row) by
    int8 rows gathered, then Cast + Mul."""
    graph = model.graph
    initializers = {init.name: init for init in graph.initializer}
    for name, axis in large_weights(model).items():
        stored = symmetric_int8(numpy_helper.to_array(initializers[name]), axis)
        if axis == 0:
            store_int8_table(graph, name, *stored)
        else:
            store_int8_matmul(model, name, *stored)
    onnx.checker.check_model(model)
    return model


def _tokenizer_files(bundle_dir: Path) -> None:
    """tokenizer.json / config / special tokens for transformers.js, truncating at MAX_TOKENS, no fixed padding."""
    source = model_dir()
    tokenizer = json.loads((source / "tokenizer.json").read_text())
    # The upstream file pads every text to 128; we feed one caption (or a padded batch) at its own length.
    tokenizer["padding"] = None
    tokenizer["truncation"] = {"direction": "Right", "max_length": MAX_TOKENS, "strategy": "LongestFirst", "stride": 0}
    (bundle_dir / "tokenizer.json").write_text(json.dumps(tokenizer, ensure_ascii=False))
    config = json.loads((source / "tokenizer_config.json").read_text())
    config["model_max_length"] = MAX_TOKENS
    (bundle_dir / "tokenizer_config.json").write_text(json.dumps(config, indent=1) + "\n")
    shutil.copyfile(source / "special_tokens_map.json", bundle_dir / "special_tokens_map.json")


NOTICE = """all-MiniLM-L6-v2 text encoder, as used by MotionScribe
=====================================================

text_encoder.int8.onnx, tokenizer.json, tokenizer_config.json and special_tokens_map.json are derived from
sentence-transformers/all-MiniLM-L6-v2 (https://huggingface.co/sentence-transformers/all-MiniLM-L6-v2),
licensed under the Apache License, Version 2.0 (see LICENSE in this folder). The model is based on
nreimers/MiniLM-L6-H384-uncased (Microsoft MiniLM) fine-tuned by the sentence-transformers authors.

Modifications by MotionScribe (export/motionscribe/text/export.py):
- the BERT weights were re-exported to ONNX with mean pooling and L2 normalisation inside the graph and
  renamed inputs/outputs (input_ids, attention_mask -> token_states, sentence_embedding);
- large weight matrices are stored as int8 with per-channel scales (weight-only quantisation);
- the tokenizer truncates at {max_tokens} tokens and does not pad to a fixed length.
"""


def write_browser_bundle(fp32_path: Path, bundle_dir: Path) -> dict:
    bundle_dir.mkdir(parents=True, exist_ok=True)
    int8_path = bundle_dir / INT8_FILE
    model = quantise_weights(onnx.load(str(fp32_path)))
    model.producer_name = "motionscribe.text.export"
    onnx.save(model, str(int8_path))
    _tokenizer_files(bundle_dir)
    (bundle_dir / "NOTICE").write_text(NOTICE.format(max_tokens=MAX_TOKENS))
    licence = Path(__file__).with_name("APACHE-2.0.txt")
    shutil.copyfile(licence, bundle_dir / "LICENSE")
    entry = {
        "name": NAME,
        "tokenizer_dir": ".",
        "max_tokens": MAX_TOKENS,
        "hidden_size": HIDDEN_SIZE,
        "pooling": "mean",
        "onnx": {
            "file": INT8_FILE,
            "sha256": sha256_file(int8_path),
            "bytes": int8_path.stat().st_size,
            "opset": OPSET,
            "inputs": [{"name": "input_ids", "dtype": "int64", "shape": ["B", "L"]},
                       {"name": "attention_mask", "dtype": "int64", "shape": ["B", "L"]}],
            "outputs": [{"name": "token_states", "dtype": "float32", "shape": ["B", "L", HIDDEN_SIZE]},
                        {"name": "sentence_embedding", "dtype": "float32", "shape": ["B", HIDDEN_SIZE]}],
        },
    }
    info = {
        "manifest_entry": entry,
        "quantisation": "weight-only int8, symmetric, per output channel (MatMul) / per row (embedding table); "
                        "MatMulNBits at 8 bits computing in float32 (MatMul), Cast+Mul of the gathered rows (tables)",
        "licence": "Apache-2.0 (see NOTICE, LICENSE)",
    }
    # manifest_entry: a manifest's text_encoder entry, paths relative to this folder (bundles prefix their own).
    (bundle_dir / "text_encoder.json").write_text(json.dumps(info, indent=1) + "\n")
    return info


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fp32", type=Path, default=DEFAULT_FP32, help="fp32 ONNX (git-ignored, ~90 MB)")
    parser.add_argument("--bundle-dir", type=Path, default=DEFAULT_BUNDLE, help="browser files (int8 ONNX + tokenizer)")
    args = parser.parse_args()
    torch.set_num_threads(2)
    export_fp32(args.fp32)
    info = write_browser_bundle(args.fp32, args.bundle_dir)
    print(f"fp32: {args.fp32} ({args.fp32.stat().st_size / 1e6:.1f} MB)")
    print(f"int8: {args.bundle_dir / INT8_FILE} ({info['manifest_entry']['onnx']['bytes'] / 1e6:.1f} MB, "
          f"sha256 {info['manifest_entry']['onnx']['sha256'][:12]})")


if __name__ == "__main__":
    main()
