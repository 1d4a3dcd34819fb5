"""Tiny random tokenizer checkpoints for tests, saved the way train/vq.py saves them (weights, step, config)."""
import torch

from motionscribe.models.vq import build_tokenizer
from motionscribe.paths import CONFIG_DIR
from motionscribe.train.runtime import load_config


def tokenizer_checkpoint(folder, name, step=1):
    """A seeded random tokenizer of configs/<name>.json at `step`, as folder/<name>.pt."""
    torch.manual_seed(0)
    config = load_config(CONFIG_DIR / f"{name}.json")
    model = build_tokenizer({k: v for k, v in config.items() if k != "train"})
    path = folder / f"{name}.pt"
    torch.save({"model": model.state_dict(), "step": step, "config": config}, path)
    return path
