"""One rank of test_train_loop's two-rank CPU run of loop.run on a toy task. Its clock runs
`minutes_per_step` minutes per training step, so each rank's own time budget runs out at another step.

    python _ddp_loop_worker.py OUT_DIR MINUTES_PER_STEP     (env: RANK, LOCAL_RANK, WORLD_SIZE, MASTER_*)
"""
import json
import sys
from pathlib import Path
from types import SimpleNamespace

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "export"))

import torch  # noqa: E402

from motionscribe.train import loop  # noqa: E402
from motionscribe.train.runtime import setup  # noqa: E402


class Toy(torch.nn.Linear):
    def __init__(self):
        super().__init__(4, 1)

    def parameter_count(self) -> int:
        return sum(p.numel() for p in self.parameters())


class ToyTask:
    def __init__(self):
        self.model, self.steps = Toy(), 0

    def describe(self) -> str:
        return "toy"

    def sample(self, rng):
        self.steps += 1
        x = torch.randn(8, 4)
        return [{"x": x, "y": x.sum(1, keepdim=True), "count": 8}]

    def loss(self, model, batch):
        return {"loss": ((model(batch["x"]) - batch["y"]) ** 2).sum(), "correct": 0}

    def validate(self, model):
        return {}


def main(out: Path, minutes_per_step: float) -> None:
    torch.set_num_threads(1)
    rt = setup(ddp=True)
    task = ToyTask()
    loop.time = SimpleNamespace(monotonic=lambda: task.steps * minutes_per_step * 60)   # loop's clock only
    config = {"name": "toy", "train": {**loop.DEFAULTS, "steps": 20, "warmup": 2, "val_every": 1000,
                                       "checkpoint_every_s": 1e9}}
    args = SimpleNamespace(runs=str(out / "runs"), checkpoints=str(out / "ckpt"), max_minutes=5)
    final = loop.run(task, config, args, rt, "toy")
    (out / f"rank{rt.rank}.json").write_text(json.dumps({"steps": task.steps, "final": final is not None}))
    rt.close()


if __name__ == "__main__":
    main(Path(sys.argv[1]), float(sys.argv[2]))
