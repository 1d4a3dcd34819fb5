"""Train one motion tokenizer (conv1d | conv2d | joint2d) on random 64-frame windows.

    cd export && uv run python -m motionscribe.train.vq --config configs/vq_conv2d.json
    torchrun --nproc_per_node 4 -m motionscribe.train.vq --config configs/vq_conv2d.json --ddp

The config's "train" block holds the schedule; `--set train.steps=2000` overrides any key. The step loop is
train/loop.py's: a tqdm bar, and the run resumes from runs/<name>/full.pt (same machine) or
checkpoints/<name>/latest.pt (committed, weights only) when started again with the same name.
"""
from __future__ import annotations

import random

import numpy as np
import torch

from ..data.dataset import MotionDataset
from ..models.vq import DOWNSAMPLE, VQConfig, build_tokenizer
from . import loop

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


class VQTask:
    """One step is one batch of random training windows; the model's own loss (reconstruction, velocity,
    commitment) is already a mean, so the batch counts as one target."""
    step_log = {"loss": "loss", "recon": "recon_loss", "perplexity": "perplexity", "usage": "usage"}

    def __init__(self, config: dict, train: dict, data: str, device):
        self.train, self.device = train, device
        self.train_ds, self.val_ds = MotionDataset(data, "train"), MotionDataset(data, "val")
        self.model = build_tokenizer(VQConfig.from_dict(config))
        self.model.set_normalisation(*joint_stats(self.train_ds, seed=train["seed"]))

    def describe(self) -> str:
        cfg = self.model.config
        return f"{cfg.kind} K={cfg.codebook_size} data={len(self.train_ds)} train items"

    def sample(self, rng: random.Random) -> list[dict]:
        x, _, _ = self.train_ds.random_windows(rng, self.train["batch"], self.train["window"])
        return [{"motion": torch.from_numpy(x).to(self.device), "count": 1}]

    def loss(self, model, batch: dict) -> dict:
        return model(batch["motion"])

    def validate(self, model) -> dict:
        """MPJPE (motion units) over a fixed, seeded set of validation windows."""
        x, _, _ = self.val_ds.random_windows(random.Random(1234), self.train["val_windows"], self.train["window"])
        errors = []
        for chunk in torch.from_numpy(x).split(128):
            chunk = chunk.to(self.device)
            errors.append((model.decode(model.encode(chunk)) - chunk).norm(dim=-1).mean().item())
        return {"val_mpjpe": float(np.mean(errors))}


def main(argv: list[str] | None = None) -> None:
    args, config, rt, name = loop.start(argv, __doc__, TRAIN_DEFAULTS, VQConfig, tokenizer=False)
    task = VQTask(config, config["train"], args.data, rt.device)
    loop.run(task, config, args, rt, name, {"downsample": DOWNSAMPLE})
    rt.close()


if __name__ == "__main__":
    main()
