"""MoGenTS-style masked transformer over the 2D token map [B, N, C] (time steps x joint-group columns).

Blocks alternate spatial attention (the C columns of one time step) and temporal attention (the N time
steps of one column); every block also cross-attends to the text (with the null slot) and has an MLP.
Input ids: codes 0..K-1, mask = K, pad = K + 1; output logits cover the K codes.

With `sentence_condition`, the mean-pooled, unit-length text states (MiniLM's sentence embedding) are also
projected and added to every token, as MoMask's condition token reaches every position: the content and
style of a prompt are properties of the whole map, and a small model reading them only through
cross-attention leaned on the surrounding tokens more than on the text. It is computed inside the graph
from the same inputs, so the ONNX contract is unchanged; an all-zero text_mask (the unconditional rows)
pools to zero and adds only the projection's bias, a learned null condition.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from ..attention import TextConditionedBlock, TextMemory, init_weights
from ..config import JsonConfig


@dataclass
class MaskedConfig(JsonConfig):
    codebook_size: int = 512
    columns: int = 6
    max_tokens: int = 49
    d_model: int = 384
    layers: int = 8          # blocks, alternating spatial / temporal (spatial first)
    heads: int = 6
    mlp_ratio: int = 4
    text_dim: int = 384
    dropout: float = 0.1
    sentence_condition: bool = False
    name: str = ""

    @property
    def special_tokens(self) -> dict:
        return {"mask": self.codebook_size, "pad": self.codebook_size + 1}


def sentence_embedding(text_states: torch.Tensor, text_mask: torch.Tensor) -> torch.Tensor:
    """Mean of the states under text_mask, scaled to unit length (zero where the mask is all zero)."""
    weights = text_mask.to(text_states.dtype)[:, :, None]
    pooled = (text_states * weights).sum(1) / weights.sum(1).clamp_min(1.0)
    return pooled / pooled.norm(dim=-1, keepdim=True).clamp_min(1e-6)


class AxisBlock(TextConditionedBlock):
    """Self-attention along one axis of the [B, N, C, d] grid, then text cross-attention and an MLP."""

    def __init__(self, cfg: MaskedConfig, axis: str):
        super().__init__(cfg)
        self.axis = axis

    def forward(self, x, time_allowed, memory, memory_allowed):
        b, n, c, d = x.shape
        h = self.ln_self(x)
        if self.axis == "spatial":                      # sequences of C columns, one per (b, t)
            seq = h.reshape(b * n, c, d)
            x = x + self.self_attn(seq, seq).reshape(b, n, c, d)
        else:                                           # sequences of N steps, one per (b, column)
            seq = h.transpose(1, 2).reshape(b * c, n, d)
            out = self.self_attn(seq, seq, time_allowed)
            x = x + out.reshape(b, c, n, d).transpose(1, 2)
        flat = x.reshape(b, n * c, d)
        flat = flat + self.cross_attn(self.ln_cross(flat), memory, memory_allowed)
        flat = flat + self.mlp(self.ln_mlp(flat))
        return flat.reshape(b, n, c, d)


class MaskedTransformer(nn.Module):
    def __init__(self, cfg: MaskedConfig):
        super().__init__()
        self.config = cfg
        self.tok_emb = nn.Embedding(cfg.codebook_size + 2, cfg.d_model)
        self.time_emb = nn.Embedding(cfg.max_tokens, cfg.d_model)
        self.column_emb = nn.Embedding(cfg.columns, cfg.d_model)
        self.text = TextMemory(cfg.text_dim, cfg.d_model)
        self.sentence = nn.Linear(cfg.text_dim, cfg.d_model) if cfg.sentence_condition else None
        self.drop = nn.Dropout(cfg.dropout)
        self.blocks = nn.ModuleList(AxisBlock(cfg, "spatial" if i % 2 == 0 else "temporal")
                                    for i in range(cfg.layers))
        self.ln_out = nn.LayerNorm(cfg.d_model)
        self.head = nn.Linear(cfg.d_model, cfg.codebook_size)
        self.apply(init_weights)

    def forward(self, tokens, text_states, text_mask, targets=None, loss_mask=None) -> dict:
        """tokens [B, N, C] -> logits [B, N, C, K]; with targets (codes) and loss_mask (bool, positions to
        score, usually the masked ones) also loss and accuracy."""
        b, n, c = tokens.shape
        pad = self.config.special_tokens["pad"]
        time = torch.arange(n, device=tokens.device)
        column = torch.arange(c, device=tokens.device)
        x = self.tok_emb(tokens) + self.time_emb(time)[None, :, None] + self.column_emb(column)[None, None]
        if self.sentence is not None:
            x = x + self.sentence(sentence_embedding(text_states, text_mask))[:, None, None]
        x = self.drop(x)
        # temporal attention ignores padded time steps (a step is padding when its first column is pad)
        real = tokens[:, :, 0] != pad                                        # [B, N]
        time_allowed = real[:, None, :].repeat_interleave(c, 0)[:, None]      # [B*C, 1, 1, N]
        memory, memory_allowed = self.text(text_states, text_mask)
        for block in self.blocks:
            x = block(x, time_allowed, memory, memory_allowed)
        logits = self.head(self.ln_out(x))
        out = {"logits": logits}
        if targets is not None:
            if loss_mask is None:
                loss_mask = tokens == self.config.special_tokens["mask"]
            picked = logits[loss_mask]
            wanted = targets[loss_mask]
            out["loss"] = F.cross_entropy(picked, wanted) if wanted.numel() else logits.sum() * 0.0
            out["accuracy"] = (picked.argmax(-1) == wanted).float().mean() if wanted.numel() else logits.new_zeros(())
        return out

    def parameter_count(self) -> int:
        return sum(p.numel() for p in self.parameters())


def random_masking(codes: torch.Tensor, lengths: torch.Tensor, cfg: MaskedConfig,
                   generator: torch.Generator | None = None):
    """MoMask-style training corruption of codes [B, N, C] with real lengths [B] (time steps).

    Per sample a ratio r = cos(pi/2 * u), u ~ U(0,1), of its real positions is chosen; of those 80% become
    `mask`, 10% a random code, 10% stay. Time steps past the length become `pad`.
    Returns (inputs, loss_mask) where loss_mask marks the chosen positions."""
    b, n, c = codes.shape
    device = codes.device
    sp = cfg.special_tokens
    real = (torch.arange(n, device=device)[None] < lengths[:, None])[:, :, None].expand(b, n, c)
    ratio = torch.cos(math.pi / 2 * torch.rand(b, device=device, generator=generator))
    noise = torch.rand(b, n, c, device=device, generator=generator).masked_fill(~real, 2.0)
    count = (ratio * real.flatten(1).sum(1)).ceil().clamp_min(1).long()
    rank = noise.flatten(1).argsort(1).argsort(1).reshape(b, n, c)
    chosen = (rank < count[:, None, None]) & real
    roll = torch.rand(b, n, c, device=device, generator=generator)
    random_codes = torch.randint(0, cfg.codebook_size, (b, n, c), device=device, generator=generator)
    inputs = torch.where(chosen & (roll < 0.8), torch.full_like(codes, sp["mask"]), codes)
    inputs = torch.where(chosen & (roll >= 0.8) & (roll < 0.9), random_codes, inputs)
    inputs = torch.where(real, inputs, torch.full_like(codes, sp["pad"]))
    return inputs, chosen
