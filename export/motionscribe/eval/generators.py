"""Batched torch text-to-motion generators for the evaluation protocol (protocol.Generator).

Each wrapper answers `generate(captions, lengths, rng) -> [motion [T, 18, 2]]`:
- `TokenGenerator` over an autoregressive or a masked token sampler, then the tokenizer's decoder;
- `NearestCaptionRetrieval`, the non-learned baseline: the train motion whose caption is nearest (MiniLM
  sentence cosine) to the prompt.

The samplers follow contracts/README.md ("Sampling"): guidance `u + g (c - u)` on the logits, then
temperature, top-k, top-p and a categorical draw; masked decoding re-masks the least confident positions
on a cosine schedule. The draws come from a torch generator seeded once per call (from the protocol's
numpy stream), so a seed repeats; bit-exact agreement with the browser is the job of
motionscribe.sampling, not of this module. Everything runs on batches: the autoregressive sampler keeps a
key/value cache (one new token per step, the prefix is never recomputed), the masked sampler runs each
of its iterations on the whole batch.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import torch

from ..models.ar.transformer import ARStep, ARTextKV, ARTransformer
from ..models.attention import attend
from ..models.length_estimator import LengthEstimator
from ..models.mask_transformer.transformer import MaskedTransformer
from ..models.vq import DOWNSAMPLE, MotionVQ
from ..sampling import SamplerSettings, write_slot
from ..train.textcache import EncodeFn, TextCache

NEG_INF = float("-inf")


# --- text features ----------------------------------------------------------------------------------------

class TextFeatures:
    """Frozen-MiniLM token states and sentence embeddings by caption: from the training text caches where a
    caption is cached, else encoded once (lazily loading the encoder) and remembered."""

    def __init__(self, caches: Sequence[TextCache] = (), encoder: Callable[[], tuple[EncodeFn, dict]] | None = None):
        self.caches = list(caches)
        self._encoder_factory = encoder
        self._encode: EncodeFn | None = None
        self._memo: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def _lookup(self, caption: str) -> tuple[np.ndarray, np.ndarray] | None:
        for cache in self.caches:
            row = cache.row.get(caption)
            if row is not None:
                start, n = int(cache.offsets[row]), int(cache.lengths[row])
                return (np.asarray(cache.states[start:start + n], np.float32),
                        np.asarray(cache.sentence[row], np.float32))
        return None

    def _ensure(self, captions: Sequence[str]) -> None:
        missing = []
        for caption in dict.fromkeys(captions):
            if caption in self._memo:
                continue
            found = self._lookup(caption)
            if found is None:
                missing.append(caption)
            else:
                self._memo[caption] = found
        if not missing:
            return
        if self._encode is None:
            if self._encoder_factory is None:
                from ..train.textcache import minilm_encoder

                self._encoder_factory = minilm_encoder
            self._encode = self._encoder_factory()[0]
        for start in range(0, len(missing), 64):
            chunk = missing[start:start + 64]
            with torch.no_grad():
                states, mask, sentence = self._encode(chunk)
            for row, caption in enumerate(chunk):
                n = int(np.asarray(mask[row]).sum())
                self._memo[caption] = (np.asarray(states[row, :n], np.float32), np.asarray(sentence[row], np.float32))

    def batch(self, captions: Sequence[str]) -> tuple[torch.Tensor, torch.Tensor]:
        """text_states float32 [B, L, H] zero-padded to the longest, text_mask int64 [B, L]."""
        self._ensure(captions)
        states = [self._memo[c][0] for c in captions]
        longest = max(len(s) for s in states)
        out = torch.zeros(len(states), longest, states[0].shape[1])
        mask = torch.zeros(len(states), longest, dtype=torch.long)
        for b, s in enumerate(states):
            out[b, : len(s)] = torch.from_numpy(s)
            mask[b, : len(s)] = 1
        return out, mask

    def sentence(self, captions: Sequence[str]) -> np.ndarray:
        """float32 [B, H], L2-normalised."""
        self._ensure(captions)
        return np.stack([self._memo[c][1] for c in captions])

    def token_count(self, caption: str) -> int:
        self._ensure([caption])
        return len(self._memo[caption][0])


def with_uncond(states: torch.Tensor, mask: torch.Tensor, guided: bool) -> tuple[torch.Tensor, torch.Tensor]:
    """Rows [cond..., uncond...]: the unconditional rows repeat the text with an all-zero mask (contract)."""
    if not guided:
        return states, mask
    return torch.cat([states, states]), torch.cat([mask, torch.zeros_like(mask)])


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


# --- the protocol's Generator ------------------------------------------------------------------------------

TokenSampler = Callable[[torch.Tensor, torch.Tensor, np.ndarray, Sequence[int] | None, torch.Generator],
                        list[np.ndarray]]


@dataclass
class Timer:
    """Wall time of whole generate calls (text lookup, sampling, decoding) and how many motions they gave."""
    seconds: float = 0.0
    samples: int = 0
    calls: int = 0

    def add(self, seconds: float, samples: int) -> None:
        self.seconds += seconds
        self.samples += samples
        self.calls += 1

    def summary(self) -> dict:
        return {"seconds": self.seconds, "samples": self.samples, "calls": self.calls,
                "ms_per_sample": 1000 * self.seconds / max(1, self.samples)}


def torch_generator(rng: np.random.Generator) -> torch.Generator:
    return torch.Generator().manual_seed(int(rng.integers(0, 2**63 - 1)))


def frames_to_tokens(frames: int, max_tokens: int) -> int:
    """A motion of `frames` frames is ceil(frames / 4) tokens (the contract pads to a multiple of 4), at
    most max_tokens (196 frames): longer motions are generated at the longest length the models know."""
    return max(1, min(max_tokens, -(-int(frames) // DOWNSAMPLE)))


class TokenGenerator:
    """protocol.Generator over a token sampler and a tokenizer.

    duration "fixed": each motion gets the real motion's length in tokens (T2M-GPT / MoMask evaluation) and
    is trimmed to the real frame count; "auto": the generator decides (AR: end token; masked: length
    estimator) and `lengths` is ignored. Prompts are batched `batch_size` at a time, sorted by length so a
    batch wastes little on its longest member."""

    def __init__(self, sampler: TokenSampler, tokenizer: MotionVQ, text: TextFeatures, max_tokens: int,
                 batch_size: int = 64, duration: str = "fixed"):
        if duration not in ("fixed", "auto"):
            raise ValueError("duration is 'fixed' or 'auto'")
        self.sampler, self.tokenizer, self.text = sampler, tokenizer.eval(), text
        self.max_tokens, self.batch_size, self.duration = max_tokens, batch_size, duration
        self.timer = Timer()

    def __call__(self, captions: Sequence[str], lengths: Sequence[int] | None,
                 rng: np.random.Generator) -> list[np.ndarray]:
        start = time.perf_counter()
        generator = torch_generator(rng)
        fixed = self.duration == "fixed"
        if fixed and lengths is None:
            raise ValueError("fixed duration needs the lengths")
        n_tokens = [frames_to_tokens(t, self.max_tokens) for t in lengths] if fixed else None
        key = (lambda i: n_tokens[i]) if fixed else (lambda i: self.text.token_count(captions[i]))
        order = sorted(range(len(captions)), key=key)
        motions: list[np.ndarray | None] = [None] * len(captions)
        for s in range(0, len(order), self.batch_size):
            idx = order[s:s + self.batch_size]
            batch_captions = [captions[i] for i in idx]
            states, mask = self.text.batch(batch_captions)
            codes = self.sampler(states, mask, self.text.sentence(batch_captions),
                                 [n_tokens[i] for i in idx] if fixed else None, generator)
            for i, motion in zip(idx, self.decode(codes)):
                motions[i] = motion[: int(lengths[i])] if fixed else motion
        self.timer.add(time.perf_counter() - start, len(captions))
        return motions

    @torch.no_grad()
    def decode(self, codes: list[np.ndarray]) -> list[np.ndarray]:
        """Decode in groups of equal token count, so no padding ever reaches the convolutions."""
        out: list[np.ndarray | None] = [None] * len(codes)
        groups: dict[int, list[int]] = {}
        for i, c in enumerate(codes):
            groups.setdefault(len(c), []).append(i)
        for idx in groups.values():
            motion = self.tokenizer.decode(torch.from_numpy(np.stack([codes[i] for i in idx])).long()).numpy()
            for row, i in enumerate(idx):
                out[i] = motion[row]
        return out


@dataclass
class RetrievalIndex:
    """Train captions (distinct) with their MiniLM sentence embeddings and the items carrying each."""
    captions: list[str]
    embeddings: np.ndarray                         # float32 [n, H], L2-normalised
    items: list[list[int]]                         # per caption: dataset items with that caption
    motion: Callable[[int], np.ndarray] = field(repr=False)


class NearestCaptionRetrieval:
    """The train motion whose caption is nearest (cosine of MiniLM sentence embeddings) to the prompt; when
    several train items carry that caption, one of them at random. With lengths given, a longer motion is
    cut to the requested length (a shorter one is returned whole)."""

    def __init__(self, index: RetrievalIndex, text: TextFeatures):
        self.index, self.text = index, text
        self.timer = Timer()

    def nearest(self, captions: Sequence[str]) -> np.ndarray:
        similarity = self.text.sentence(captions) @ self.index.embeddings.T
        return similarity.argmax(1)

    def __call__(self, captions: Sequence[str], lengths: Sequence[int] | None,
                 rng: np.random.Generator) -> list[np.ndarray]:
        start = time.perf_counter()
        out = []
        for row, best in enumerate(self.nearest(captions)):
            pool = self.index.items[int(best)]
            motion = self.index.motion(pool[int(rng.integers(len(pool)))])
            out.append(motion if lengths is None else motion[: int(lengths[row])])
        self.timer.add(time.perf_counter() - start, len(captions))
        return out


def retrieval_index(dataset, text: TextFeatures) -> RetrievalIndex:
    """Index a MotionDataset split (the train split for the baseline)."""
    items: dict[str, list[int]] = {}
    for i in range(len(dataset)):
        for caption in dataset.captions(i):
            items.setdefault(caption, []).append(i)
    captions = sorted(items)
    return RetrievalIndex(captions, text.sentence(captions).astype(np.float32), [items[c] for c in captions],
                          dataset.motion)


# --- loading from checkpoints -----------------------------------------------------------------------------

def _state(path: str | Path) -> dict:
    return torch.load(path, map_location="cpu", weights_only=False)


def _weights(model: torch.nn.Module, state: dict) -> torch.nn.Module:
    model.load_state_dict(state["model"])
    return model.eval()


def _ar_from(state: dict) -> ARTransformer:
    from ..models.ar.transformer import ARConfig

    return _weights(ARTransformer(ARConfig.from_dict(state["config"])), state)


def _masked_from(state: dict) -> MaskedTransformer:
    from ..models.mask_transformer.transformer import MaskedConfig

    return _weights(MaskedTransformer(MaskedConfig.from_dict(state["config"])), state)


GENERATOR_KINDS = {"masked": _masked_from, "autoregressive": _ar_from}


def load_ar(path: str | Path) -> tuple[ARTransformer, dict]:
    state = _state(path)
    return _ar_from(state), state


def load_masked(path: str | Path) -> tuple[MaskedTransformer, dict]:
    state = _state(path)
    return _masked_from(state), state


def load_generator(path: str | Path) -> tuple[ARTransformer | MaskedTransformer, dict]:
    """Either generator, by the kind its checkpoint records (one read of the file)."""
    state = _state(path)
    build = GENERATOR_KINDS.get(state.get("kind"))
    if build is None:
        raise SystemExit(f"{path}: kind {state.get('kind')!r} is not a generator ({', '.join(GENERATOR_KINDS)})")
    return build(state), state


def load_length_estimator(path: str | Path) -> tuple[LengthEstimator, dict]:
    from ..models.length_estimator import LengthConfig

    state = _state(path)
    return _weights(LengthEstimator(LengthConfig.from_dict(state["config"])), state), state
