"""Length estimator: sentence embedding [B, H] -> length_logits [B, max_tokens] (index i = i + 1 tokens)."""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import torch.nn.functional as F
from torch import nn


@dataclass
class LengthConfig:
    max_tokens: int = 49
    text_dim: int = 384
    hidden: int = 256
    dropout: float = 0.1
    name: str = ""

    @classmethod
    def from_dict(cls, raw: dict) -> "LengthConfig":
        return cls(**{k: v for k, v in raw.items() if not k.startswith("_") and k != "train"})  # "train": the schedule

    @classmethod
    def load(cls, path: str | Path) -> "LengthConfig":
        return cls.from_dict(json.loads(Path(path).read_text(encoding="utf-8")))

    def to_dict(self) -> dict:
        return asdict(self)


class LengthEstimator(nn.Module):
    def __init__(self, cfg: LengthConfig):
        super().__init__()
        self.config = cfg
        self.net = nn.Sequential(
            nn.Linear(cfg.text_dim, cfg.hidden), nn.LayerNorm(cfg.hidden), nn.GELU(), nn.Dropout(cfg.dropout),
            nn.Linear(cfg.hidden, cfg.hidden // 2), nn.LayerNorm(cfg.hidden // 2), nn.GELU(),
            nn.Linear(cfg.hidden // 2, cfg.max_tokens))

    def forward(self, sentence_embedding, lengths=None) -> dict:
        """lengths (tokens, 1..max_tokens) give the cross-entropy loss."""
        logits = self.net(sentence_embedding)
        out = {"length_logits": logits}
        if lengths is not None:
            out["loss"] = F.cross_entropy(logits, lengths - 1)
        return out

    def parameter_count(self) -> int:
        return sum(p.numel() for p in self.parameters())
