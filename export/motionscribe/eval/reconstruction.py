"""Tokenizer reconstruction on the test split, as the 2CM-GPT paper's Tables 1-3.

    cd export && uv run python -m motionscribe.eval.reconstruction \
        --tokenizer conv1d=checkpoints/vq_conv1d/final.pt --tokenizer conv2d=checkpoints/vq_conv2d/final.pt ... \
        --out results/reconstruction.json
    uv run python -m motionscribe.eval.tables results/reconstruction.json     # -> docs/results/reconstruction.md

Every test clip of 16 frames or more (mirrors included, trimmed to a multiple of 4 frames) goes through encode -> decode. MPJPE is the
mean joint distance in motion units (the subject's body height) and in pixels of a 512-pixel frame in which
the body height spans 80% of the frame (409.6 px a unit). FID and Diversity use each tokenizer's encoder as
the feature extractor (pre-quantisation latents, mean-pooled over time and columns), computed over
non-overlapping 64-frame windows; every model is measured with every extractor, plus the ground-truth row.
"""
from __future__ import annotations

import argparse
import datetime
import json
from pathlib import Path

import numpy as np
import torch

from ..checkpoints import load_tokenizer
from ..data.dataset import MotionDataset
from ..models.vq import DOWNSAMPLE, MotionVQ
from ..paths import DEFAULT_DATA_DIR
from ..skeleton import JOINTS
from ..train.tokens import pad_to_multiple
from .metrics import diversity, fid, mean_and_interval
from ..version import code_version

PIXELS_PER_UNIT = 512 * 0.8
WINDOW = 64


def trim_to_downsample(motion: np.ndarray) -> np.ndarray:
    """The first floor(T / 4) * 4 frames: clips are trimmed, not padded, so every frame is compared."""
    return motion[: len(motion) // DOWNSAMPLE * DOWNSAMPLE]


def joint_errors(recon: np.ndarray, motion: np.ndarray) -> np.ndarray:
    """[T, 18] Euclidean (x, y) distances in motion units; MPJPE is their mean (times PIXELS_PER_UNIT in px)."""
    return np.linalg.norm(recon - motion, axis=-1)


@torch.no_grad()
def reconstruct(model: MotionVQ, motion: np.ndarray) -> np.ndarray:
    x = torch.from_numpy(motion[None])
    return model.decode(model.encode(x))[0].numpy()


def round_trip(model: MotionVQ, motion: np.ndarray) -> np.ndarray:
    """The whole motion through the tokens, same length out: padded with its last frame to a multiple of
    4 (as a generator makes ceil(T / 4) tokens and is cut to T frames), then cut back."""
    padded = pad_to_multiple(motion)
    return reconstruct(model, np.ascontiguousarray(padded, dtype=np.float32))[: len(motion)]


@torch.no_grad()
def features(model: MotionVQ, windows: np.ndarray, batch: int = 256) -> np.ndarray:
    """[W, 64, 18, 2] -> [W, D]: the encoder's latents before quantisation, mean-pooled."""
    out = []
    for chunk in torch.from_numpy(windows).split(batch):
        z = model.encode_latents(model.normalise(chunk))  # [B, N, C, D]
        out.append(z.mean(dim=(1, 2)).numpy())
    return np.concatenate(out)


def split_windows(motions: list[np.ndarray]) -> np.ndarray:
    """Non-overlapping 64-frame windows of every clip long enough to hold one."""
    chunks = [m[s : s + WINDOW] for m in motions for s in range(0, len(m) - WINDOW + 1, WINDOW)]
    return np.stack(chunks).astype(np.float32)


def evaluate(tokenizers: dict[str, MotionVQ], ds: MotionDataset, repeats: int = 20, pairs: int = 300,
             seed: int = 0, own_extractor_only: bool = False) -> dict:
    """own_extractor_only: FID/Diversity of each reconstruction with its own encoder only (for ablations)."""
    motions = [ds.motion(i) for i in range(len(ds))]
    motions = [trim_to_downsample(m) for m in motions if len(m) >= 4 * DOWNSAMPLE]
    real_windows = split_windows(motions)
    rows: dict[str, dict] = {}
    recon_windows: dict[str, np.ndarray] = {"ground truth": real_windows}
    for name, model in tokenizers.items():
        errors, per_joint, frames = 0.0, np.zeros(len(JOINTS)), 0
        recons = []
        for m in motions:
            r = reconstruct(model, m)
            d = joint_errors(r, m)  # [T, 18]
            errors += d.sum()
            per_joint += d.sum(0)
            frames += len(m)
            recons.append(r)
        recon_windows[name] = split_windows(recons)
        tokens = np.concatenate([model.encode(torch.from_numpy(w[None])).numpy().reshape(-1)
                                 for w in real_windows[:: max(1, len(real_windows) // 400)]])
        counts = np.bincount(tokens, minlength=model.config.codebook_size)
        p = counts / counts.sum()
        rows[name] = {
            "kind": model.config.kind,
            "codebook_size": model.config.codebook_size,
            "columns": model.columns,
            "parameters": int(model.parameter_count()),
            "mpjpe": float(errors / (frames * len(JOINTS))),
            "mpjpe_px": float(errors / (frames * len(JOINTS)) * PIXELS_PER_UNIT),
            "per_joint_mpjpe": dict(zip(JOINTS, (per_joint / frames).tolist())),
            "codebook_perplexity": float(np.exp(-(p[p > 0] * np.log(p[p > 0])).sum())),
            "codebook_used": float((counts > 0).mean()),
        }
    extractors = {}
    for ex_name, extractor in tokenizers.items():
        real = features(extractor, real_windows)
        cols = {}
        for row_name, windows in recon_windows.items():
            if own_extractor_only and row_name not in ("ground truth", ex_name):
                continue
            feats = features(extractor, windows)
            fids, divs = [], []
            for r in range(repeats):
                rng = np.random.default_rng(seed + r)
                # FID on a bootstrap resample each repeat, so the interval reflects sampling noise
                pick = rng.integers(0, len(feats), len(feats))
                fids.append(fid(feats[pick], real))
                divs.append(diversity(feats, pairs, rng))
            (fm, fi), (dm, di) = mean_and_interval(fids), mean_and_interval(divs)
            cols[row_name] = {"fid": fm, "fid_ci": fi, "diversity": dm, "diversity_ci": di}
        extractors[ex_name] = cols
    return {"rows": rows, "by_extractor": extractors, "clips": len(motions), "windows": int(len(real_windows))}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--tokenizer", action="append", required=True, metavar="NAME=CHECKPOINT")
    p.add_argument("--data", default=str(DEFAULT_DATA_DIR))
    p.add_argument("--split", default="test")
    p.add_argument("--repeats", type=int, default=20)
    p.add_argument("--out", required=True)
    p.add_argument("--title", default="Tokenizer reconstruction")
    p.add_argument("--own-extractor-only", action="store_true",
                   help="FID/Diversity with each tokenizer's own encoder only (the ablation table needs no more)")
    args = p.parse_args(argv)
    torch.set_num_threads(max(1, torch.get_num_threads()))
    tokenizers, steps = {}, {}
    for item in args.tokenizer:
        name, _, path = item.partition("=")
        tokenizers[name], state = load_tokenizer(path)
        steps[name] = int(state.get("step", -1))
    ds = MotionDataset(args.data, args.split)
    result = evaluate(tokenizers, ds, repeats=args.repeats, own_extractor_only=args.own_extractor_only)
    for name, row in result["rows"].items():
        row["steps"] = steps[name]
    document = {"title": args.title, "split": args.split, "code_version": code_version(),
                "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                "pixels_per_unit": PIXELS_PER_UNIT, "checkpoints": dict(i.partition("=")[::2] for i in args.tokenizer),
                **result}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(document, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
