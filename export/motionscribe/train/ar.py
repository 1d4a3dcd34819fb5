"""Train the autoregressive generator (ARTransformer) over one-column motion tokens (conv2d or conv1d).

    cd export && uv run python -m motionscribe.train.ar --config configs/ar_conv2d.json
    uv run python -m motionscribe.train.ar --config configs/ar_conv1d.json --max-minutes 25 --threads 2
    torchrun --nproc_per_node 4 -m motionscribe.train.ar --config configs/ar_conv2d.json --ddp

Teacher forcing on [begin, c_0 .. c_{n-1}] -> [c_0 .. c_{n-1}, end], so the model learns when to stop.
As in T2M-GPT, a share (train.corruption) of the input codes is replaced by random codes (the targets
stay), so the model learns to continue from its own imperfect samples. For classifier-free guidance a
share (train.cond_drop) of the rows gets an all-zero text_mask: the contract's unconditional row, which
reads only the learned null slot. Token and text caches are built on first use (train/tokens.py,
train/textcache.py). Resumes like every training (train/loop.py); --set train.steps=... overrides the schedule.
"""
from __future__ import annotations

import random

import torch
import torch.nn.functional as F

from ..models.ar.transformer import ARConfig, ARTransformer, make_ar_batch
from ..models.attention import drop_text
from . import loop
from .textcache import TextCache

TRAIN_DEFAULTS = {**loop.DEFAULTS, "tokenizer": "vq_conv2d", "corruption": 0.3, "cond_drop": 0.1,
                  "length_buckets": 2, "val_batch": 128, "balance": 0.0}


def corrupt(inputs: torch.Tensor, cfg: ARConfig, share: float) -> torch.Tensor:
    """Replace each code of `inputs` (never begin/pad) by a uniformly random code with probability `share`."""
    if share <= 0:
        return inputs
    hit = (torch.rand(inputs.shape, device=inputs.device) < share) & (inputs < cfg.codebook_size)
    noise = torch.randint(0, cfg.codebook_size, inputs.shape, device=inputs.device)
    return torch.where(hit, noise, inputs)


class ARTask(loop.TokenTask):
    def describe(self) -> str:
        return (f"K={self.cfg.codebook_size} train={len(self.sets['train'])} val={len(self.sets['val'])} "
                f"sequences, corruption={self.train['corruption']} cond_drop={self.train['cond_drop']}")

    def make_batch(self, codes: list, captions: list[str], text: TextCache, corruption: float = 0.0,
                   cond_drop: float = 0.0) -> dict:
        inputs, targets = make_ar_batch([torch.as_tensor(c) for c in codes], self.cfg, self.device)
        states, mask = text.batch(captions, self.device)
        return {"inputs": corrupt(inputs, self.cfg, corruption), "targets": targets, "text_states": states,
                "text_mask": drop_text(mask, cond_drop),
                "count": int((targets != self.cfg.special_tokens["pad"]).sum())}

    def sample(self, rng: random.Random) -> list[dict]:
        ts = self.sets["train"]
        idx = self.draw(rng)
        captions = [rng.choice(ts.piece_captions(i)) for i in idx]
        return [self.make_batch([ts.codes[idx[j]] for j in run], [captions[j] for j in run], self.texts["train"],
                                self.train["corruption"], self.train["cond_drop"])
                for run in loop.length_buckets([len(ts.codes[i]) for i in idx], self.train["length_buckets"])]

    def loss(self, model, batch: dict) -> dict:
        logits = model(batch["inputs"], batch["text_states"], batch["text_mask"])["logits"]
        return self.score(logits, batch["targets"])

    def score(self, logits: torch.Tensor, targets: torch.Tensor) -> dict:
        sp = self.cfg.special_tokens
        valid = targets != sp["pad"]
        hits = (logits.argmax(-1) == targets) & valid
        ends = targets == sp["end"]
        return {"loss": F.cross_entropy(logits.flatten(0, 1), targets.flatten(), ignore_index=sp["pad"],
                                        reduction="sum"),
                "correct": hits.sum(), "end_correct": (hits & ends).sum(), "ends": ends.sum()}

    def validate(self, model) -> dict:
        """Every validation sequence once, with a fixed caption; also without text (the guidance row)."""
        ts = self.sets["val"]
        captions = [ts.piece_captions(i)[i % len(ts.piece_captions(i))] for i in range(len(ts))]
        order = sorted(range(len(ts)), key=lambda i: len(ts.codes[i]))
        sums = {"loss": 0.0, "correct": 0, "end_correct": 0, "ends": 0, "loss_uncond": 0.0, "count": 0}
        for s in range(0, len(order), self.train["val_batch"]):
            run = order[s:s + self.train["val_batch"]]
            b = self.make_batch([ts.codes[i] for i in run], [captions[i] for i in run], self.texts["val"])
            out = self.score(model(b["inputs"], b["text_states"], b["text_mask"])["logits"], b["targets"])
            uncond = model(b["inputs"], b["text_states"], torch.zeros_like(b["text_mask"]))["logits"]
            sums["loss_uncond"] += self.score(uncond, b["targets"])["loss"].item()
            for key in ("loss", "correct", "end_correct", "ends"):
                sums[key] += float(out[key])
            sums["count"] += b["count"]
        n = max(1, sums["count"])
        return {"val_loss": sums["loss"] / n, "val_accuracy": sums["correct"] / n,
                "val_end_accuracy": sums["end_correct"] / max(1, sums["ends"]),
                "val_loss_uncond": sums["loss_uncond"] / n}


TRAINER = loop.Trainer("autoregressive", ARConfig, ARTransformer, ARTask, TRAIN_DEFAULTS,
                       lambda cfg: {"columns": 1, "codebook_size": cfg.codebook_size, "max_tokens": cfg.max_tokens})


def main(argv: list[str] | None = None) -> None:
    loop.main_for(TRAINER, argv, __doc__)


if __name__ == "__main__":
    main()
