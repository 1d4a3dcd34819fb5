"""Write the text-encoder parity goldens: Python's token ids and fp32 sentence embeddings per caption.

    uv run python -m motionscribe.text.goldens --split test              # unique captions of the test split
    uv run python -m motionscribe.text.goldens --captions-file FILE.txt  # any list, one caption a line

tests/web/text-parity.test.ts checks transformers.js's token ids and the browser int8 ONNX against these;
tests/python/test_text_parity.py checks the Python side.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Sequence

import numpy as np
import torch

from motionscribe.paths import REPO_ROOT
from motionscribe.text.minilm import HIDDEN_SIZE, MAX_TOKENS, NAME, SentenceEncoder

GOLDEN_DIR = REPO_ROOT / "tests" / "fixtures" / "text"
GOLDEN_JSON = "golden.json"
GOLDEN_BIN = "golden_embeddings.bin"
# fp32 while it fits; above this many captions float16 (its rounding moves cosine by ~1e-7, far below 0.005).
MAX_FP32_CAPTIONS = 3000


def unique_in_order(texts: Sequence[str]) -> list[str]:
    return list(dict.fromkeys(t.strip() for t in texts if t.strip()))


def write_goldens(captions: Sequence[str], source: str, out_dir: Path = GOLDEN_DIR) -> dict:
    captions = unique_in_order(captions)
    encoder = SentenceEncoder()
    embeddings = encoder.encode(captions)
    ids = [encoding.ids for encoding in encoder.tokenizer.encode_batch(captions)]
    # encode_batch pads to the longest: keep each caption's own (unpadded) ids.
    ids = [row[:len(encoder.tokenizer.encode(text).ids)] for row, text in zip(ids, captions)]
    dtype = "float32" if len(captions) <= MAX_FP32_CAPTIONS else "float16"
    out_dir.mkdir(parents=True, exist_ok=True)
    embeddings.astype("<f4" if dtype == "float32" else "<f2").tofile(out_dir / GOLDEN_BIN)
    meta = {
        "model": NAME,
        "max_tokens": MAX_TOKENS,
        "hidden_size": HIDDEN_SIZE,
        "source": source,
        "count": len(captions),
        "embeddings_file": GOLDEN_BIN,
        "embeddings_dtype": dtype,
        "captions": [{"text": text, "ids": row} for text, row in zip(captions, ids)],
    }
    (out_dir / GOLDEN_JSON).write_text(_one_caption_a_line(meta))
    return meta


def _one_caption_a_line(meta: dict) -> str:
    """JSON with one caption per line, so regenerated goldens diff readably."""
    head = {k: v for k, v in meta.items() if k != "captions"}
    lines = [json.dumps(c, ensure_ascii=False) for c in meta["captions"]]
    body = json.dumps(head, ensure_ascii=False, indent=1)[:-2]
    return body + ',\n "captions": [\n' + ",\n".join(lines) + "\n ]\n}\n"


def load_goldens(out_dir: Path = GOLDEN_DIR) -> tuple[dict, np.ndarray]:
    meta = json.loads((out_dir / GOLDEN_JSON).read_text())
    dtype = "<f4" if meta["embeddings_dtype"] == "float32" else "<f2"
    embeddings = np.fromfile(out_dir / meta["embeddings_file"], dtype=dtype).astype(np.float32)
    return meta, embeddings.reshape(meta["count"], meta["hidden_size"])


def _captions_from_file(path: Path) -> list[str]:
    if path.suffix == ".json":
        return list(json.loads(path.read_text()))
    return path.read_text().splitlines()


def _captions_from_split(split: str, data_dir: Path | None) -> list[str]:
    from motionscribe.eval.data import load_split  # the dataset is optional until it has been built

    return [caption for clip in load_split(split, data_dir) for caption in clip.captions]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--captions-file", type=Path)
    group.add_argument("--split", choices=["train", "val", "test"])
    parser.add_argument("--data-dir", type=Path, default=None)
    parser.add_argument("--out-dir", type=Path, default=GOLDEN_DIR)
    args = parser.parse_args()
    torch.set_num_threads(2)
    if args.captions_file:
        captions, source = _captions_from_file(args.captions_file), f"file:{args.captions_file.name}"
    else:
        captions, source = _captions_from_split(args.split, args.data_dir), f"dataset split:{args.split}"
    meta = write_goldens(captions, source, args.out_dir)
    size = sum((args.out_dir / f).stat().st_size for f in (GOLDEN_JSON, GOLDEN_BIN))
    print(f"{meta['count']} unique captions from {source} -> {args.out_dir} ({size / 1e6:.2f} MB, {meta['embeddings_dtype']})")


if __name__ == "__main__":
    main()
