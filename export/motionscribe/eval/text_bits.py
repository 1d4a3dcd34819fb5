"""How far lower-bit weights move the text encoder's sentence embeddings from fp32 (issue #20's 20 MB first
visit: the int8 MiniLM alone is 21 MB of it).

    cd export && uv run python -m motionscribe.eval.text_bits   # -> results/text_encoder_bits.json, docs/results/text_encoder_bits.md

Every prompt of both paraphrase sets is encoded by the fp32 graph and by variants whose weights are rounded
(and then held as fp32, which gives the accuracy a stored low-bit file would have): the shipped int8 file
(per output channel / per table row), and symmetric 4-bit with one scale per block of 32 along each row (as
llama.cpp's q4_0 and onnxruntime's MatMulNBits store them) for the word-embedding table alone, and for the
table and every MatMul. The contract (docs/evaluation.md) asks a cosine of at least 0.995 for every text.
"""
from __future__ import annotations

import argparse
import datetime
import json
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
from onnx import numpy_helper

from ..paths import DOCS_RESULTS_DIR, REPO_ROOT, RESULTS_DIR, repo_relative
from ..text.export import DEFAULT_BUNDLE, INT8_FILE, export_fp32, large_weights
from ..text.minilm import load_tokenizer
from ..version import code_version
from .understanding import PARAPHRASE_SETS

MIN_COSINE = 0.995
BLOCK = 32


def symmetric_4bit_blocks(weight: np.ndarray, block: int = BLOCK) -> np.ndarray:
    """Values of `weight` [rows, cols] rounded to 4 bits (codes -8..7, scale = peak / 7) per block of `block`
    consecutive values of a row."""
    blocks = weight.reshape(weight.shape[0], -1, block)
    peak = np.abs(blocks).max(-1, keepdims=True)
    scale = np.where(peak > 0, peak / 7.0, 1.0).astype(np.float32)
    return (np.clip(np.rint(blocks / scale), -8, 7) * scale).reshape(weight.shape).astype(np.float32)


def four_bit_variant(fp32: onnx.ModelProto, matmuls: bool) -> onnx.ModelProto:
    """The word-embedding table (and with `matmuls`, every large MatMul weight) rounded to 4 bits; a MatMul's B
    is [in, out], so its blocks run along the input (B's columns, after a transpose)."""
    model = onnx.ModelProto()
    model.CopyFrom(fp32)
    inits = {init.name: init for init in model.graph.initializer}
    for name, axis in large_weights(model).items():
        if axis == 0:                                   # a Gather table
            rounded = symmetric_4bit_blocks(numpy_helper.to_array(inits[name]))
        elif matmuls:
            rounded = symmetric_4bit_blocks(numpy_helper.to_array(inits[name]).T).T
        else:
            continue
        inits[name].CopyFrom(numpy_helper.from_array(np.ascontiguousarray(rounded), name))
    return model


def prompts() -> list[str]:
    return sorted({p["text"] for path in PARAPHRASE_SETS.values() for p in json.loads(path.read_text())["prompts"]})


def embeddings(model: onnx.ModelProto | Path, texts: list[str]) -> np.ndarray:
    source = str(model) if isinstance(model, Path) else model.SerializeToString()
    options = ort.SessionOptions()
    options.intra_op_num_threads = 2
    session = ort.InferenceSession(source, options, providers=["CPUExecutionProvider"])
    tokenizer = load_tokenizer()
    out = []
    for text in texts:
        ids = np.array([tokenizer.encode(text).ids], np.int64)
        out.append(session.run(["sentence_embedding"], {"input_ids": ids, "attention_mask": np.ones_like(ids)})[0][0])
    return np.array(out)


def cosine_summary(reference: np.ndarray, other: np.ndarray) -> dict:
    cos = (reference * other).sum(1) / np.linalg.norm(reference, axis=1) / np.linalg.norm(other, axis=1)
    return {"min": float(cos.min()), "p1": float(np.percentile(cos, 1)), "mean": float(cos.mean()),
            "below_contract": int((cos < MIN_COSINE).sum())}


def weight_bytes(model: onnx.ModelProto, bits_table: int, bits_matmul: int) -> int:
    """What the large weights would take stored at these widths (codes plus fp32 scales), the rest at fp32."""
    large = large_weights(model)
    total = 0
    for init in model.graph.initializer:
        size = int(np.prod(init.dims)) if init.dims else 1
        if init.name not in large:
            total += 4 * size
            continue
        table = large[init.name] == 0
        bits = bits_table if table else bits_matmul
        scales = size // BLOCK if bits == 4 else (init.dims[0] if table else init.dims[1])
        total += size * bits // 8 + 4 * scales
    return total


def run(fp32_path: Path) -> dict:
    if not fp32_path.is_file():
        export_fp32(fp32_path)
    fp32 = onnx.load(str(fp32_path))
    texts = prompts()
    reference = embeddings(fp32_path, texts)
    variants = [("int8 weights (shipped file)", DEFAULT_BUNDLE / INT8_FILE, 8, 8),
                ("4-bit word-embedding table, int8 matrices", four_bit_variant(fp32, matmuls=False), 4, 8),
                ("4-bit table and matrices", four_bit_variant(fp32, matmuls=True), 4, 4)]
    rows = []
    for name, model, table_bits, matmul_bits in variants:
        rows.append({"variant": name, "table_bits": table_bits, "matmul_bits": matmul_bits,
                     "weight_megabytes": weight_bytes(fp32, table_bits, matmul_bits) / 1e6,
                     "cosine_to_fp32": cosine_summary(reference, embeddings(model, texts))})
    return {"title": "Text encoder at lower bit widths", "created": datetime.datetime.now(datetime.timezone.utc)
            .isoformat(timespec="seconds"), "code_version": code_version(), "prompts": len(texts),
            "sets": [repo_relative(p) for p in PARAPHRASE_SETS.values()], "block": BLOCK, "min_cosine": MIN_COSINE, "rows": rows}


def markdown(doc: dict) -> str:
    lines = ["<!-- Generated by `uv run python -m motionscribe.eval.text_bits` from "
             "`export/results/text_encoder_bits.json`; do not edit by hand. -->", "", f"# {doc['title']}", "",
             f"all-MiniLM-L6-v2 sentence embeddings of the {doc['prompts']} prompts of {', '.join(doc['sets'])}, "
             f"each variant against the fp32 graph (onnxruntime). 4-bit: symmetric, one scale per block of "
             f"{doc['block']} values of a row. Weight MB: what the large weights would take stored at these widths "
             f"(codes and fp32 scales; everything else fp32). The contract asks cosine >= {doc['min_cosine']} "
             "for every text.", "",
             "| variant | weight MB | cosine min | 1st percentile | mean | texts below the contract |",
             "|---|---|---|---|---|---|"]
    for r in doc["rows"]:
        c = r["cosine_to_fp32"]
        lines.append(f"| {r['variant']} | {r['weight_megabytes']:.1f} | {c['min']:.4f} | {c['p1']:.4f} | "
                     f"{c['mean']:.4f} | {c['below_contract']} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--fp32", type=Path, default=REPO_ROOT / "data" / "minilm-fp32.onnx",
                   help="the fp32 text encoder (exported here when missing)")
    p.add_argument("--out", type=Path, default=RESULTS_DIR / "text_encoder_bits.json")
    p.add_argument("--table", type=Path, default=DOCS_RESULTS_DIR / "text_encoder_bits.md")
    args = p.parse_args(argv)
    doc = run(args.fp32)
    args.out.write_text(json.dumps(doc, indent=1) + "\n")
    args.table.write_text(markdown(doc))
    print(markdown(doc))


if __name__ == "__main__":
    main()
