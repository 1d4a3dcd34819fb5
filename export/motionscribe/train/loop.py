"""The step loop every training shares (vq.py, ar.py, masked.py, length.py): command line, strict
config keys, AdamW, warm-up + cosine schedule, tqdm progress, validation log, checkpoints, time budget
and resume.

A trainer hands `run` a task object with
    model                     the (unwrapped) network
    sample(rng) -> [batch]    one step's micro-batches: dicts of tensors on the device, each with "count"
                              (how many targets it scores); a step is split into micro-batches of similar
                              sequence length so short sequences are not padded to the longest of the step
    loss(model, batch)        {"loss": summed over the batch's targets, "correct": how many argmax hits}
    validate(model) -> dict   metrics on the validation split (called in eval mode, without gradients)
    describe() -> str         what the start-up line says about the data
    step_log (optional)       log name -> key of loss()'s output, summed over the micro-batches and divided
                              by their count like the loss (default: loss, and accuracy from "correct")
The step's loss is the sum over its micro-batches divided by their total count, so splitting a step
changes nothing but the padding.
"""
from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import math
import random
import time
from collections import Counter
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import torch
import torch.distributed as dist
from tqdm import tqdm

from ..checkpoints import read
from ..data.dataset import MotionDataset
from ..paths import CHECKPOINTS_DIR, DEFAULT_DATA_DIR, RUNS_DIR
from . import textcache, tokens
from .runtime import Checkpointer, Runtime, load_config, seed_everything, setup, unwrap

DEFAULTS = {
    "steps": 3000, "batch": 64, "lr": 3e-4, "weight_decay": 0.01, "warmup": 200, "rewarm": 100,
    "final_lr_fraction": 0.1, "grad_clip": 1.0, "seed": 0, "val_every": 250, "checkpoint_every_s": 300,
    "length_buckets": 1, "precision": "fp32",
}
ACCURACY_LOG = {"loss": "loss", "accuracy": "correct"}


def parser(doc: str, tokenizer: bool = True) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=doc.split("\n")[0])
    p.add_argument("--config", required=True)
    p.add_argument("--data", default=str(DEFAULT_DATA_DIR))
    if tokenizer:
        p.add_argument("--tokenizer", default=None,
                       help="tokenizer checkpoint path or run name under --checkpoints (default: the config's "
                            "train.tokenizer)")
    p.add_argument("--name", help="run name (default: the config's name)")
    p.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="config overrides")
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--device", default=None, help="cpu | cuda | cuda:N (default: cuda when present)")
    p.add_argument("--ddp", action="store_true", help="join the torchrun process group")
    p.add_argument("--max-minutes", type=float, default=None, help="stop (with a checkpoint) after this long")
    p.add_argument("--runs", default=str(RUNS_DIR), help="full checkpoints and logs (git-ignored)")
    p.add_argument("--checkpoints", default=str(CHECKPOINTS_DIR),
                   help="small committed checkpoints (and where tokenizer run names are looked up)")
    return p


def known_keys(config_class: type, defaults: dict) -> dict[str, set[str]]:
    """The keys a training config may hold: the model config's fields and "train" at the top level, the
    trainer's defaults in the train block (keys starting with "_" are notes, allowed anywhere)."""
    return {"": {f.name for f in dataclasses.fields(config_class)} | {"train"}, "train": set(defaults)}


def start(argv, doc: str, defaults: dict, config_class: type, tokenizer: bool = True):
    """Parse the command line, read the config (train block over `defaults`; a key neither the model
    config nor the trainer knows stops the run), set up device and seeds. Returns (args, config, rt, name)."""
    args = parser(doc, tokenizer).parse_args(argv)
    config = load_config(args.config, args.set, known_keys(config_class, defaults))
    config["train"] = {**defaults, **config.get("train", {})}
    if tokenizer and args.tokenizer:
        config["train"]["tokenizer"] = args.tokenizer
    rt = setup(args.ddp, args.threads, args.device)
    seed_everything(config["train"]["seed"] + rt.rank)
    return args, config, rt, args.name or config["name"]


def load_inputs(args, config: dict, rt: Runtime, splits=("train", "val")):
    """Token sets of the config's tokenizer and the text caches of `splits`; records what they came from
    in config["train"]["inputs"] (so a resume can tell when the tokens changed). Returns (meta, sets, texts)."""
    meta, sets = main_first(rt, lambda: tokens.load(args.data, config["train"]["tokenizer"], args.checkpoints,
                                                     splits, device=rt.device))
    texts = main_first(rt, lambda: {split: textcache.ensure(args.data, split) for split in splits})
    config["train"]["inputs"] = {**tokens_record(meta), "text_encoder": texts[splits[0]].meta["encoder"]}
    return meta, sets, texts


def tokens_record(meta: dict) -> dict:
    """What a checkpoint records of the token cache it trained on (`meta`): the tokenizer, and its checkpoint's
    sha256 (check_same_data, checkpoints.trained_on) and step."""
    return {"tokenizer": meta["tokenizer"], "tokenizer_sha256": meta["sha256"], "tokenizer_step": meta["step"]}


def main_first(rt: Runtime, build):
    """Run `build` on rank 0 first (it may write caches), then on the other ranks (which then only read)."""
    result = build() if rt.is_main else None
    if rt.distributed:
        dist.barrier()
    return build() if not rt.is_main else result


def optimizer_for(model: torch.nn.Module, train: dict) -> torch.optim.AdamW:
    """AdamW with weight decay on matrices and embeddings only (not on biases and LayerNorm gains)."""
    params = [p for p in model.parameters() if p.requires_grad]
    groups = [{"params": [p for p in params if p.dim() >= 2], "weight_decay": train["weight_decay"]},
              {"params": [p for p in params if p.dim() < 2], "weight_decay": 0.0}]
    return torch.optim.AdamW(groups, lr=train["lr"], betas=(0.9, 0.99))


def length_buckets(order_by: list[int], buckets: int) -> list[list[int]]:
    """Positions 0..n-1 sorted by `order_by` and cut into `buckets` near-equal runs (empty ones dropped)."""
    order = sorted(range(len(order_by)), key=lambda i: order_by[i])
    size = -(-len(order) // max(1, buckets))
    return [order[s:s + size] for s in range(0, len(order), size)]


def check_same_data(ckpt: Checkpointer, config: dict) -> None:
    """A run resumed on other tokens (the tokenizer was retrained) would silently learn garbage: the
    checkpoint resume() would load must have been trained on the same tokenizer checkpoint."""
    source = ckpt.resume_source()
    if source is None:
        return
    stored = read(source)["config"]["train"].get("inputs", {})
    now = config["train"].get("inputs", {})
    for key in ("tokenizer_sha256",):
        if stored.get(key) and now.get(key) and stored[key] != now[key]:
            raise SystemExit(f"{source} was trained on tokens of another tokenizer checkpoint ({key} "
                             f"{stored[key][:12]} != {now[key][:12]}); use another --name or remove that run")


def autocast(precision: str, device) -> "torch.autocast | nullcontext":
    """The forward pass's precision: "fp32", or "bf16" autocast (weights, optimizer and backward stay fp32;
    matmuls run in bfloat16, which CPUs with AMX / AVX512-BF16 and recent GPUs do about 1.5-2x faster)."""
    if precision == "fp32":
        return nullcontext()
    if precision != "bf16":
        raise SystemExit(f"train.precision is 'fp32' or 'bf16', not {precision!r}")
    return torch.autocast(device_type=torch.device(device).type, dtype=torch.bfloat16)


def learning_rate(step: int, train: dict, warm_from: int) -> float:
    """Linear warm-up (again after a resume without optimizer state), then cosine to final_lr_fraction."""
    base = train["lr"]
    warm = train["warmup"] if warm_from == 0 else train["rewarm"]
    if step - warm_from < warm:
        return base * (step - warm_from + 1) / warm
    progress = min(1.0, step / max(1, train["steps"]))
    low = train["final_lr_fraction"]
    return base * (low + (1 - low) * 0.5 * (1 + math.cos(math.pi * progress)))


def _step(model, task, micro: list[dict], rt: Runtime, precision: str = "fp32") -> dict:
    total = sum(int(b["count"]) for b in micro)
    names = getattr(task, "step_log", ACCURACY_LOG)
    sums = dict.fromkeys(names, 0.0)
    for i, batch in enumerate(micro):
        last = i == len(micro) - 1
        sync = nullcontext() if (last or not rt.distributed) else model.no_sync()
        with sync:
            with autocast(precision, rt.device):
                out = task.loss(model, batch)
            (out["loss"].float() / max(1, total)).backward()
        for name, key in names.items():
            value = out[key]
            sums[name] += value.item() if torch.is_tensor(value) else float(value)
    return {name: value / max(1, total) for name, value in sums.items()}


def _time_up(max_minutes: float | None, t0: float, rt: Runtime) -> bool:
    """Rank 0's clock decides for every rank, so no rank stops a step before the others (and hangs them)."""
    if not max_minutes:
        return False
    up = torch.tensor([float((time.monotonic() - t0) / 60 >= max_minutes)], device=rt.device)
    if rt.distributed:
        dist.broadcast(up, 0)
    return bool(up.item())


def run(task, config: dict, args, rt: Runtime, name: str, final_extra: dict | None = None) -> Path | None:
    """Train task.model to config["train"]["steps"]; returns the final checkpoint path (None when the
    time budget ran out first, or on ranks other than 0)."""
    train = config["train"]
    model = rt.wrap(task.model)
    optimizer = optimizer_for(model, train)
    ckpt = Checkpointer(Path(args.runs) / name, Path(args.checkpoints) / name, train["checkpoint_every_s"])
    check_same_data(ckpt, config)
    start, full_state = ckpt.resume(model, optimizer)
    warm_from = 0 if (start == 0 or full_state) else start
    if rt.is_main:
        print(f"[{name}] params={unwrap(model).parameter_count():,} device={rt.device} world={rt.world_size} "
              f"start_step={start} {task.describe()}")

    rng = random.Random(train["seed"] * 1000 + rt.rank + start)
    log_path = Path(args.runs) / name / "log.jsonl"
    log_path.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    bar = tqdm(range(start, train["steps"]), initial=start, total=train["steps"], disable=not rt.is_main,
               desc=name, dynamic_ncols=True, mininterval=5)
    model.train()
    for step in bar:
        for group in optimizer.param_groups:
            group["lr"] = learning_rate(step, train, warm_from)
        optimizer.zero_grad(set_to_none=True)
        stats = _step(model, task, task.sample(rng), rt, train.get("precision", "fp32"))  # vq has no key
        torch.nn.utils.clip_grad_norm_(model.parameters(), train["grad_clip"])
        optimizer.step()
        if step % 10 == 0 and rt.is_main:
            bar.set_postfix({name: f"{value:.4f}" for name, value in stats.items()})
        if rt.is_main and ((step + 1) % train["val_every"] == 0 or step + 1 == train["steps"]):
            model.eval()
            with torch.no_grad():
                val = task.validate(unwrap(model))
            model.train()
            record = {"step": step + 1, **stats, "lr": optimizer.param_groups[0]["lr"],
                      "minutes": (time.monotonic() - t0) / 60, **val}
            with log_path.open("a") as f:
                f.write(json.dumps(record) + "\n")
            bar.write(json.dumps(record))
        if rt.is_main and ckpt.due():
            ckpt.save(model, optimizer, step + 1, config)
        if _time_up(args.max_minutes, t0, rt) and step + 1 < train["steps"]:
            if rt.is_main:
                ckpt.save(model, optimizer, step + 1, config)
                bar.write(f"[{name}] time budget reached at step {step + 1}; resume by running the same command")
            return None
    if not rt.is_main:
        return None
    ckpt.save(model, optimizer, train["steps"], config)
    path = ckpt.save_final(model, train["steps"], config, final_extra)
    print(f"[{name}] done: {path}")
    return path


def content_weights(contents: list[str], balance: float) -> list[float]:
    """Sampling weight of each piece (`contents`: its content label): its content's piece count to the
    power -balance. 0 draws pieces uniformly (each content as often as the data holds it), 1 draws every
    content equally often; between, the rare contents are drawn more often without repeating their few
    clips as often as the common ones."""
    counts = Counter(contents)
    return [counts[c] ** -balance for c in contents]


class TokenTask:
    """What the tasks over token caches (ar, masked, length) are built from; each adds describe, sample,
    loss and validate."""

    def __init__(self, model, train: dict, sets: dict[str, tokens.TokenSet], texts: dict[str, textcache.TextCache],
                 device):
        self.model, self.train, self.device = model, train, device
        self.cfg = model.config
        self.sets, self.texts = sets, texts
        self._cum_weights: list[float] | None = None

    def balance_contents(self, contents: list[str]) -> None:
        """Draw training pieces by train.balance over their items' content labels (`contents`: one per item
        of the train split); see content_weights."""
        per_piece = content_weights([contents[int(i)] for i in self.sets["train"].item], self.train["balance"])
        self._cum_weights = list(itertools.accumulate(per_piece))

    def draw(self, rng: random.Random) -> list[int]:
        """One step's train pieces (train.batch indices): uniform, or by content when balance_contents ran."""
        n = len(self.sets["train"])
        if self._cum_weights is None:
            return [rng.randrange(n) for _ in range(self.train["batch"])]
        return rng.choices(range(n), cum_weights=self._cum_weights, k=self.train["batch"])


@dataclass
class Trainer:
    """What tells the trainings on token caches apart (ar, masked, length); `main_for` runs one."""
    kind: str                       # the final checkpoint's "kind"
    config: type                    # the model config (a models.config.JsonConfig dataclass)
    model: type                     # model(config)
    task: type                      # a TokenTask subclass
    defaults: dict                  # the train block's keys and their defaults
    wants: Callable[[object], dict]  # config -> what the token cache's meta must say (columns, K, ...)


def main_for(trainer: Trainer, argv: list[str] | None, doc: str) -> Path | None:
    """The command line of a training on token caches: config, tokens and texts, task, loop."""
    args, config, rt, name = start(argv, doc, trainer.defaults, trainer.config)
    cfg = trainer.config.from_dict(config)
    meta, sets, texts = load_inputs(args, config, rt)
    wanted = trainer.wants(cfg)
    if any(meta[key] != value for key, value in wanted.items()):
        gives = ", ".join(f"{key}={meta[key]}" for key in wanted)
        raise SystemExit(f"{name}: tokenizer {meta['tokenizer']} gives {gives}; the config wants "
                         + ", ".join(f"{key}={value}" for key, value in wanted.items()))
    model = trainer.model(cfg)
    task = trainer.task(model, config["train"], sets, texts, rt.device)
    if config["train"].get("balance", 0):
        train_items = MotionDataset(args.data, "train")
        task.balance_contents([train_items.labels(i)[0] for i in range(len(train_items))])
    special = {"special_tokens": cfg.special_tokens} if hasattr(cfg, "special_tokens") else {}
    path = run(task, config, args, rt, name, {"kind": trainer.kind, **special, **config["train"]["inputs"],
                                              "parameters": model.parameter_count()})
    rt.close()
    return path
