"""Tiny stand-in text encoder for fixture bundles: the real MiniLM tokenizer's ids, hashed into a small
embedding table, a linear map to H = 384, mask-mean pooling and L2 normalisation. Same I/O as the real
text encoder graph, a few hundred kilobytes."""
from __future__ import annotations

import torch
from torch import nn


class HashedTextEncoder(nn.Module):
    def __init__(self, table_size: int = 1024, dim: int = 32, hidden_size: int = 384):
        super().__init__()
        self.table_size = table_size
        self.embed = nn.Embedding(table_size, dim)
        self.position = nn.Embedding(512, dim)
        self.proj = nn.Linear(dim, hidden_size)
        self.hidden_size = hidden_size

    def forward(self, input_ids, attention_mask):
        positions = torch.arange(input_ids.shape[1], device=input_ids.device)
        h = self.embed(torch.remainder(input_ids, self.table_size)) + self.position(positions)[None]
        token_states = torch.tanh(self.proj(h))
        weight = attention_mask.to(token_states.dtype)[..., None]
        pooled = (token_states * weight).sum(1) / weight.sum(1).clamp_min(1e-9)
        sentence = pooled / pooled.norm(dim=-1, keepdim=True).clamp_min(1e-12)
        return token_states, sentence
