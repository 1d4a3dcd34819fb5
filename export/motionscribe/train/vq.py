"""Train one motion tokenizer (conv1d | conv2d | joint2d) on random 64-frame windows.

    cd export && uv run python -m motionscribe.train.vq --config configs/vq_conv2d.json
    torchrun --nproc_per_node 4 -m motionscribe.train.vq --config configs/vq_conv2d.json --ddp

The config's "train" block holds the schedule; `--set train.steps=2000` overrides any key. Progress is a
tqdm bar; the run resumes from runs/<name>/full.pt (same machine) or checkpoints/<name>/latest.pt
(committed, weights only) when started again with the same name.
"""
from __future__ import annotations

import argparse
import json
import math
import random
import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from ..data.dataset import MotionDataset
from ..models.vq import DOWNSAMPLE, build_tokenizer
from .runtime import Checkpointer, load_config, seed_everything, setup, unwrap

EXPORT_DIR = Path(__file__).resolve().parents[2]
REPO_DIR = EXPORT_DIR.parent

TRAIN_DEFAULTS = {
    "steps": 20000, "batch": 64, "window": 64, "lr": 2e-4, "weight_decay": 0.0, "warmup": 500,
    "rewarm": 200, "final_lr_fraction": 0.1, "grad_clip": 1.0, "seed": 0, "val_every": 1000,
    "val_windows": 512, "checkpoint_every_s": 300,
}


def joint_stats(ds: MotionDataset, max_frames: int = 200_000, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Per-joint mean/std of the training frames (motion units), from a seeded sample of clips."""
    rng = random.Random(seed)
    order = list(range(len(ds)))
    rng.shuffle(order)
    chunks, n = [], 0
    for i in order:
        m = ds.motion(i)
        chunks.append(m)
        n += len(m)
        if n >= max_frames:
            break
    frames = np.concatenate(chunks)
    return frames.mean(0), frames.std(0)


def learning_rate(step: int, train: dict, warm_from: int) -> float:
    """Linear warm-up (again after a resume without optimizer state), then cosine to final_lr_fraction."""
    base = train["lr"]
    warm = train["warmup"] if warm_from == 0 else train["rewarm"]
    if step - warm_from < warm:
        return base * (step - warm_from + 1) / warm
    progress = min(1.0, step / max(1, train["steps"]))
    low = train["final_lr_fraction"]
    return base * (low + (1 - low) * 0.5 * (1 + math.cos(math.pi * progress)))


@torch.no_grad()
def validate(model, ds: MotionDataset, train: dict, device: torch.device) -> dict:
    """MPJPE (motion units) over a fixed, seeded set of validation windows."""
    model.eval()
    rng = random.Random(1234)
    x, _, _ = ds.random_windows(rng, train["val_windows"], train["window"])
    errors = []
    for chunk in torch.from_numpy(x).split(128):
        chunk = chunk.to(device)
        recon = unwrap(model).decode(unwrap(model).encode(chunk))
        errors.append((recon - chunk).norm(dim=-1).mean().item())
    model.train()
    return {"val_mpjpe": float(np.mean(errors))}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--config", required=True)
    p.add_argument("--data", default=str(REPO_DIR / "data" / "bandai"))
    p.add_argument("--name", help="run name (default: the config's name)")
    p.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="config overrides")
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--device", default=None, help="cpu | cuda | cuda:N (default: cuda when present)")
    p.add_argument("--ddp", action="store_true", help="join the torchrun process group")
    p.add_argument("--max-minutes", type=float, default=None, help="stop (with a checkpoint) after this long")
    p.add_argument("--runs", default=str(REPO_DIR / "runs"), help="full checkpoints and logs (git-ignored)")
    p.add_argument("--checkpoints", default=str(EXPORT_DIR / "checkpoints"), help="small committed checkpoints")
    args = p.parse_args(argv)

    config = load_config(args.config, args.set)
    train = {**TRAIN_DEFAULTS, **config.get("train", {})}
    config["train"] = train
    name = args.name or config["name"]
    rt = setup(args.ddp, args.threads, args.device)
    seed_everything(train["seed"] + rt.rank)

    train_ds = MotionDataset(args.data, "train")
    val_ds = MotionDataset(args.data, "val")
    model = build_tokenizer({k: v for k, v in config.items() if k != "train"})
    mean, std = joint_stats(train_ds, seed=train["seed"])
    model.set_normalisation(mean, std)
    model = rt.wrap(model)
    optimizer = torch.optim.AdamW(model.parameters(), lr=train["lr"], weight_decay=train["weight_decay"],
                                  betas=(0.9, 0.99))
    ckpt = Checkpointer(Path(args.runs) / name, Path(args.checkpoints) / name, train["checkpoint_every_s"])
    start, full_state = ckpt.resume(model, optimizer)
    warm_from = 0 if (start == 0 or full_state) else start
    if rt.is_main:
        params = unwrap(model).parameter_count()
        print(f"[{name}] {config['kind']} K={config['codebook_size']} params={params:,} device={rt.device} "
              f"world={rt.world_size} start_step={start} data={len(train_ds)} train items")

    rng = random.Random(train["seed"] * 1000 + rt.rank + start)
    log_path = Path(args.runs) / name / "log.jsonl"
    log_path.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    bar = tqdm(range(start, train["steps"]), initial=start, total=train["steps"], disable=not rt.is_main,
               desc=name, dynamic_ncols=True, mininterval=5)
    step = start
    for step in bar:
        for group in optimizer.param_groups:
            group["lr"] = learning_rate(step, train, warm_from)
        x, _, _ = train_ds.random_windows(rng, train["batch"], train["window"])
        out = model(torch.from_numpy(x).to(rt.device))
        optimizer.zero_grad(set_to_none=True)
        out["loss"].backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), train["grad_clip"])
        optimizer.step()
        if step % 50 == 0 and rt.is_main:
            bar.set_postfix(loss=f"{out['loss'].item():.4f}", ppl=f"{out['perplexity'].item():.1f}",
                            used=f"{out['usage'].item():.2f}")
        if rt.is_main and ((step + 1) % train["val_every"] == 0 or step + 1 == train["steps"]):
            record = {"step": step + 1, "loss": out["loss"].item(), "recon": out["recon_loss"].item(),
                      "perplexity": out["perplexity"].item(), "usage": out["usage"].item(),
                      "minutes": (time.monotonic() - t0) / 60, **validate(model, val_ds, train, rt.device)}
            with log_path.open("a") as f:
                f.write(json.dumps(record) + "\n")
            bar.write(json.dumps(record))
        if rt.is_main and ckpt.due():
            ckpt.save(model, optimizer, step + 1, config)
        if args.max_minutes and (time.monotonic() - t0) / 60 >= args.max_minutes:
            if rt.is_main:
                ckpt.save(model, optimizer, step + 1, config)
                bar.write(f"[{name}] time budget reached at step {step + 1}; resume by running the same command")
            rt.close()
            return
    if rt.is_main:
        ckpt.save(model, optimizer, train["steps"], config)
        path = ckpt.save_final(model, train["steps"], config, {"downsample": DOWNSAMPLE})
        print(f"[{name}] done: {path}")
    rt.close()


if __name__ == "__main__":
    main()
