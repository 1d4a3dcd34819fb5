"""Attention pieces shared by the generators: multi-head attention written out (so the KV-cache step and
the ONNX graphs are plain MatMul/Softmax), the text memory with its always-attended null slot, the MLP, the
parts of a text-conditioned block and the generators' weight init."""
from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn


def attend(q, k, v, allowed=None, bias=None):
    """q [.., H, Lq, hd], k/v [.., H, Lk, hd], allowed: None (all) or bool broadcastable to [.., H, Lq, Lk];
    bias: None or an additive float mask of that shape (0 attended, -inf not: ARTextKV's memory_bias)."""
    scores = (q @ k.transpose(-1, -2)) * (1.0 / math.sqrt(q.shape[-1]))
    if allowed is not None:
        scores = scores.masked_fill(~allowed, float("-inf"))
    if bias is not None:
        scores = scores + bias
    return scores.softmax(-1) @ v


class MultiHeadAttention(nn.Module):
    def __init__(self, d_model: int, heads: int, dropout: float = 0.0):
        super().__init__()
        if d_model % heads:
            raise ValueError("d_model must be divisible by heads")
        self.heads = heads
        self.head_dim = d_model // heads
        self.q = nn.Linear(d_model, d_model)
        self.k = nn.Linear(d_model, d_model)
        self.v = nn.Linear(d_model, d_model)
        self.out = nn.Linear(d_model, d_model)
        self.dropout = nn.Dropout(dropout)

    def split(self, x):  # [B, L, d] -> [B, H, L, hd]
        return x.reshape(x.shape[0], x.shape[1], self.heads, self.head_dim).transpose(1, 2)

    def merge(self, x):  # [B, H, L, hd] -> [B, L, d]
        return x.transpose(1, 2).reshape(x.shape[0], x.shape[2], self.heads * self.head_dim)

    def forward(self, x, memory, allowed=None):
        """allowed: None or bool [B or 1, 1, Lq or 1, Lk]."""
        out = attend(self.split(self.q(x)), self.split(self.k(memory)), self.split(self.v(memory)), allowed)
        return self.dropout(self.out(self.merge(out)))


class TextMemory(nn.Module):
    """Projects text token states [B, L, H] to the model width and prepends a learned null slot.

    The null slot is always attended, so rows with an all-zero text_mask (classifier-free guidance's
    unconditional rows) are valid and read only the null slot."""

    def __init__(self, text_dim: int, d_model: int):
        super().__init__()
        self.proj = nn.Linear(text_dim, d_model)
        self.null = nn.Parameter(torch.randn(1, 1, d_model) * 0.02)

    def forward(self, text_states, text_mask):
        b = text_states.shape[0]
        memory = torch.cat([self.null.expand(b, -1, -1), self.proj(text_states)], 1)
        allowed = torch.cat([torch.ones_like(text_mask[:, :1]), text_mask], 1) > 0   # [B, 1 + L]
        return memory, allowed[:, None, None, :]


class MLP(nn.Module):
    def __init__(self, d_model: int, ratio: int = 4, dropout: float = 0.0):
        super().__init__()
        self.fc = nn.Linear(d_model, d_model * ratio)
        self.proj = nn.Linear(d_model * ratio, d_model)
        self.dropout = nn.Dropout(dropout)

    def forward(self, x):
        return self.dropout(self.proj(F.gelu(self.fc(x))))


class TextConditionedBlock(nn.Module):
    """A pre-LN block's parts: self-attention, cross-attention to the text memory and an MLP, each behind its
    LayerNorm. Subclasses give forward, which says what the self-attention runs along.

    cfg: a model config with d_model, heads, mlp_ratio and dropout."""

    def __init__(self, cfg):
        super().__init__()
        self.ln_self = nn.LayerNorm(cfg.d_model)
        self.self_attn = MultiHeadAttention(cfg.d_model, cfg.heads, cfg.dropout)
        self.ln_cross = nn.LayerNorm(cfg.d_model)
        self.cross_attn = MultiHeadAttention(cfg.d_model, cfg.heads, cfg.dropout)
        self.ln_mlp = nn.LayerNorm(cfg.d_model)
        self.mlp = MLP(cfg.d_model, cfg.mlp_ratio, cfg.dropout)


def init_weights(module: nn.Module) -> None:
    """GPT-style init, for model.apply: N(0, 0.02) Linear and Embedding weights, zero Linear biases."""
    if isinstance(module, (nn.Linear, nn.Embedding)):
        nn.init.normal_(module.weight, 0.0, 0.02)
    if isinstance(module, nn.Linear) and module.bias is not None:
        nn.init.zeros_(module.bias)


def drop_text(text_mask: torch.Tensor, probability: float, generator: torch.Generator | None = None):
    """Classifier-free guidance training: zero whole rows of text_mask with the given probability."""
    if probability <= 0:
        return text_mask
    keep = torch.rand(text_mask.shape[0], 1, device=text_mask.device, generator=generator) >= probability
    return text_mask * keep.to(text_mask.dtype)
