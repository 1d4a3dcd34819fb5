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
from .requests import check_token_count
from .sampling import SamplerSettings, auto_length, min_auto_tokens
from .step_functions import write_slot

NEG_INF = float("-inf")


# --- the contract's PRNG, one stream per row ---------------------------------------------------------------

_U32 = 0xFFFFFFFF
_GOLDEN = 0x6D2B79F5


def mulberry32_at(seeds: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """The `counts`-th output (1 = the first) of mulberry32 streams seeded with `seeds`, as float64 in [0, 1).
    The stream's state only ever adds a constant, so any draw is a pure function of (seed, count)."""
    s = (seeds.astype(np.uint64) + counts.astype(np.uint64) * np.uint64(_GOLDEN)) & np.uint64(_U32)
    t = ((s ^ (s >> np.uint64(15))) * (s | np.uint64(1))) & np.uint64(_U32)
    t ^= (t + (((t ^ (t >> np.uint64(7))) * (t | np.uint64(61))) & np.uint64(_U32))) & np.uint64(_U32)
    return ((t ^ (t >> np.uint64(14))) & np.uint64(_U32)).astype(np.float64) / 4294967296.0


class RowStreams:
    """One mulberry32 stream per batch row, seeded with that generation's seed: the contract's "one
    generation uses one PRNG, drawn in order", for a whole batch at once."""

    def __init__(self, seeds: Sequence[int]):
        self.seeds = np.asarray([int(v) & _U32 for v in seeds], dtype=np.uint64)
        self.used = np.zeros(len(self.seeds), dtype=np.int64)

    def uniforms(self, drawing: torch.Tensor) -> torch.Tensor:
        """drawing bool [B, P] -> float64 [B, P]: each row's next draws at its True positions, in order
        (other positions get values no one reads); each row's stream advances by its True count."""
        want = drawing.numpy()
        counts = self.used[:, None] + np.cumsum(want, axis=1)
        self.used += want.sum(axis=1)
        return torch.from_numpy(mulberry32_at(self.seeds[:, None], counts))


# --- one batched categorical draw -------------------------------------------------------------------------

def guide(logits: torch.Tensor, rows: int, scale: float) -> torch.Tensor:
    """logits [R, ...] with R = rows (no guidance) or 2 * rows (cond then uncond) -> float64 [rows, ...]."""
    cond = logits[:rows].double()
    if logits.shape[0] == rows or scale == 1:
        return cond
    uncond = logits[rows:].double()
    return uncond + scale * (cond - uncond)


def softmax(logits: torch.Tensor) -> torch.Tensor:
    """The contract's softmax on float64 [..., V]: exp(l - max) / Z with Z summed in ascending id order."""
    e = torch.exp(logits - logits.max(-1, keepdim=True).values)
    return e / e.cumsum(-1)[..., -1:]


def restrict(logits: torch.Tensor, top_k: int, top_p: float) -> torch.Tensor:
    """Top-k then top-p on [..., V] (temperature already applied); dropped ids get -inf. Ties keep the lower
    id first (stable sort), as the contract."""
    vocab = logits.shape[-1]
    if not (0 < top_k < vocab) and top_p >= 1:
        return logits
    if 0 < top_k < vocab:
        ordered, order = torch.sort(logits, dim=-1, descending=True, stable=True)
        logits = logits.scatter(-1, order[..., top_k:], NEG_INF)
    if top_p < 1:
        probs = softmax(logits)
        ordered, order = torch.sort(probs, dim=-1, descending=True, stable=True)
        before = torch.cat([torch.zeros_like(ordered[..., :1]), ordered.cumsum(-1)[..., :-1]], -1)
        dropped = before >= top_p                          # the smallest prefix reaching p is kept
        logits = logits.masked_fill(torch.zeros_like(dropped).scatter(-1, order, dropped), NEG_INF)
    return logits


def draw(guided: torch.Tensor, settings: SamplerSettings, uniforms: torch.Tensor) -> torch.Tensor:
    """Ids [B, P] from guided float64 logits [B, P, V] (banned ids already -inf) and the rows' uniform draws
    [B, P] (contract step 4: the first id whose running probability sum exceeds r * sum(p))."""
    if settings.temperature == 0:
        return guided.argmax(-1)
    probs = softmax(restrict(guided / settings.temperature, settings.top_k, settings.top_p))
    running = probs.cumsum(-1)
    above = running > (uniforms * running[..., -1])[..., None]
    first = above.int().argmax(-1)
    last_positive = (probs.shape[-1] - 1) - (probs > 0).flip(-1).int().argmax(-1)
    return torch.where(above.any(-1), first, last_positive)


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


def length_logits(estimator: LengthEstimator | None, sentence: np.ndarray, max_tokens: int) -> np.ndarray | None:
    """The length estimator's float32 logits [B, max_tokens] for sentence embeddings [B, H] (None without one)."""
    if estimator is None:
        return None
    with torch.no_grad():
        logits = estimator(torch.from_numpy(np.asarray(sentence, np.float32)))["length_logits"]
    return logits[:, :max_tokens].numpy()


def check_counts(n_tokens: Sequence[int], max_tokens: int) -> torch.Tensor:
    """Each row's token count, checked as motionscribe.requests.check_token_count checks one."""
    return torch.tensor([check_token_count(int(n) if isinstance(n, torch.Tensor) else n, max_tokens)
                         for n in n_tokens])


class ARSampler:
    """Codes of a batch from the autoregressive generator, as contracts/README.md ("Sampling") says: row b
    draws from mulberry32(seeds[b]), so it writes the codes motionscribe.sampling.generate_autoregressive
    writes for that seed.

    n_tokens given (fixed duration): `end` is banned until a row has its n codes, and the row stops there.
    n_tokens None (auto duration): a row stops at `end` or after max_tokens codes; `end` is banned before
    the row's sampling.min_auto_tokens (from the length estimator; 1 without one).
    """

    def __init__(self, model: ARTransformer, settings: SamplerSettings, step_kind: str = "text_cached",
                 length_estimator: LengthEstimator | None = None):
        self.model = model.eval()
        self.step = ARStep(self.model)
        self.settings = settings
        self.step_kind = STEP_KINDS[step_kind]
        self.config = model.config
        self.length_estimator = None if length_estimator is None else length_estimator.eval()

    def floors(self, sentence: np.ndarray, rows: int) -> torch.Tensor:
        """Per row: the fewest codes before `end` may be drawn (auto duration)."""
        logits = length_logits(self.length_estimator, sentence, self.config.max_tokens)
        quantile, most = self.settings.min_length_quantile, self.config.max_tokens
        return torch.tensor([min_auto_tokens(None if logits is None else logits[i], quantile, most)
                             for i in range(rows)])

    @torch.no_grad()
    def __call__(self, text_states: torch.Tensor, text_mask: torch.Tensor, sentence: np.ndarray,
                 n_tokens: Sequence[int] | None, seeds: Sequence[int]) -> list[np.ndarray]:
        cfg, settings = self.config, self.settings
        sp = cfg.special_tokens
        b = text_states.shape[0]
        streams = RowStreams(seeds)
        guided = settings.guidance_scale != 1
        states, mask = with_uncond(text_states, text_mask, guided)
        step_fn = self.step_kind(self.step, states, mask)
        fixed = n_tokens is not None
        wanted = check_counts(n_tokens, cfg.max_tokens) if fixed else None
        floor = wanted if fixed else self.floors(sentence, b)
        horizon = int(wanted.max()) if fixed else cfg.max_tokens
        codes = torch.full((b, horizon), -1, dtype=torch.long)
        done = torch.zeros(b, dtype=torch.bool)
        token = torch.full((states.shape[0], 1), sp["begin"], dtype=torch.long)
        for step in range(horizon):
            logits = guide(step_fn(token, step), b, settings.guidance_scale)
            logits[:, sp["begin"]] = NEG_INF
            logits[:, sp["pad"]] = NEG_INF
            logits[:, sp["end"]] = logits[:, sp["end"]].masked_fill(step < floor, NEG_INF)
            drawing = ~done[:, None] & (settings.temperature != 0)
            drawn = draw(logits[:, None], settings, streams.uniforms(drawing))[:, 0]
            if not fixed:
                done |= drawn == sp["end"]
            codes[:, step] = torch.where(done, -1, drawn)
            if fixed:
                done |= step + 1 >= wanted
            if bool(done.all()):
                break
            token = drawn[:, None].repeat(states.shape[0] // b, 1)     # the same token for the uncond rows
        return [row[row >= 0].numpy() for row in codes]


# --- masked sampling ---------------------------------------------------------------------------------------

class MaskedSampler:
    """Code maps [n, C] of a batch from the masked generator (MoMask-style iterative decoding, as
    contracts/README.md says): row b draws from mulberry32(seeds[b]), so it writes the map
    motionscribe.sampling.generate_masked writes for that seed.

    Every row starts fully masked (its n x C positions; the time steps past n are `pad`, which the model's
    temporal attention ignores). At step s of S, `floor(M cos(pi/2 s/S) + 0.5)` of a row's M positions are
    masked: the lowest-scoring ones (ties: lower flat index first). Each masked position draws a token (in
    flat order) and scores it with that token's probability under the guided logits before temperature and
    filtering; a position not masked at a step scores +inf from then on, so it is never re-masked.

    n_tokens None (auto duration): each row's length is the length estimator's most likely one.
    """

    def __init__(self, model: MaskedTransformer, settings: SamplerSettings,
                 length_estimator: LengthEstimator | None = None):
        self.model = model.eval()
        self.settings = settings
        self.length_estimator = None if length_estimator is None else length_estimator.eval()
        self.config = model.config

    def lengths(self, sentence: np.ndarray) -> list[int]:
        logits = length_logits(self.length_estimator, sentence, self.config.max_tokens)
        if logits is None:
            raise ValueError("auto duration needs a length estimator")
        return [auto_length(row, self.config.max_tokens) for row in logits]

    @torch.no_grad()
    def __call__(self, text_states: torch.Tensor, text_mask: torch.Tensor, sentence: np.ndarray,
                 n_tokens: Sequence[int] | None, seeds: Sequence[int]) -> list[np.ndarray]:
        cfg, settings = self.config, self.settings
        sp = cfg.special_tokens
        lengths = check_counts(self.lengths(sentence) if n_tokens is None else n_tokens, cfg.max_tokens)
        streams = RowStreams(seeds)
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
            drawn = draw(g, settings, streams.uniforms(masked & (settings.temperature != 0)))
            confidence = softmax(g).gather(-1, drawn[..., None])[..., 0]
            ids = torch.where(masked, drawn, ids)
            score = torch.where(masked, confidence, math.inf)
        maps = ids.reshape(b, n, c)
        return [maps[i, : int(lengths[i])].numpy() for i in range(b)]
