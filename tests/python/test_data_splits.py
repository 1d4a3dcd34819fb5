"""Splits: by clip, stratified by content and style, about 80/5/15, seeded; mirrors follow their clip."""
from collections import Counter, defaultdict

from motionscribe.data.splits import assign_splits, pair_splits
from motionscribe.data.store import paired_entries

FRACTIONS = {"train": 0.80, "val": 0.05, "test": 0.15}


def clips(n_take=20):
    return [{"id": f"{c}_{s}_{t:03d}", "content": c, "style": s}
            for c in ("walk", "run", "wave-left-hand", "bow") for s in ("normal", "happy", "old", "sad", "active")
            for t in range(n_take)]


def test_shares_per_content_and_style():
    rows = clips()
    split = assign_splits(rows, FRACTIONS, seed=0)
    assert set(split) == {r["id"] for r in rows}
    for key in ("content", "style"):
        groups = defaultdict(Counter)
        for r in rows:
            groups[r[key]][split[r["id"]]] += 1
        for name, cnt in groups.items():
            n = sum(cnt.values())
            for s, f in FRACTIONS.items():
                assert abs(cnt[s] / n - f) <= 0.03, (key, name, s, cnt)


def test_small_strata_still_reach_test():
    # one clip per (content, style), as in Bandai dataset-1: every style should still see test clips
    rows = [{"id": f"{c}_{s}", "content": c, "style": s} for c in "abcdefghijklmno" for s in "ABCDEFGHIJKLMNO"]
    split = assign_splits(rows, FRACTIONS, seed=0)
    per_style = defaultdict(Counter)
    for r in rows:
        per_style[r["style"]][split[r["id"]]] += 1
    assert all(c["test"] >= 1 for c in per_style.values())
    assert abs(Counter(split.values())["test"] / len(rows) - 0.15) < 0.02


def test_seeded_and_reproducible():
    rows = clips(5)
    assert assign_splits(rows, FRACTIONS, 1) == assign_splits(list(reversed(rows)), FRACTIONS, 1)
    assert assign_splits(rows, FRACTIONS, 1) != assign_splits(rows, FRACTIONS, 2)


def test_mirror_always_in_the_same_split():
    rows = clips(5)
    split = assign_splits(rows, FRACTIONS, 0)
    entries = [e for r in rows for e in paired_entries(r["id"], r["id"], r["content"], ["A person walks left."])]
    pair_splits(entries, split)
    by_source = defaultdict(set)
    for e in entries:
        by_source[e["source_id"]].add(e["split"])
    assert all(len(s) == 1 for s in by_source.values())
    assert sum(e["mirror"] for e in entries) == len(rows)
    m = next(e for e in entries if e["mirror"] and e["content"] == "wave-right-hand")
    assert m["captions"] == ["A person walks right."]
