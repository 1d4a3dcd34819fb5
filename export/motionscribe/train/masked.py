"""Train the masked generator (MaskedTransformer) over joint2d token maps [N, C].

    cd export && uv run python -m motionscribe.train.masked --config configs/masked_joint2d_c6.json
    torchrun --nproc_per_node 4 -m motionscribe.train.masked --config configs/masked_joint2d_c6.json --ddp

Each sample masks a share r = cos(pi/2 * u), u ~ U(0, 1), of its real positions (the schedule the
sampler decodes with). As in MoGenTS the masking is either temporal (whole time steps, all columns) or
spatial (single tokens), picked per sample (train.temporal_share). Inside the chosen positions,
BERT-style, train.random_share become a random code and train.keep_share stay, the rest become the
contract's `mask` id; the loss covers the chosen positions only. Time steps past the sample's length are
`pad`. For classifier-free guidance a share (train.cond_drop) of the rows gets an all-zero text_mask.
"""
from __future__ import annotations

import math
import random

import torch
import torch.nn.functional as F

from ..models.attention import drop_text
from ..models.mask_transformer.transformer import MaskedConfig, MaskedTransformer
from . import loop
from .textcache import TextCache

TRAIN_DEFAULTS = {**loop.DEFAULTS, "tokenizer": "vq_joint2d_c6", "temporal_share": 0.5, "random_share": 0.1,
                  "keep_share": 0.1, "cond_drop": 0.1, "length_buckets": 2, "val_batch": 128, "balance": 0.0}


def _rank_below(noise: torch.Tensor, count: torch.Tensor) -> torch.Tensor:
    """True at the `count` (per row) smallest entries of noise [B, M]."""
    return noise.argsort(1).argsort(1) < count[:, None]


def mask_tokens(codes: torch.Tensor, lengths: torch.Tensor, cfg: MaskedConfig, temporal_share: float = 0.5,
                random_share: float = 0.1, keep_share: float = 0.1, generator: torch.Generator | None = None):
    """codes [B, N, C] with real lengths [B] -> (inputs [B, N, C], chosen bool [B, N, C])."""
    b, n, c = codes.shape
    dev = codes.device

    def rand(*shape):
        return torch.rand(*shape, device=dev, generator=generator)

    sp = cfg.special_tokens
    real_t = torch.arange(n, device=dev)[None] < lengths[:, None]                  # [B, N]
    real = real_t[:, :, None].expand(b, n, c)
    ratio = torch.cos(math.pi / 2 * rand(b))
    steps = _rank_below(rand(b, n).masked_fill(~real_t, 2.0), (ratio * lengths).ceil().clamp_min(1).long())
    cells = _rank_below(rand(b, n * c).masked_fill(~real.reshape(b, -1), 2.0),
                        (ratio * lengths * c).ceil().clamp_min(1).long()).reshape(b, n, c)
    temporal = (rand(b) < temporal_share)[:, None, None]
    chosen = torch.where(temporal, steps[:, :, None].expand(b, n, c), cells) & real
    roll = rand(b, n, c)
    noise = torch.randint(0, cfg.codebook_size, (b, n, c), device=dev, generator=generator)
    to_mask = chosen & (roll >= random_share + keep_share)
    to_random = chosen & (roll < random_share)
    inputs = torch.where(to_mask, torch.full_like(codes, sp["mask"]), codes)
    inputs = torch.where(to_random, noise, inputs)
    inputs = torch.where(real, inputs, torch.full_like(codes, sp["pad"]))
    return inputs, chosen


class MaskedTask(loop.TokenTask):
    def describe(self) -> str:
        return (f"K={self.cfg.codebook_size} C={self.cfg.columns} train={len(self.sets['train'])} "
                f"val={len(self.sets['val'])} maps, temporal_share={self.train['temporal_share']} "
                f"cond_drop={self.train['cond_drop']}")

    def make_batch(self, codes: list, captions: list[str], text: TextCache, cond_drop: float = 0.0,
                   generator: torch.Generator | None = None) -> dict:
        lengths = torch.tensor([len(x) for x in codes], device=self.device)
        grid = torch.zeros(len(codes), int(lengths.max()), self.cfg.columns, dtype=torch.long)
        for i, x in enumerate(codes):
            grid[i, : len(x)] = torch.as_tensor(x)
        grid = grid.to(self.device)
        inputs, chosen = mask_tokens(grid, lengths, self.cfg, self.train["temporal_share"],
                                     self.train["random_share"], self.train["keep_share"], generator)
        states, mask = text.batch(captions, self.device)
        return {"inputs": inputs, "targets": grid, "chosen": chosen, "text_states": states,
                "text_mask": drop_text(mask, cond_drop), "count": int(chosen.sum())}

    def sample(self, rng: random.Random) -> list[dict]:
        ts = self.sets["train"]
        idx = self.draw(rng)
        captions = [rng.choice(ts.piece_captions(i)) for i in idx]
        return [self.make_batch([ts.codes[idx[j]] for j in run], [captions[j] for j in run], self.texts["train"],
                                self.train["cond_drop"])
                for run in loop.length_buckets([len(ts.codes[i]) for i in idx], self.train["length_buckets"])]

    def loss(self, model, batch: dict) -> dict:
        logits = model(batch["inputs"], batch["text_states"], batch["text_mask"])["logits"]
        return self.score(logits, batch)

    @staticmethod
    def score(logits: torch.Tensor, batch: dict) -> dict:
        picked, wanted = logits[batch["chosen"]], batch["targets"][batch["chosen"]]
        return {"loss": F.cross_entropy(picked, wanted, reduction="sum"),
                "correct": (picked.argmax(-1) == wanted).sum()}

    def validate(self, model) -> dict:
        """Every validation map once, with a fixed caption and fixed (seeded) masks; also without text."""
        ts = self.sets["val"]
        captions = [ts.piece_captions(i)[i % len(ts.piece_captions(i))] for i in range(len(ts))]
        order = sorted(range(len(ts)), key=lambda i: len(ts.codes[i]))
        generator = torch.Generator(device=self.device).manual_seed(1234)
        sums = {"loss": 0.0, "correct": 0, "loss_uncond": 0.0, "count": 0}
        for s in range(0, len(order), self.train["val_batch"]):
            run = order[s:s + self.train["val_batch"]]
            b = self.make_batch([ts.codes[i] for i in run], [captions[i] for i in run], self.texts["val"],
                                generator=generator)
            out = self.score(model(b["inputs"], b["text_states"], b["text_mask"])["logits"], b)
            uncond = model(b["inputs"], b["text_states"], torch.zeros_like(b["text_mask"]))["logits"]
            sums["loss_uncond"] += self.score(uncond, b)["loss"].item()
            sums["loss"] += out["loss"].item()
            sums["correct"] += int(out["correct"])
            sums["count"] += b["count"]
        n = max(1, sums["count"])
        return {"val_loss": sums["loss"] / n, "val_accuracy": sums["correct"] / n,
                "val_loss_uncond": sums["loss_uncond"] / n}


TRAINER = loop.Trainer("masked", MaskedConfig, MaskedTransformer, MaskedTask, TRAIN_DEFAULTS,
                       lambda cfg: {"columns": cfg.columns, "codebook_size": cfg.codebook_size,
                                    "max_tokens": cfg.max_tokens})


def main(argv: list[str] | None = None) -> None:
    loop.main_for(TRAINER, argv, __doc__)


if __name__ == "__main__":
    main()
