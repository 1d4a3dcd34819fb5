"""Frozen-text features for the generator trainings, computed once per split and cached.

    <data>/cache/text/<split>.json          {"encoder", "max_tokens", "hidden", "captions": [...]}
    <data>/cache/text/<split>.states.npy    float16 [sum L_i, 384]  every caption's token states, one after another
    <data>/cache/text/<split>.lengths.npy   int32   [n]             L_i, the caption's (truncated) token count
    <data>/cache/text/<split>.sentence.npy  float16 [n, 384]        mask-mean-pooled, L2-normalised

Token states are what the browser's text encoder gives the generators (`token_states`, including [CLS] and
[SEP]); only the real tokens are stored, so a batch pads them again with a zero `text_mask`.

    uv run python -m motionscribe.train.textcache --data ../data/bandai --splits train val
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import torch
from tqdm import tqdm

# texts -> token_states float [B, L, H], attention_mask int [B, L], sentence_embedding float [B, H]
EncodeFn = Callable[[Sequence[str]], tuple[np.ndarray, np.ndarray, np.ndarray]]


def cache_dir(data: str | Path) -> Path:
    return Path(data) / "cache" / "text"


def split_captions(data: str | Path, split: str) -> list[str]:
    """Every distinct caption of a split (mirrored items included), sorted."""
    from ..data.dataset import MotionDataset

    ds = MotionDataset(data, split)
    return sorted({c for i in range(len(ds)) for c in ds.captions(i)})


def minilm_encoder() -> tuple[EncodeFn, dict]:
    from ..text.minilm import HIDDEN_SIZE, MAX_TOKENS, NAME, SentenceEncoder

    encoder = SentenceEncoder()
    return encoder.encode_tokens, {"encoder": NAME, "max_tokens": MAX_TOKENS, "hidden": HIDDEN_SIZE}


def build(captions: Sequence[str], out_prefix: Path, encode: EncodeFn, meta: dict, batch_size: int = 64) -> None:
    """Encode `captions` (batched by similar length, so little padding) and write the four cache files."""
    captions = list(captions)
    order = sorted(range(len(captions)), key=lambda i: (len(captions[i]), captions[i]))
    states_of: list[np.ndarray | None] = [None] * len(captions)
    sentence = None
    for start in tqdm(range(0, len(order), batch_size), desc=f"text {out_prefix.name}", mininterval=5,
                      disable=len(order) <= batch_size):
        idx = order[start:start + batch_size]
        with torch.no_grad():
            states, mask, sent = encode([captions[i] for i in idx])
        if sentence is None:
            sentence = np.zeros((len(captions), sent.shape[1]), np.float16)
        for row, i in enumerate(idx):
            states_of[i] = states[row, : int(mask[row].sum())].astype(np.float16)
            sentence[i] = sent[row]
    hidden = sentence.shape[1] if sentence is not None else meta.get("hidden", 384)
    lengths = np.array([len(s) for s in states_of], np.int32)
    flat = np.concatenate(states_of) if states_of else np.zeros((0, hidden), np.float16)
    out_prefix.parent.mkdir(parents=True, exist_ok=True)
    # the JSON goes last: its presence says the arrays next to it are complete
    np.save(f"{out_prefix}.states.npy", flat)
    np.save(f"{out_prefix}.lengths.npy", lengths)
    np.save(f"{out_prefix}.sentence.npy", sentence if sentence is not None else np.zeros((0, hidden), np.float16))
    Path(f"{out_prefix}.json").write_text(json.dumps({**meta, "hidden": hidden, "captions": captions}) + "\n")


class TextCache:
    """Lookup of cached features by caption text."""

    def __init__(self, prefix: str | Path):
        prefix = Path(prefix)
        self.meta = json.loads(Path(f"{prefix}.json").read_text())
        self.captions: list[str] = self.meta["captions"]
        self.row = {c: i for i, c in enumerate(self.captions)}
        self.lengths = np.load(f"{prefix}.lengths.npy")
        self.offsets = np.concatenate([[0], np.cumsum(self.lengths)]).astype(np.int64)
        self.states = np.load(f"{prefix}.states.npy", mmap_mode="r")
        self.sentence = np.load(f"{prefix}.sentence.npy")
        self.hidden = int(self.sentence.shape[1])

    def __contains__(self, caption: str) -> bool:
        return caption in self.row

    def batch(self, captions: Sequence[str], device=None) -> tuple[torch.Tensor, torch.Tensor]:
        """text_states float32 [B, L, H] (zero-padded to the longest) and text_mask int64 [B, L]."""
        rows = [self.row[c] for c in captions]
        longest = int(max(self.lengths[r] for r in rows))
        states = np.zeros((len(rows), longest, self.hidden), np.float32)
        mask = np.zeros((len(rows), longest), np.int64)
        for b, r in enumerate(rows):
            n = int(self.lengths[r])
            states[b, :n] = self.states[self.offsets[r]: self.offsets[r] + n]
            mask[b, :n] = 1
        return torch.from_numpy(states).to(device), torch.from_numpy(mask).to(device)

    def sentence_embedding(self, captions: Sequence[str], device=None) -> torch.Tensor:
        """float32 [B, H]."""
        rows = np.array([self.row[c] for c in captions], np.int64)
        return torch.from_numpy(self.sentence[rows].astype(np.float32)).to(device)


def ensure(data: str | Path, split: str, encoder: Callable[[], tuple[EncodeFn, dict]] = minilm_encoder) -> TextCache:
    """The split's cache, (re)built when missing or when it lacks one of the split's captions."""
    prefix = cache_dir(data) / split
    wanted = split_captions(data, split)
    if Path(f"{prefix}.json").exists():
        cache = TextCache(prefix)
        if all(c in cache for c in wanted):
            return cache
    encode, meta = encoder()
    print(f"[textcache] encoding {len(wanted)} {split} captions with {meta['encoder']} -> {prefix}.*")
    build(wanted, prefix, encode, meta)
    return TextCache(prefix)


def main(argv: list[str] | None = None) -> None:
    from ..paths import DEFAULT_DATA_DIR

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--data", default=str(DEFAULT_DATA_DIR))
    p.add_argument("--splits", nargs="+", default=["train", "val"])
    p.add_argument("--threads", type=int, default=None)
    args = p.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    for split in args.splits:
        cache = ensure(args.data, split)
        print(f"[textcache] {split}: {len(cache.captions)} captions, {int(cache.lengths.sum())} token states "
              f"({cache.meta['encoder']})")


if __name__ == "__main__":
    main()
