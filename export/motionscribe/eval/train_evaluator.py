"""Train the contrastive text-motion evaluator on the train split (CPU, seeded, resumable).

    uv run python -m motionscribe.eval.train_evaluator                       # configs/evaluator.json
    uv run python -m motionscribe.eval.train_evaluator --config X.json --data-dir DIR

Writes the best-on-val weights (no optimiser state) to the config's `weights` path and a resumable
training state under runs/evaluator/ (git-ignored). Rerunning resumes from that state.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from motionscribe.checkpoints import read
from motionscribe.eval import metrics
from motionscribe.eval.data import Clip, load_split
from motionscribe.eval.evaluator import (DEFAULT_CONFIG, EvaluatorConfig, EvaluatorModel, frame_features, pad_motions,
                                         save_weights)
from motionscribe.paths import REPO_ROOT


def feature_statistics(clips: list[Clip]) -> tuple[torch.Tensor, torch.Tensor]:
    count, total, total_sq = 0, None, None
    for clip in clips:
        f = frame_features(torch.from_numpy(clip.motion)[None])[0].double()
        total = f.sum(0) if total is None else total + f.sum(0)
        total_sq = (f * f).sum(0) if total_sq is None else total_sq + (f * f).sum(0)
        count += len(f)
    mean = total / count
    std = (total_sq / count - mean * mean).clamp(min=0).sqrt()
    return mean.float(), std.clamp(min=1e-4).float()


def sentence_table(clips: list[Clip], cache_path: Path) -> tuple[dict[str, int], torch.Tensor]:
    """Frozen MiniLM sentence embedding of every caption, cached on disk (keyed by the caption list)."""
    from motionscribe.text.minilm import SentenceEncoder

    captions = list(dict.fromkeys(c for clip in clips for c in clip.captions))
    key = hashlib.sha256("\n".join(captions).encode()).hexdigest()
    if cache_path.exists():
        cached = np.load(cache_path)
        if str(cached["key"]) == key:
            return {c: i for i, c in enumerate(captions)}, torch.from_numpy(cached["vectors"])
    encoder = SentenceEncoder()
    vectors = [encoder.encode(captions[i:i + 256]) for i in tqdm(range(0, len(captions), 256), desc="MiniLM captions")]
    vectors = np.concatenate(vectors)
    cache_path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(cache_path, key=key, vectors=vectors)
    return {c: i for i, c in enumerate(captions)}, torch.from_numpy(vectors)


def random_crop(motion: np.ndarray, rng: np.random.Generator, min_fraction: float, max_frames: int) -> np.ndarray:
    keep = min(len(motion), max_frames)
    keep = max(8, int(round(keep * rng.uniform(min_fraction, 1.0)))) if keep > 8 else keep
    start = int(rng.integers(0, len(motion) - keep + 1))
    return motion[start:start + keep]


def negative_mask(labels: list[str], caption_ids: torch.Tensor, sentences: torch.Tensor, threshold: float) -> torch.Tensor:
    """True where pair (i, j), i != j, must not count as a negative: same content+style label, same caption,
    or captions whose MiniLM cosine exceeds threshold (paraphrases of one action)."""
    label_codes = {label: i for i, label in enumerate(dict.fromkeys(labels))}
    codes = torch.tensor([label_codes[label] for label in labels])
    same = (codes[:, None] == codes[None, :]) | (caption_ids[:, None] == caption_ids[None, :])
    same |= (sentences @ sentences.T) > threshold
    same.fill_diagonal_(False)
    return same


def contrastive_loss(motion: torch.Tensor, text: torch.Tensor, ignore: torch.Tensor, temperature: float) -> torch.Tensor:
    logits = (motion @ text.T / temperature).masked_fill(ignore, float("-inf"))
    target = torch.arange(len(motion))
    return (nn.functional.cross_entropy(logits, target) + nn.functional.cross_entropy(logits.T, target)) / 2


@torch.no_grad()
def validate(model: EvaluatorModel, clips: list[Clip], caption_index: dict[str, int], sentences: torch.Tensor,
             seed: int, repeats: int = 5) -> dict:
    """R-precision (batches of 32) on val, one seeded random caption per clip, averaged over repeats."""
    model.eval()
    motion_features = []
    for start in range(0, len(clips), 128):
        batch, lengths = pad_motions([c.motion for c in clips[start:start + 128]], model.cfg.max_frames)
        motion_features.append(model.motion(batch, lengths))
    motion_features = torch.cat(motion_features).numpy()
    top = []
    for r in range(repeats):
        rng = np.random.default_rng([seed, 991, r])
        order = rng.permutation(len(clips))
        captions = [clips[i].captions[rng.integers(len(clips[i].captions))] for i in order]
        text = model.text(sentences[[caption_index[c] for c in captions]]).numpy()
        accuracy, distance = metrics.r_precision(motion_features[order], text)
        top.append([*accuracy, distance])
    model.train()
    mean = np.mean(top, axis=0)
    return {"top1": float(mean[0]), "top2": float(mean[1]), "top3": float(mean[2]), "mm_dist": float(mean[3])}


def train(config_path: Path, data_dir: Path | None) -> dict:
    raw = json.loads(config_path.read_text())
    cfg = EvaluatorConfig.from_dict(raw["model"])
    opt = raw["training"]
    torch.set_num_threads(opt["threads"])
    torch.manual_seed(opt["seed"])
    weights_path = REPO_ROOT / raw["weights"]
    state_path = REPO_ROOT / opt["state"]

    train_clips = load_split("train", data_dir)
    val_clips = load_split("val", data_dir)
    caption_index, sentences = sentence_table(train_clips + val_clips, state_path.with_name("sentences.npz"))
    model = EvaluatorModel(cfg)
    model.motion.feature_mean, model.motion.feature_std = feature_statistics(train_clips)
    optimiser = torch.optim.AdamW(model.parameters(), lr=opt["lr"], weight_decay=opt["weight_decay"])
    steps, warmup = opt["steps"], opt["warmup_steps"]
    schedule = torch.optim.lr_scheduler.LambdaLR(
        optimiser, lambda s: min(1.0, (s + 1) / warmup) * 0.5 * (1 + math.cos(math.pi * min(s, steps) / steps)))
    rng = np.random.default_rng(opt["seed"])
    step, best, history = 0, {"top1": -1.0}, []
    if state_path.exists():
        state = read(state_path)
        model.load_state_dict(state["model"])
        optimiser.load_state_dict(state["optimiser"])
        schedule.load_state_dict(state["schedule"])
        rng.bit_generator.state = state["rng"]
        torch.set_rng_state(state["torch_rng"])
        step, best, history = state["step"], state["best"], state["history"]
        print(f"resumed at step {step} (best val top-1 {best['top1']:.3f})")

    def checkpoint() -> None:
        state_path.parent.mkdir(parents=True, exist_ok=True)
        torch.save({"model": model.state_dict(), "optimiser": optimiser.state_dict(), "schedule": schedule.state_dict(),
                    "rng": rng.bit_generator.state, "torch_rng": torch.get_rng_state(), "step": step, "best": best,
                    "history": history}, state_path)

    model.train()
    deadline = time.monotonic() + 60 * opt["max_minutes"]
    progress = tqdm(total=steps, initial=step, desc="evaluator")
    order, cursor = rng.permutation(len(train_clips)), 0
    while step < steps and time.monotonic() < deadline:
        if cursor + opt["batch_size"] > len(order):
            order, cursor = rng.permutation(len(train_clips)), 0
        batch_clips = [train_clips[i] for i in order[cursor:cursor + opt["batch_size"]]]
        cursor += opt["batch_size"]
        captions = [clip.captions[rng.integers(len(clip.captions))] for clip in batch_clips]
        caption_ids = torch.tensor([caption_index[c] for c in captions])
        motions = [random_crop(c.motion, rng, opt["crop_min_fraction"], cfg.max_frames) for c in batch_clips]
        batch, lengths = pad_motions(motions, cfg.max_frames)
        ignore = negative_mask([c.label for c in batch_clips], caption_ids, sentences[caption_ids],
                               opt["paraphrase_threshold"])
        loss = contrastive_loss(model.motion(batch, lengths), model.text(sentences[caption_ids]), ignore,
                                opt["temperature"])
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        optimiser.step()
        schedule.step()
        step += 1
        progress.update(1)
        progress.set_postfix(loss=f"{loss.item():.3f}", best=f"{best['top1']:.3f}")
        if step % opt["val_every"] == 0 or step == steps:
            scores = validate(model, val_clips, caption_index, sentences, opt["seed"])
            history.append({"step": step, "loss": loss.item(), **scores})
            tqdm.write(f"step {step}: loss {loss.item():.3f} val top1 {scores['top1']:.3f} top3 {scores['top3']:.3f} "
                       f"mm_dist {scores['mm_dist']:.3f}")
            if scores["top1"] > best["top1"]:
                best = {"step": step, **scores}
                save_weights(model, weights_path)
            checkpoint()
    progress.close()
    checkpoint()
    summary = {"steps_done": step, "steps_planned": steps, "best": best, "history": history,
               "config": asdict(cfg), "train_clips": len(train_clips), "val_clips": len(val_clips)}
    (weights_path.parent / "training.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG)
    parser.add_argument("--data-dir", type=Path, default=None)
    args = parser.parse_args()
    summary = train(args.config, args.data_dir)
    print(f"done: {summary['steps_done']}/{summary['steps_planned']} steps, best {summary['best']}")


if __name__ == "__main__":
    main()
