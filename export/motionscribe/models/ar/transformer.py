"""Autoregressive motion-token decoder (GPT-style, pre-LN) with cross-attention to the text.

Sequence: [begin, c_0, ..., c_{n-1}] in, [c_0, ..., c_{n-1}, end] out; vocabulary K + 3 (end = K,
begin = K + 1, pad = K + 2). The browser decodes with two exported graphs, the contract's autoregressive
pair: `ARTextKV` turns the prompt into every layer's cross-attention keys/values once per generation, and
`ARStep` decodes one token per call with a fixed-size key/value cache. The step graph's shapes are static
but for the batch (reshapes by -1, no Shape/Gather chains), because in WASM each of a graph's nodes costs
a fixed few microseconds and the step runs 49 times.
"""
from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from ..attention import TextConditionedBlock, TextMemory, attend, init_weights
from ..config import JsonConfig


@dataclass
class ARConfig(JsonConfig):
    codebook_size: int = 512
    max_tokens: int = 49
    d_model: int = 384
    layers: int = 8
    heads: int = 6
    mlp_ratio: int = 4
    text_dim: int = 384
    dropout: float = 0.1
    name: str = ""

    @property
    def vocab_size(self) -> int:
        return self.codebook_size + 3

    @property
    def special_tokens(self) -> dict:
        k = self.codebook_size
        return {"end": k, "begin": k + 1, "pad": k + 2}


class Block(TextConditionedBlock):
    """Causal self-attention over the token sequence."""

    def forward(self, x, causal, memory, memory_allowed):
        h = self.ln_self(x)
        x = x + self.self_attn(h, h, causal)
        x = x + self.cross_attn(self.ln_cross(x), memory, memory_allowed)
        return x + self.mlp(self.ln_mlp(x))


class ARTransformer(nn.Module):
    def __init__(self, cfg: ARConfig):
        super().__init__()
        self.config = cfg
        self.tok_emb = nn.Embedding(cfg.vocab_size, cfg.d_model)
        self.pos_emb = nn.Embedding(cfg.max_tokens + 1, cfg.d_model)
        self.text = TextMemory(cfg.text_dim, cfg.d_model)
        self.drop = nn.Dropout(cfg.dropout)
        self.blocks = nn.ModuleList(Block(cfg) for _ in range(cfg.layers))
        self.ln_out = nn.LayerNorm(cfg.d_model)
        self.head = nn.Linear(cfg.d_model, cfg.vocab_size)
        self.apply(init_weights)

    def forward(self, tokens, text_states, text_mask, targets=None) -> dict:
        """tokens [B, S] (S <= max_tokens + 1) -> logits [B, S, V]; with targets [B, S] also loss/accuracy
        (pad targets ignored)."""
        s = tokens.shape[1]
        if s > self.config.max_tokens + 1:
            raise ValueError(f"sequence of {s} > max_tokens + 1")
        positions = torch.arange(s, device=tokens.device)
        x = self.drop(self.tok_emb(tokens) + self.pos_emb(positions))
        memory, memory_allowed = self.text(text_states, text_mask)
        causal = (positions[None, :] <= positions[:, None])[None, None]
        for block in self.blocks:
            x = block(x, causal, memory, memory_allowed)
        logits = self.head(self.ln_out(x))
        out = {"logits": logits}
        if targets is not None:
            pad = self.config.special_tokens["pad"]
            out["loss"] = F.cross_entropy(logits.flatten(0, 1), targets.flatten(), ignore_index=pad)
            valid = targets != pad
            out["accuracy"] = ((logits.argmax(-1) == targets) & valid).sum() / valid.sum().clamp_min(1)
        return out

    def parameter_count(self) -> int:
        return sum(p.numel() for p in self.parameters())


def make_ar_batch(codes: list[torch.Tensor], cfg: ARConfig, device=None):
    """Training pairs from code sequences: inputs [begin, c...] and targets [c..., end], pad-filled to the
    longest + 1 (each sequence at most max_tokens codes)."""
    sp = cfg.special_tokens
    length = max(len(c) for c in codes) + 1
    inputs = torch.full((len(codes), length), sp["pad"], dtype=torch.long, device=device)
    targets = torch.full_like(inputs, sp["pad"])
    for i, c in enumerate(codes):
        c = torch.as_tensor(c, dtype=torch.long, device=device)[: cfg.max_tokens]
        inputs[i, 0] = sp["begin"]
        inputs[i, 1: len(c) + 1] = c
        targets[i, : len(c)] = c
        targets[i, len(c)] = sp["end"]
    return inputs, targets


class ARTextKV(nn.Module):
    """The prompt's side of every layer's cross-attention, computed once per generation.

    text_states [B, L, H], text_mask [B, L] -> cross_k, cross_v [layers, B, heads, 1 + L, head_dim] (slot 0 is
    the text memory's null slot) and memory_bias [B, 1, 1, 1 + L]: 0 where attended, -inf where not."""

    def __init__(self, model: ARTransformer):
        super().__init__()
        self.model = model

    def forward(self, text_states, text_mask):
        memory, allowed = self.model.text(text_states, text_mask)
        keys, values = [], []
        for block in self.model.blocks:
            attn = block.cross_attn
            keys.append(attn.split(attn.k(memory)))
            values.append(attn.split(attn.v(memory)))
        bias = torch.zeros(allowed.shape, dtype=memory.dtype, device=memory.device).masked_fill(~allowed, float("-inf"))
        return torch.stack(keys), torch.stack(values), bias


class ARStep(nn.Module):
    """One decoding step, reading the prompt through ARTextKV's outputs and a fixed-size key/value cache
    [layers, B, heads, max_tokens + 1, head_dim] that it never rewrites: cache slots < step hold the earlier
    steps' keys/values (later slots are ignored), and the step returns only its own key/value
    [layers, B, heads, 1, head_dim] for the caller to write at slot `step` (`sampling.write_slot`).

    Returning the one new slot instead of the whole updated cache halves what crosses into and out of the
    WASM heap at every step and drops the per-layer blend over the cache (the two step graphs side by side in
    Chromium: docs/results/browser_speed.md).
    """

    def __init__(self, model: ARTransformer):
        super().__init__()
        self.model = model
        cfg = model.config
        self.cache_shape = (cfg.layers, cfg.heads, cfg.max_tokens + 1, cfg.d_model // cfg.heads)

    @property
    def cache_info(self) -> dict:
        layers, heads, length, head_dim = self.cache_shape
        return {"layers": layers, "heads": heads, "length": length, "head_dim": head_dim}

    def empty_cache(self, batch: int, device=None):
        layers, heads, length, head_dim = self.cache_shape
        zeros = torch.zeros(layers, batch, heads, length, head_dim, device=device)
        return zeros, zeros.clone()

    def _heads(self, x):   # [B, 1, d] -> [B, heads, 1, head_dim], with constant reshape shapes
        _, heads, _, head_dim = self.cache_shape
        return x.reshape(-1, 1, heads, head_dim).transpose(1, 2)

    def _merge(self, x):   # [B, heads, 1, head_dim] -> [B, 1, d]
        return x.transpose(1, 2).reshape(-1, 1, self.model.config.d_model)

    def forward(self, token, step, cross_k, cross_v, memory_bias, cache_k, cache_v):
        m = self.model
        length = self.cache_shape[2]
        # keys seen: cache slots 0..step-1, then this step's own key (appended last)
        slots = torch.arange(length + 1, device=token.device)
        visible = ((slots < step) | (slots == length))[None, None, None, :]  # [1, 1, 1, Lc + 1]
        x = m.tok_emb(token) + m.pos_emb(step)[None]                          # [B, 1, d]
        keys, values = [], []
        for i, block in enumerate(m.blocks):
            attn = block.self_attn
            h = block.ln_self(x)
            k, v = self._heads(attn.k(h)), self._heads(attn.v(h))             # [B, H, 1, hd]
            keys.append(k)
            values.append(v)
            seen_k, seen_v = torch.cat([cache_k[i], k], 2), torch.cat([cache_v[i], v], 2)
            x = x + attn.out(self._merge(attend(self._heads(attn.q(h)), seen_k, seen_v, visible)))
            cross = block.cross_attn
            q = self._heads(cross.q(block.ln_cross(x)))
            x = x + cross.out(self._merge(attend(q, cross_k[i], cross_v[i], bias=memory_bias)))
            x = x + block.mlp(block.ln_mlp(x))
        logits = m.head(m.ln_out(x))[:, 0]
        return logits, torch.stack(keys), torch.stack(values)
