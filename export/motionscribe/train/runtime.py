"""What every training run needs besides its model: device, optional DDP, seeding, checkpoints.

The same script runs on a 2-core laptop, one GPU, or several GPUs under torchrun:
  python -m motionscribe.train.vq --config ...            # CPU or one GPU, picked automatically
  torchrun --nproc_per_node 4 -m motionscribe.train.vq --config ... --ddp
"""
from __future__ import annotations

import json
import os
import random
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist

from ..checkpoints import read


@dataclass
class Runtime:
    device: torch.device
    rank: int = 0
    world_size: int = 1
    local_rank: int = 0

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    @property
    def distributed(self) -> bool:
        return self.world_size > 1

    def wrap(self, model: torch.nn.Module) -> torch.nn.Module:
        model.to(self.device)
        if not self.distributed:
            return model
        ids = [self.local_rank] if self.device.type == "cuda" else None
        return torch.nn.parallel.DistributedDataParallel(model, device_ids=ids)

    def mean(self, value: float) -> float:
        """Average a scalar over ranks (for logging)."""
        if not self.distributed:
            return value
        t = torch.tensor([value], device=self.device, dtype=torch.float64)
        dist.all_reduce(t)
        return (t / self.world_size).item()

    def close(self) -> None:
        if self.distributed and dist.is_initialized():
            dist.destroy_process_group()


def setup(ddp: bool = False, threads: int | None = None, device: str | None = None) -> Runtime:
    """Pick CUDA when present, else CPU; join the torchrun process group when asked."""
    if threads:
        torch.set_num_threads(threads)
    if ddp:
        if "LOCAL_RANK" not in os.environ:
            raise SystemExit("--ddp needs torchrun (LOCAL_RANK is not set): torchrun --nproc_per_node N -m ...")
        local_rank = int(os.environ["LOCAL_RANK"])
        use_cuda = torch.cuda.is_available() and device != "cpu"
        if use_cuda:
            torch.cuda.set_device(local_rank)
        dist.init_process_group(backend="nccl" if use_cuda else "gloo")
        dev = torch.device(f"cuda:{local_rank}" if use_cuda else "cpu")
        return Runtime(dev, dist.get_rank(), dist.get_world_size(), local_rank)
    if device:
        return Runtime(torch.device(device))
    return Runtime(torch.device("cuda" if torch.cuda.is_available() else "cpu"))


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def load_config(path: str | Path, overrides: list[str] | None = None,
                known: dict[str, set[str]] | None = None) -> dict:
    """A JSON config with `key.sub=value` overrides from the command line (values parsed as JSON).
    `known` maps each checked block ("" the top level, "train", ...) to its keys: any other key, in the
    file or an override, stops with a message naming it (keys starting with "_" are notes)."""
    config = json.loads(Path(path).read_text())
    for block in known or {}:
        for key in (config if block == "" else config.get(block, {})):
            _check_key(f"{block}.{key}" if block else key, known, str(path))
    for item in overrides or []:
        key, _, raw = item.partition("=")
        if known:
            _check_key(key, known, f"--set {item}")
        try:
            value = json.loads(raw)
        except json.JSONDecodeError:
            value = raw
        node = config
        *parents, leaf = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return config


def _check_key(key: str, known: dict[str, set[str]], where: str) -> None:
    block, _, leaf = key.rpartition(".")
    if leaf.startswith("_") or leaf in known.get(block, ()):
        return
    names = known.get(block, known.get("", set()))
    raise SystemExit(f"{where}: unknown key {key} (known: {', '.join(sorted(names))})")


def unwrap(model: torch.nn.Module) -> torch.nn.Module:
    return model.module if hasattr(model, "module") else model


class Checkpointer:
    """Two checkpoints per run.

    full  (runs/<name>/full.pt, git-ignored): model + optimizer + RNG, to resume on the same machine.
    small (<small_dir>/latest.pt, committed): model weights and step only, so a run can resume on a
          fresh machine in a later session; the optimizer moments are rebuilt (a short warm-up covers it).
    final (<small_dir>/final.pt, committed): the finished weights; a finished run keeps only this one.
    """

    def __init__(self, run_dir: Path, small_dir: Path, every_s: float = 300.0):
        self.run_dir, self.small_dir, self.every_s = Path(run_dir), Path(small_dir), every_s
        self._last = time.monotonic()

    def due(self) -> bool:
        return time.monotonic() - self._last >= self.every_s

    def save(self, model: torch.nn.Module, optimizer: torch.optim.Optimizer, step: int, config: dict) -> None:
        self._last = time.monotonic()
        weights = {k: v.detach().cpu() for k, v in unwrap(model).state_dict().items()}
        full = {"model": weights, "optimizer": optimizer.state_dict(), "step": step, "config": config,
                "rng": {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()}}
        _atomic_save(full, self.run_dir / "full.pt")
        _atomic_save({"model": weights, "step": step, "config": config}, self.small_dir / "latest.pt")

    def save_final(self, model: torch.nn.Module, step: int, config: dict, extra: dict | None = None) -> Path:
        weights = {k: v.detach().cpu() for k, v in unwrap(model).state_dict().items()}
        path = self.small_dir / "final.pt"
        _atomic_save({"model": weights, "step": step, "config": config, **(extra or {})}, path)
        return path

    def resume_source(self) -> Path | None:
        """The checkpoint `resume` would load: full.pt (same machine), else latest.pt, else final.pt (a
        finished run commits final.pt only, latest.pt is deleted to keep the repo small)."""
        for path in (self.run_dir / "full.pt", self.small_dir / "latest.pt", self.small_dir / "final.pt"):
            if path.exists():
                return path
        return None

    def resume(self, model: torch.nn.Module, optimizer: torch.optim.Optimizer) -> tuple[int, bool]:
        """Returns (step to continue from, whether optimizer state was restored)."""
        path = self.resume_source()
        if path is None:
            return 0, False
        state = read(path)
        try:
            unwrap(model).load_state_dict(state["model"])
        except RuntimeError as err:
            reason = str(err).split("\n\t")[1] if "\n\t" in str(err) else str(err)
            raise SystemExit(f"{path} holds a model of another shape than the config describes ({reason.strip()}); "
                             f"start a new run with --name, or move that checkpoint away") from None
        if path.name != "full.pt":
            return int(state["step"]), False
        try:
            optimizer.load_state_dict(state["optimizer"])
        except ValueError as err:   # e.g. a tokenizer run saved before vq.py used loop.py's two AdamW groups
            print(f"{path}: its optimizer state does not fit ({err}); resuming from its weights only")
            return int(state["step"]), False
        torch.set_rng_state(state["rng"]["torch"])
        np.random.set_state(state["rng"]["numpy"])
        random.setstate(state["rng"]["python"])
        return int(state["step"]), True


def _atomic_save(obj: dict, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(obj, tmp)
    os.replace(tmp, path)
