"""The sampler of contracts/README.md ("Sampling") for whole batches of torch tensors: the evaluation and
the Python API generate with it; motionscribe.sampling is the one-row reference it is held to.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import torch

from .eval.text_features import with_uncond
from .models.ar.transformer import ARStep, ARTextKV, ARTransformer
from .models.attention import attend
from .models.length_estimator import LengthEstimator
from .models.mask_transformer.transformer import MaskedTransformer
from .sampling import SamplerSettings
from .step_functions import write_slot

NEG_INF = float("-inf")


# --- one batched categorical draw -------------------------------------------------------------------------

def guide(logits: torch.Tensor, rows: int, scale: float) -> torch.Tensor:
    """logits [R, ...] with R = rows (no guidance) or 2 * rows (cond then uncond) -> float64 [rows, ...]."""
    cond = logits[:rows].double()
    if logits.shape[0] == rows or scale == 1:
        return cond
    uncond = logits[rows:].double()
    return uncond + scale * (cond - uncond)


def restrict(logits: torch.Tensor, top_k: int, top_p: float) -> torch.Tensor:
    """Top-k then top-p on [..., V] (temperature already applied); dropped ids get -inf. Ties keep the lower
    id first (stable sort), as the contract."""
    vocab = logits.shape[-1]
    if not (0 < top_k < vocab) and top_p >= 1:
        return logits
    ordered, order = torch.sort(logits, dim=-1, descending=True, stable=True)
    keep = torch.ones_like(ordered, dtype=torch.bool)
    if 0 < top_k < vocab:
        keep[..., top_k:] = False
    if top_p < 1:
        probs = torch.softmax(ordered.masked_fill(~keep, NEG_INF), -1)
        keep &= (probs.cumsum(-1) - probs) < top_p        # the smallest prefix reaching p
    return torch.full_like(logits, NEG_INF).scatter(-1, order, ordered.masked_fill(~keep, NEG_INF))


def draw(guided: torch.Tensor, settings: SamplerSettings, generator: torch.Generator) -> torch.Tensor:
    """Ids [...] drawn from guided float64 logits [..., V] (banned ids already -inf)."""
    if settings.temperature == 0:
        return guided.argmax(-1)
    logits = restrict(guided / settings.temperature, settings.top_k, settings.top_p)
    probs = torch.softmax(logits, -1)
    flat = probs.reshape(-1, probs.shape[-1])
    return torch.multinomial(flat, 1, generator=generator).reshape(probs.shape[:-1])


# --- autoregressive sampling ------------------------------------------------------------------------------

class TextCachedStep:
    """ARStep's arithmetic for a whole batch, with the text side (ARTextKV: the memory projection and every
    layer's cross-attention keys/values) computed once per batch, and each step writing
    its key/value into the cache in place. The self-attention cache has ARStep's layout and semantics
    (slot s holds step s; a step sees slots 0..s)."""

    def __init__(self, step: ARStep, text_states: torch.Tensor, text_mask: torch.Tensor):
        self.model = step.model
        self.cross_k, self.cross_v, self.memory_bias = ARTextKV(self.model)(text_states, text_mask)
        self.cache_k, self.cache_v = step.empty_cache(text_states.shape[0], device=text_states.device)

    def __call__(self, token: torch.Tensor, step: int) -> torch.Tensor:
        m = self.model
        x = m.tok_emb(token) + m.pos_emb.weight[step][None, None]
        for i, block in enumerate(m.blocks):
            attn = block.self_attn
            h = block.ln_self(x)
            self.cache_k[i, :, :, step] = attn.split(attn.k(h))[:, :, 0]
            self.cache_v[i, :, :, step] = attn.split(attn.v(h))[:, :, 0]
            x = x + attn.out(attn.merge(attend(attn.split(attn.q(h)), self.cache_k[i, :, :, : step + 1],
                                               self.cache_v[i, :, :, : step + 1])))
            cross = block.cross_attn
            q = cross.split(cross.q(block.ln_cross(x)))
            x = x + cross.out(cross.merge(attend(q, self.cross_k[i], self.cross_v[i], bias=self.memory_bias)))
            x = x + block.mlp(block.ln_mlp(x))
        return m.head(m.ln_out(x))[:, 0]


class ExportStep:
    """The exported graphs' modules themselves (ARTextKV once, then ARStep, which attends over the whole
    fixed-size cache each step); slower, kept to check TextCachedStep against and as an option."""

    def __init__(self, step: ARStep, text_states: torch.Tensor, text_mask: torch.Tensor):
        self.step = step
        self.cross = ARTextKV(step.model)(text_states, text_mask)
        self.cache_k, self.cache_v = step.empty_cache(text_states.shape[0], device=text_states.device)

    def __call__(self, token: torch.Tensor, step: int) -> torch.Tensor:
        logits, new_k, new_v = self.step(token, torch.tensor([step], device=token.device),
                                         *self.cross, self.cache_k, self.cache_v)
        write_slot(self.cache_k, new_k, step)
        write_slot(self.cache_v, new_v, step)
        return logits


STEP_KINDS = {"text_cached": TextCachedStep, "export": ExportStep}


class ARSampler:
    """Codes of a batch from the autoregressive generator.

    n_tokens given (fixed duration): `end` is banned until a row has its n codes, and the row stops there.
    n_tokens None (auto duration): a row stops at `end` or after max_tokens codes; `end` is banned at
    step 0 so every motion has at least one code (an empty motion cannot be decoded or scored).
    `begin` and `pad` are always banned. Bans apply to the guided logits, before temperature.
    """

    def __init__(self, model: ARTransformer, settings: SamplerSettings, step_kind: str = "text_cached"):
        self.model = model.eval()
        self.step = ARStep(self.model)
        self.settings = settings
        self.step_kind = STEP_KINDS[step_kind]
        self.config = model.config

    @torch.no_grad()
    def __call__(self, text_states: torch.Tensor, text_mask: torch.Tensor, sentence: np.ndarray,
                 n_tokens: Sequence[int] | None, generator: torch.Generator) -> list[np.ndarray]:
        cfg, settings = self.config, self.settings
        sp = cfg.special_tokens
        b = text_states.shape[0]
        guided = settings.guidance_scale != 1
        states, mask = with_uncond(text_states, text_mask, guided)
        step_fn = self.step_kind(self.step, states, mask)
        if n_tokens is not None:
            wanted = torch.tensor(list(n_tokens))
            if int(wanted.min()) < 1 or int(wanted.max()) > cfg.max_tokens:
                raise ValueError(f"n_tokens must be in 1..{cfg.max_tokens}")
            horizon = int(wanted.max())
        else:
            wanted, horizon = None, cfg.max_tokens
        codes = torch.full((b, horizon), -1, dtype=torch.long)
        done = torch.zeros(b, dtype=torch.bool)
        token = torch.full((states.shape[0], 1), sp["begin"], dtype=torch.long)
        for step in range(horizon):
            logits = guide(step_fn(token, step), b, settings.guidance_scale)
            logits[:, sp["begin"]] = NEG_INF
            logits[:, sp["pad"]] = NEG_INF
            if wanted is not None:
                logits[:, sp["end"]] = logits[:, sp["end"]].masked_fill(step < wanted, NEG_INF)
            elif step == 0:
                logits[:, sp["end"]] = NEG_INF
            drawn = draw(logits, settings, generator)
            if wanted is None:
                done |= drawn == sp["end"]
            codes[:, step] = torch.where(done, -1, drawn)
            if wanted is not None:
                done |= step + 1 >= wanted
            if bool(done.all()):
                break
            token = drawn[:, None].repeat(states.shape[0] // b, 1)     # the same token for the uncond rows
        return [row[row >= 0].numpy() for row in codes]


# --- masked sampling ---------------------------------------------------------------------------------------

class MaskedSampler:
    """Code maps [n, C] of a batch from the masked generator (MoMask-style iterative decoding).

    Every row starts fully masked (its n x C positions; the time steps past n are `pad`, which the model's
    temporal attention ignores). At step s of S, `floor(M cos(pi/2 s/S) + 0.5)` of a row's M positions are
    masked: the lowest-scoring ones (ties: lower flat index first). Each masked position draws a token and
    scores it with that token's probability under the guided logits before temperature and filtering; a
    position not masked at a step scores +inf from then on, so it is never re-masked.

    n_tokens None: lengths from the length estimator (`length_mode` "sample" draws from its distribution,
    as MoMask does; "argmax" takes the most likely length).
    """

    def __init__(self, model: MaskedTransformer, settings: SamplerSettings,
                 length_estimator: LengthEstimator | None = None, length_mode: str = "sample"):
        self.model = model.eval()
        self.settings = settings
        self.length_estimator = None if length_estimator is None else length_estimator.eval()
        if length_mode not in ("sample", "argmax"):
            raise ValueError("length_mode is 'sample' or 'argmax'")
        self.length_mode = length_mode
        self.config = model.config

    @torch.no_grad()
    def lengths(self, sentence: np.ndarray, generator: torch.Generator) -> list[int]:
        if self.length_estimator is None:
            raise ValueError("auto duration needs a length estimator")
        logits = self.length_estimator(torch.from_numpy(np.asarray(sentence, np.float32)))["length_logits"]
        logits = logits[:, : self.config.max_tokens]
        if self.length_mode == "argmax":
            picked = logits.argmax(-1)
        else:
            picked = torch.multinomial(torch.softmax(logits.double(), -1), 1, generator=generator)[:, 0]
        return (picked + 1).tolist()

    @torch.no_grad()
    def __call__(self, text_states: torch.Tensor, text_mask: torch.Tensor, sentence: np.ndarray,
                 n_tokens: Sequence[int] | None, generator: torch.Generator) -> list[np.ndarray]:
        cfg, settings = self.config, self.settings
        sp = cfg.special_tokens
        if n_tokens is None:
            n_tokens = self.lengths(sentence, generator)
        lengths = torch.tensor(list(n_tokens))
        if int(lengths.min()) < 1 or int(lengths.max()) > cfg.max_tokens:
            raise ValueError(f"n_tokens must be in 1..{cfg.max_tokens}")
        b, n, c = len(lengths), int(lengths.max()), cfg.columns
        real = (torch.arange(n)[None, :, None] < lengths[:, None, None]).expand(b, n, c).reshape(b, n * c)
        ids = torch.where(real, sp["mask"], sp["pad"])
        score = torch.where(real, 0.0, math.inf).double()
        editable = (lengths * c).double()
        guided = settings.guidance_scale != 1
        states, mask = with_uncond(text_states, text_mask, guided)
        rows = states.shape[0] // b
        rank_of = torch.arange(n * c).expand(b, -1)
        for s in range(settings.steps):
            if s > 0:
                count = torch.floor(editable * math.cos(math.pi / 2 * s / settings.steps) + 0.5).long()
                order = torch.sort(score, dim=1, stable=True).indices
                rank = torch.empty_like(order).scatter_(1, order, rank_of)
                remask = rank < count[:, None]
                ids = ids.masked_fill(remask, sp["mask"])
                score = score.masked_fill(remask, 0.0)
            masked = ids == sp["mask"]
            tokens = ids.reshape(b, n, c).repeat(rows, 1, 1)
            logits = self.model(tokens, states, mask)["logits"].reshape(rows * b, n * c, -1)
            g = guide(logits, b, settings.guidance_scale)                      # [b, n*c, K] float64
            drawn = draw(g, settings, generator)
            confidence = torch.softmax(g, -1).gather(-1, drawn[..., None])[..., 0]
            ids = torch.where(masked, drawn, ids)
            score = torch.where(masked, confidence, math.inf)
        maps = ids.reshape(b, n, c)
        return [maps[i, : int(lengths[i])].numpy() for i in range(b)]
