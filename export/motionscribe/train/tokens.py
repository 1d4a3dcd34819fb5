"""Motion-token sequences of a split, encoded once with a trained tokenizer and cached.

Every item of a split becomes one or more pieces of at most `max_frames` (196 = 49 tokens at 20 fps):
a clip that fits is one piece; a longer clip is cut into ceil(T / max_frames) full-length pieces spread
evenly over it (they overlap a little). A piece is padded to a multiple of the tokenizer's downsample by
repeating its last frame, as the motion contract asks, so it gives ceil(frames / 4) tokens.

    <data>/cache/tokens/<tokenizer name>.npz
      <split>_codes    int16 [sum N_i, C]  every piece's codes, one after another
      <split>_lengths  int32 [P]           N_i, the piece's token count
      <split>_item     int32 [P]           index of the piece's item in the split
      <split>_captions                     JSON: the captions of every item of the split
      meta                                 JSON: tokenizer name, checkpoint sha256 and step, columns, K, ...

The cache is rebuilt when the tokenizer checkpoint changes (its sha256).

    uv run python -m motionscribe.train.tokens --tokenizer vq_conv2d --data ../data/bandai
"""
from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from ..checkpoints import load_tokenizer, resolve
from ..checksum import sha256_file
from ..data.dataset import MotionDataset
from ..models.vq import DOWNSAMPLE, MotionVQ

MAX_FRAMES = 196
SPLITS = ("train", "val", "test")


@dataclass
class TokenSet:
    """One split's pieces: codes[i] int64 [N_i] (one column) or [N_i, C], with its item's captions."""
    codes: list[np.ndarray]
    item: np.ndarray
    captions: list[list[str]]     # per item of the split

    def __len__(self) -> int:
        return len(self.codes)

    def lengths(self) -> np.ndarray:
        return np.array([len(c) for c in self.codes], np.int64)

    def piece_captions(self, i: int) -> list[str]:
        return self.captions[int(self.item[i])]


def pieces(frames: int, max_frames: int = MAX_FRAMES) -> list[tuple[int, int]]:
    """(start, end) frame ranges covering a clip of `frames` frames, each at most max_frames long."""
    if frames <= max_frames:
        return [(0, frames)]
    count = math.ceil(frames / max_frames)
    starts = np.round(np.linspace(0, frames - max_frames, count)).astype(int)
    return [(int(s), int(s) + max_frames) for s in starts]


def pad_to_multiple(motion: np.ndarray, multiple: int = DOWNSAMPLE) -> np.ndarray:
    extra = -len(motion) % multiple
    return np.concatenate([motion, np.repeat(motion[-1:], extra, 0)]) if extra else motion


def split_pieces(ds: MotionDataset, max_frames: int = MAX_FRAMES) -> tuple[list[np.ndarray], list[int]]:
    """Every piece of every item of `ds`, in cache order: its motion padded to the downsample, and its item."""
    motions, owners = [], []
    for i in range(len(ds)):
        m = ds.motion(i)
        for s, e in pieces(len(m), max_frames):
            motions.append(pad_to_multiple(m[s:e]))
            owners.append(i)
    return motions, owners


@torch.no_grad()
def encode_split(vq: MotionVQ, ds: MotionDataset, max_frames: int = MAX_FRAMES, batch_size: int = 64,
                 device=None) -> TokenSet:
    """Encode every piece of every item; pieces of equal padded length share a batch (so no padding
    beyond the contract's repeat-last-frame ever reaches the convolutions)."""
    vq = vq.to(device)
    motions, owners = split_pieces(ds, max_frames)
    codes: list[np.ndarray | None] = [None] * len(motions)
    by_length: dict[int, list[int]] = {}
    for p, m in enumerate(motions):
        by_length.setdefault(len(m), []).append(p)
    batches = [idx[s:s + batch_size] for idx in by_length.values() for s in range(0, len(idx), batch_size)]
    for idx in tqdm(batches, desc="tokens", mininterval=5, disable=len(batches) < 20):
        x = torch.from_numpy(np.stack([motions[p] for p in idx])).to(device)
        out = vq.encode(x).cpu().numpy()
        for row, p in enumerate(idx):
            codes[p] = out[row].astype(np.int64)
    return TokenSet(codes, np.array(owners, np.int64), [ds.captions(i) for i in range(len(ds))])


def cache_path(data: str | Path, name: str) -> Path:
    return Path(data) / "cache" / "tokens" / f"{name}.npz"


def _save(path: Path, sets: dict[str, TokenSet], meta: dict) -> None:
    arrays = {"meta": np.array(json.dumps(meta))}
    for split, ts in sets.items():
        columns = meta["columns"]
        flat = np.concatenate([c.reshape(len(c), columns) for c in ts.codes]) if len(ts) else np.zeros((0, columns))
        arrays[f"{split}_codes"] = flat.astype(np.int16)
        arrays[f"{split}_lengths"] = ts.lengths().astype(np.int32)
        arrays[f"{split}_item"] = ts.item.astype(np.int32)
        arrays[f"{split}_captions"] = np.array(json.dumps(ts.captions, ensure_ascii=False))
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + ".tmp.npz")
    np.savez(tmp, **arrays)
    tmp.replace(path)


def _read(path: Path, splits) -> tuple[dict, dict[str, TokenSet]]:
    with np.load(path) as z:
        meta = json.loads(str(z["meta"]))
        sets = {}
        for split in splits:
            if f"{split}_codes" not in z:
                continue
            flat = z[f"{split}_codes"].astype(np.int64)
            if meta["columns"] == 1:
                flat = flat[:, 0]
            ends = np.cumsum(z[f"{split}_lengths"])
            sets[split] = TokenSet(list(np.split(flat, ends[:-1])) if len(ends) else [],
                                   z[f"{split}_item"].astype(np.int64), json.loads(str(z[f"{split}_captions"])))
    return meta, sets


def load(data: str | Path, tokenizer: str, checkpoints: str | Path, splits=SPLITS,
         max_frames: int = MAX_FRAMES, device=None) -> tuple[dict, dict[str, TokenSet]]:
    """(meta, {split: TokenSet}) from the cache, encoding first when the cache is missing or stale."""
    ckpt = resolve(tokenizer, checkpoints)   # a path, or a run name under `checkpoints` (final.pt, else latest.pt)
    digest = sha256_file(ckpt)
    vq, state = load_tokenizer(ckpt)
    name = state["config"].get("name") or ckpt.parent.name
    path = cache_path(data, name)
    if path.exists():
        meta, sets = _read(path, splits)
        if meta["sha256"] == digest and meta["max_frames"] == max_frames and all(s in sets for s in splits):
            return meta, sets
    meta = {"tokenizer": name, "checkpoint": str(ckpt), "sha256": digest, "step": int(state.get("step", 0)),
            "kind": vq.config.kind, "columns": int(vq.columns), "codebook_size": vq.config.codebook_size,
            "downsample": DOWNSAMPLE, "max_frames": max_frames, "max_tokens": max_frames // DOWNSAMPLE}
    every = list(dict.fromkeys([*SPLITS, *splits]))    # all splits in one go: the next run may want test
    print(f"[tokens] encoding {', '.join(every)} with {name} (step {meta['step']}) -> {path}")
    sets = {split: encode_split(vq, MotionDataset(data, split), max_frames, device=device) for split in every}
    _save(path, sets, meta)
    return meta, {split: sets[split] for split in splits}


def main(argv: list[str] | None = None) -> None:
    from ..paths import CHECKPOINTS_DIR, DEFAULT_DATA_DIR

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--tokenizer", required=True, help="checkpoint path or run name under --checkpoints")
    p.add_argument("--data", default=str(DEFAULT_DATA_DIR))
    p.add_argument("--checkpoints", default=str(CHECKPOINTS_DIR))
    p.add_argument("--splits", nargs="+", default=list(SPLITS))
    p.add_argument("--threads", type=int, default=None)
    args = p.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    meta, sets = load(args.data, args.tokenizer, args.checkpoints, args.splits)
    for split, ts in sets.items():
        lengths = ts.lengths()
        print(f"[tokens] {meta['tokenizer']} {split}: {len(ts)} pieces of {len(ts.captions)} items, "
              f"{int(lengths.sum())} steps x {meta['columns']} columns, mean length "
              f"{lengths.mean() if len(lengths) else 0:.1f}")


if __name__ == "__main__":
    main()
