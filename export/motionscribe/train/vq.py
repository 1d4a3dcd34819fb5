"""Train one motion tokenizer (conv1d | conv2d | joint2d) on random 64-frame windows.

    cd export && uv run python -m motionscribe.train.vq --config configs/vq_conv2d.json
    torchrun --nproc_per_node 4 -m motionscribe.train.vq --config configs/vq_conv2d.json --ddp

The config's "train" block holds the schedule; `--set train.steps=2000` overrides any key. The step loop is
train/loop.py's: a tqdm bar, and the run resumes from runs/<name>/full.pt (same machine) or
checkpoints/<name>/latest.pt (committed, weights only) when started again with the same name.

With train.frozen_encoder (a tokenizer checkpoint) only the decoder trains: the encoder, codebook and
normalisation are that checkpoint's, unchanged, so the new tokenizer's tokens are that one's and every
generator trained on them decodes through it (a conv2d or joint2d decoder can then be narrower: decoder_width).
"""
from __future__ import annotations

import itertools
import random

import numpy as np
import torch

from ..checkpoints import load_tokenizer, resolve
from ..data.dataset import MotionDataset
from ..models.vq import DOWNSAMPLE, VQConfig, build_tokenizer
from . import loop, tokens

TRAIN_DEFAULTS = {
    "steps": 20000, "batch": 64, "window": 64, "lr": 2e-4, "weight_decay": 0.0, "warmup": 500,
    "rewarm": 200, "final_lr_fraction": 0.1, "grad_clip": 1.0, "seed": 0, "val_every": 1000,
    "val_windows": 512, "checkpoint_every_s": 300, "frozen_encoder": None,
}
# What fixes a tokenizer's tokens; a decoder-only run must match its frozen encoder's checkpoint in each.
ENCODER_FIELDS = ("kind", "codebook_size", "code_dim", "width", "depth", "dilations", "joint_order",
                  "joint_groups")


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


class DecoderTask(VQTask):
    """Trains the decoder alone over train.frozen_encoder's tokens. A step is a batch of windows of the
    token cache's pieces (the whole clips' tokens, as a generator writes them) with the motion they encode;
    validation is VQTask's, through the frozen encoder."""
    step_log = {"loss": "loss", "recon": "recon_loss"}

    def __init__(self, config: dict, train: dict, data: str, rt, checkpoints: str):
        super().__init__(config, train, data, rt.device)
        source = resolve(train["frozen_encoder"], checkpoints)
        frozen, _ = load_tokenizer(source)
        differ = [f for f in ENCODER_FIELDS if getattr(frozen.config, f) != getattr(self.model.config, f)]
        if differ:
            raise SystemExit(f"{config['name']}: {', '.join(differ)} differ from the frozen encoder {source}'s")
        decoding = tuple(f"{part}." for part in self.model.decoder_parts)
        weights = {k: v for k, v in frozen.state_dict().items() if not k.startswith(decoding)}
        missing = sorted(k for k in self.model.load_state_dict(weights, strict=False).missing_keys
                         if not k.startswith(decoding))
        if missing:
            raise SystemExit(f"{source} lacks {missing}")
        for key, parameter in self.model.named_parameters():
            parameter.requires_grad = key.startswith(decoding)
        meta, sets = loop.main_first(rt, lambda: tokens.load(data, str(source), checkpoints, ("train",), device=rt.device))
        train["inputs"] = loop.tokens_record(meta)
        self.codes = sets["train"].codes
        self.motions, _ = tokens.split_pieces(self.train_ds, meta["max_frames"])
        if [len(m) for m in self.motions] != [len(c) * DOWNSAMPLE for c in self.codes]:
            raise SystemExit(f"the token cache of {source} does not match the train split's pieces; rebuild it")
        self.cum_lengths = list(itertools.accumulate(len(c) for c in self.codes))
        self.frozen_from = source

    def describe(self) -> str:
        return f"{super().describe()}, decoder only over {self.frozen_from} ({len(self.codes)} token pieces)"

    def sample(self, rng: random.Random) -> list[dict]:
        """Pieces drawn in proportion to their length; a piece shorter than the window is padded (its last
        code and frame repeated) and its padding masked out of the loss."""
        n = self.train["window"] // DOWNSAMPLE
        picks = rng.choices(range(len(self.codes)), cum_weights=self.cum_lengths, k=self.train["batch"])
        codes, motions, masks = [], [], []
        for p in picks:
            c, m = self.codes[p], self.motions[p]
            s = rng.randrange(len(c) - n + 1) if len(c) >= n else 0
            c, m = c[s:s + n], m[s * DOWNSAMPLE:(s + n) * DOWNSAMPLE]
            masks.append(np.arange(n * DOWNSAMPLE) < len(m))
            codes.append(np.concatenate([c, np.repeat(c[-1:], n - len(c), 0)]))
            motions.append(np.concatenate([m, np.repeat(m[-1:], n * DOWNSAMPLE - len(m), 0)]))
        return [{"codes": torch.from_numpy(np.stack(codes)).to(self.device),
                 "motion": torch.from_numpy(np.stack(motions)).to(self.device),
                 "mask": torch.from_numpy(np.stack(masks)).to(self.device), "count": 1}]

    def loss(self, model, batch: dict) -> dict:
        recon = model.decode_latents(model.latents_of(batch["codes"]))
        return model.reconstruction_losses(recon, model.normalise(batch["motion"]), batch["mask"])


def main(argv: list[str] | None = None) -> None:
    args, config, rt, name = loop.start(argv, __doc__, TRAIN_DEFAULTS, VQConfig, tokenizer=False)
    if config["train"]["frozen_encoder"]:
        task = DecoderTask(config, config["train"], args.data, rt, args.checkpoints)
    else:
        task = VQTask(config, config["train"], args.data, rt.device)
    loop.run(task, config, args, rt, name, {"downsample": DOWNSAMPLE})
    rt.close()


if __name__ == "__main__":
    main()
