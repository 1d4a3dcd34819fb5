"""Length estimator: sentence embedding [B, H] -> length_logits [B, max_tokens] (index i = i + 1 tokens)."""
from __future__ import annotations

from dataclasses import dataclass

import torch.nn.functional as F
from torch import nn
from .config import JsonConfig


@dataclass
class LengthConfig(JsonConfig):
    max_tokens: int = 49
    text_dim: int = 384
    hidden: int = 256
    dropout: float = 0.1
    name: str = ""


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
