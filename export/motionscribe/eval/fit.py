"""Underfitting or overfitting? A generator checkpoint's validation loss, in eval mode, on the val split and
on as many training pieces (evenly spaced through the split), with the trainer's own fixed captions and
fixed masks. Equal losses mean the model has not learnt its training data any better than unseen data:
more capacity or steps, not more regularisation, is what it lacks.

    cd export && uv run python -m motionscribe.eval.fit --threads 2 \
        checkpoints/masked_joint2d_c6/final.pt checkpoints/ar_conv2d/final.pt

Each checkpoint's entry (keyed `name@step`) is merged into --out (default results/fit.json).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from ..train import ar as train_ar
from ..train import masked as train_masked
from ..train import textcache, tokens
from ..paths import CHECKPOINTS_DIR, DEFAULT_DATA_DIR, RESULTS_DIR
from ..checkpoints import check_pair, load_generator

TASKS = {
    "masked": (train_masked.MaskedTask, train_masked.TRAIN_DEFAULTS),
    "autoregressive": (train_ar.ARTask, train_ar.TRAIN_DEFAULTS),
}


def evenly_spaced(ts: tokens.TokenSet, count: int) -> tokens.TokenSet:
    """`count` pieces spread evenly through the split, each with its own item's captions."""
    count = min(count, len(ts))
    picked = [i * len(ts) // count for i in range(count)]
    return tokens.TokenSet([ts.codes[i] for i in picked], ts.item[picked], ts.captions)


def fit_report(path: str | Path, data: str | Path, checkpoints: str | Path) -> tuple[str, dict]:
    model, ckpt = load_generator(path)
    task_cls, defaults = TASKS[ckpt["kind"]]
    meta, sets = tokens.load(data, ckpt["tokenizer"], checkpoints, ("train", "val"))
    check_pair(meta, ckpt, generator_name=str(path), tokenizer_name=f"{checkpoints}/{ckpt['tokenizer']}")
    texts = {split: textcache.ensure(data, split) for split in ("train", "val")}
    train = {**defaults, **ckpt["config"]["train"]}
    subset = evenly_spaced(sets["train"], len(sets["val"]))
    with torch.no_grad():
        val = task_cls(model, train, sets, texts, "cpu").validate(model)
        on_train = task_cls(model, train, {"train": sets["train"], "val": subset},
                            {"train": texts["train"], "val": texts["train"]}, "cpu").validate(model)
    entry = {"checkpoint": str(path), "kind": ckpt["kind"], "step": int(ckpt["step"]),
             "dropout": ckpt["config"].get("dropout"), "pieces": len(subset),
             "val": val, "train": on_train, "train_minus_val_loss": on_train["val_loss"] - val["val_loss"]}
    return f"{ckpt['config']['name']}@{ckpt['step']}", entry


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("checkpoint", nargs="+")
    p.add_argument("--data", default=str(DEFAULT_DATA_DIR))
    p.add_argument("--checkpoints", default=str(CHECKPOINTS_DIR),
                   help="where the tokenizers the generators name are looked up")
    p.add_argument("--out", default=str(RESULTS_DIR / "fit.json"))
    p.add_argument("--threads", type=int, default=1)
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    out = Path(args.out)
    results = json.loads(out.read_text()) if out.exists() else {}
    for path in args.checkpoint:
        key, entry = fit_report(path, args.data, args.checkpoints)
        results[key] = entry
        print(f"[fit] {key}: loss train {entry['train']['val_loss']:.3f} / val {entry['val']['val_loss']:.3f} "
              f"over {entry['pieces']} pieces each")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(dict(sorted(results.items())), indent=1) + "\n")


if __name__ == "__main__":
    main()
