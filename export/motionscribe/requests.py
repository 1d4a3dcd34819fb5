"""The rules a generation request must keep, the browser's own (web/engine/text.ts tokenizeText,
web/engine/duration.ts tokenCountForSeconds, web/engine/engine.ts, web/engine/samplingSettings.ts), in one
place for the Python API, the samplers and the evaluation text encoder. A bad request raises RequestError
(a ValueError) naming the limit, before any model runs."""
from __future__ import annotations

import math
import numbers


class RequestError(ValueError):
    """A request the engine refuses: an empty or over-long prompt, a bad duration, token count, seed or setting."""


def _whole(value) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def check_prompt(text: str) -> None:
    """An empty or blank prompt is refused (text.ts: "Type a description of the motion first.")."""
    if not isinstance(text, str) or text.strip() == "":
        raise RequestError("Type a description of the motion first.")


def check_prompt_tokens(token_count: int, max_tokens: int) -> None:
    """A prompt longer than the text encoder reads is refused rather than silently cut (text.ts)."""
    if token_count > max_tokens:
        raise RequestError(f"The text is {token_count} tokens long; this model reads at most {max_tokens} "
                           f"(about {round(max_tokens * 0.75)} words). Shorten it.")


def check_seconds(seconds) -> float:
    """A duration must be a positive, finite number of seconds (duration.ts); returns it as a float."""
    if isinstance(seconds, bool) or not isinstance(seconds, numbers.Real) or not math.isfinite(seconds) \
            or seconds <= 0:
        raise RequestError(f"Duration must be a positive number of seconds, got {seconds!r}")
    return float(seconds)


def check_token_count(n, max_tokens: int | None) -> int:
    """An exact motion-token count must be a whole number in 1..max_tokens (engine.ts); max_tokens None
    sets no upper limit."""
    if not (_whole(n) and 1 <= n and (max_tokens is None or n <= max_tokens)):
        limit = f"in 1..{max_tokens}" if max_tokens is not None else "1 or more"
        raise RequestError(f"Token count must be a whole number {limit}, got {n!r}")
    return int(n)


def check_prefix(prefix, codebook_size: int, max_tokens: int, n_tokens: int | None) -> list[int]:
    """An autoregressive prefix: whole-number codes in 0..codebook_size-1, leaving at least one token to write
    (fewer than max_tokens, and fewer than a fixed n_tokens); returns it as a list of ints."""
    codes = list(prefix)
    if not all(_whole(c) and 0 <= c < codebook_size for c in codes):
        raise RequestError(f"Prefix codes must be whole numbers in 0..{codebook_size - 1}")
    limit = max_tokens if n_tokens is None else n_tokens
    if len(codes) >= limit:
        what = f"this generator writes at most {max_tokens}" if n_tokens is None else \
            f"the token count ({n_tokens}) must exceed it"
        raise RequestError(f"The prefix is {len(codes)} tokens long, leaving nothing to generate: {what}")
    return [int(c) for c in codes]


def check_seed(seed) -> int:
    """The seed must be a whole number (engine.ts)."""
    if not _whole(seed):
        raise RequestError(f"Seed must be a whole number, got {seed!r}")
    return int(seed)


def check_sampling(settings) -> None:
    """The sampling settings' ranges (samplingSettings.ts checkSampling); the first one out of range is named.
    `settings` is a motionscribe.sampling.SamplerSettings (or anything with its fields)."""
    t, k, p, g, s = settings.temperature, settings.top_k, settings.top_p, settings.guidance_scale, settings.steps
    if not (isinstance(t, numbers.Real) and t >= 0):
        raise RequestError(f"Temperature must be 0 or more, got {t!r}")
    if not (_whole(k) and k >= 0):
        raise RequestError(f"Top-k must be a whole number, 0 or more, got {k!r}")
    if not (isinstance(p, numbers.Real) and 0 < p <= 1):
        raise RequestError(f"Top-p must be in (0, 1], got {p!r}")
    if not (isinstance(g, numbers.Real) and g >= 0):
        raise RequestError(f"Guidance must be 0 or more, got {g!r}")
    if not (_whole(s) and s >= 1):
        raise RequestError(f"Steps must be a whole number, 1 or more, got {s!r}")
