"""Train/val/test splits by clip, stratified by content and style; a clip's mirror follows the clip.

Clips are visited in a seeded random order, rarest content first, and each goes to the split that is
furthest behind its target share in the clip's content plus its style (a greedy two-way balance). Every
content and every style therefore gets close to the target fractions; the seed fixes everything.
"""
from __future__ import annotations

import random
from collections import Counter, defaultdict

SPLITS = ("train", "val", "test")


def assign_splits(clips: list[dict], fractions: dict[str, float], seed: int = 0) -> dict[str, str]:
    """clips: dicts with ``id``, ``content``, ``style``. Returns id -> split name."""
    total = sum(fractions.values())
    frac = {s: fractions.get(s, 0.0) / total for s in SPLITS}
    rng = random.Random(f"splits:{seed}")
    n_content = Counter(c["content"] for c in clips)
    order = sorted(clips, key=lambda c: c["id"])
    rng.shuffle(order)
    order.sort(key=lambda c: n_content[c["content"]])  # stable: random within equal counts
    seen: dict[tuple, int] = defaultdict(int)
    got: dict[tuple, int] = defaultdict(int)
    out: dict[str, str] = {}
    for c in order:
        keys = (("content", c["content"]), ("style", c["style"]))
        for k in keys:
            seen[k] += 1

        def deficit(s: str) -> tuple:
            return (sum(frac[s] * seen[k] - got[k + (s,)] for k in keys), frac[s], rng.random())

        best = max(SPLITS, key=deficit)
        for k in keys:
            got[k + (best,)] += 1
        out[c["id"]] = best
    return out


def pair_splits(entries: list[dict], source_split: dict[str, str]) -> None:
    """Give every entry (original or mirror) the split of its source clip, in place."""
    for e in entries:
        e["split"] = source_split[e["source_id"]]
