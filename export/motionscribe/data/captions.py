"""Captions from content and style labels, read from the phrase banks in configs/data_captions.json.

Each clip gets several distinct captions: a few style-free ("a person waves with the right hand"), the
rest with the style woven in as an adjective, an adverb or a noun ("an elderly person slowly waves with the
right hand", "someone walks backward proudly", "a child is waving goodbye"). The same (seed, clip id)
always gives the same captions.
"""
from __future__ import annotations

import json
import random
import re
from functools import lru_cache
from pathlib import Path

from ..paths import CONFIG_DIR

BANK_PATH = CONFIG_DIR / "data_captions.json"
_ADJ_NOUNS = ["person", "person", "figure", "character", "individual"]
_SLOT = re.compile(r"\{(\w+)\}")


class CaptionError(KeyError):
    """A clip whose captions cannot be made: its content or style has no phrase bank entry, or a phrase bank
    file is malformed. A build turns it into that clip's rejection reason."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


@lru_cache(maxsize=4)
def load_bank(path: str | None = None) -> dict:
    return json.loads(Path(path or BANK_PATH).read_text())


def _check_entries(where: str, entries: object, lists: tuple[str, ...], required: tuple[str, ...]) -> list[str]:
    if not isinstance(entries, dict):
        return [f"{where} must be an object of name -> phrases"]
    problems = []
    for name, entry in entries.items():
        if not isinstance(entry, dict):
            problems.append(f"{where}.{name} must be an object")
            continue
        for key in required:
            if key not in entry:
                problems.append(f"{where}.{name} lacks {key!r}")
        for key, value in entry.items():
            if key == "neutral":
                if not isinstance(value, bool):
                    problems.append(f"{where}.{name}.neutral must be true or false")
            elif key not in lists:
                problems.append(f"{where}.{name} has unknown field {key!r} (known: {', '.join(lists)})")
            elif not isinstance(value, list) or not value or not all(isinstance(v, str) and v.strip() for v in value):
                problems.append(f"{where}.{name}.{key} must be a non-empty list of phrases")
    return problems


def merge_bank(path: str | Path, base: dict | None = None) -> dict:
    """The default bank with a user's phrase bank file's ``contents`` and ``styles`` added (same format as
    configs/data_captions.json: content -> {present, ing}, style -> {adj, adv_pre, adv_post, nouns}).
    Raises CaptionError listing every problem."""
    base = base or load_bank()
    try:
        extra = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise CaptionError(f"phrase bank {path}: {exc}") from None
    if not isinstance(extra, dict) or not set(extra) & {"contents", "styles"}:
        raise CaptionError(f'phrase bank {path}: expected {{"contents": {{...}}, "styles": {{...}}}}')
    unknown = sorted(set(extra) - {"contents", "styles", "description"})
    problems = [f"unknown field {k!r}" for k in unknown]
    problems += _check_entries("contents", extra.get("contents", {}), ("present", "ing"), ("present", "ing"))
    problems += _check_entries("styles", extra.get("styles", {}), ("adj", "adv_pre", "adv_post", "nouns"), ())
    if problems:
        raise CaptionError(f"phrase bank {path}: " + "; ".join(problems))
    return {**base, "contents": {**base["contents"], **extra.get("contents", {})},
            "styles": {**base["styles"], **extra.get("styles", {})}}


def article(word: str) -> str:
    w = word.lower()
    if w.startswith(("uni", "use", "eu", "one")):
        return "a"
    return "an" if w[:1] in "aeiou" or w.startswith("hour") else "a"


def _finish(text: str) -> str:
    text = re.sub(r"\s+", " ", text).strip()
    return text[:1].upper() + text[1:] + "."


def _slots(rng: random.Random, bank: dict, content: dict, style: dict) -> dict:
    def pick(xs):
        return rng.choice(xs) if xs else None

    adj = pick(style.get("adj", []))
    adj_noun = None
    if adj:
        adj_noun = f"{article(adj)} {adj} {rng.choice(_ADJ_NOUNS)}"
    adv_post = pick(style.get("adv_post", []))
    return {
        "subject": rng.choice(bank["subjects"]),
        "subject_noun": rng.choice(bank["subject_nouns"]),
        "present": rng.choice(content["present"]),
        "ing": rng.choice(content["ing"]),
        "adj_subject": adj_noun if rng.random() < 0.8 or not adj else f"the {adj} person",
        "adj_subject_noun": adj_noun,
        "adv_pre": pick(style.get("adv_pre", [])),
        "adv_post": adv_post,
        "adv_post_cap": adv_post,
        "style_noun": pick(style.get("nouns", [])),
    }


def _fill(template: str, slots: dict) -> str | None:
    names = _SLOT.findall(template)
    if any(slots.get(n) is None for n in names):
        return None
    return _SLOT.sub(lambda m: slots[m.group(1)], template)


def content_phrases(content: str, bank: dict | None = None) -> dict:
    bank = bank or load_bank()
    try:
        return bank["contents"][content]
    except KeyError:
        raise CaptionError(f"no phrase bank for content {content!r}: give the clip captions in a captions file, "
                           f"or add the content with --phrase-bank FILE (format of {BANK_PATH.name})") from None


def make_captions(content: str, style: str | None, n: int, rng: random.Random, bank: dict | None = None,
                  plain_fraction: float = 0.25) -> list[str]:
    """``n`` distinct captions (fewer only if the banks cannot make that many)."""
    bank = bank or load_bank()
    phrases = content_phrases(content, bank)
    if style and style not in bank["styles"]:
        raise CaptionError(f"no phrase bank for style {style!r}: give the clip captions in a captions file, "
                           f"leave its style empty, or add the style with --phrase-bank FILE")
    style_entry = bank["styles"].get(style or "", {"neutral": True})
    neutral = style_entry.get("neutral", False)
    n_plain = n - max(1, n // 4) if neutral else max(1, round(n * plain_fraction))
    seen: set[str] = set()

    def draw(kind: str, count: int) -> list[str]:
        got: list[str] = []
        for _ in range(60 * n):
            if len(got) >= count:
                break
            text = _fill(rng.choice(bank["templates"][kind]), _slots(rng, bank, phrases, style_entry))
            if text is not None and _finish(text).lower() not in seen:
                seen.add(_finish(text).lower())
                got.append(_finish(text))
        return got

    styled = draw("styled", n - n_plain)
    plain = draw("plain", n - len(styled))
    # a styled caption first: it says the most about the clip
    return styled + plain if not neutral else plain + styled


def clip_captions(clip_id: str, content: str, style: str | None, n: int = 8, seed: int = 0,
                  bank: dict | None = None) -> list[str]:
    """Deterministic captions for one clip: the generator is seeded by (seed, clip id)."""
    return make_captions(content, style, n, random.Random(f"{seed}:{clip_id}"), bank)
