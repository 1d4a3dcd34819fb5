"""Captions: every dataset label covered, several distinct and varied captions per clip, style woven in,
style-free ones too, deterministic."""
import re

from motionscribe.data.captions import clip_captions, load_bank

CONTENTS = ["walk", "run", "dash", "walk-back", "walk-left", "walk-right", "bow", "bye", "guide", "byebye",
            "respond", "call", "punch", "kick", "slash", "dance-long", "dance-short", "walk-turn-left",
            "walk-turn-right", "wave-both-hands", "wave-left-hand", "wave-right-hand", "raise-up-both-hands",
            "raise-up-left-hand", "raise-up-right-hand"]
STYLES = ["normal", "happy", "sad", "angry", "proud", "not-confident", "masculinity", "feminine", "childish",
          "old", "tired", "active", "musical", "giant", "chimpira", "elderly", "exhausted", "masculine", "youthful"]


def style_words(style):
    s = load_bank()["styles"][style]
    return [w for key in ("adj", "adv_pre", "adv_post", "nouns") for w in s.get(key, [])]


def test_every_label_has_a_phrase_bank():
    bank = load_bank()
    assert set(CONTENTS) <= set(bank["contents"])
    assert set(STYLES) <= set(bank["styles"])


def test_deterministic_and_distinct():
    a = clip_captions("dataset-2_walk_elderly_001", "walk", "elderly", 8, seed=3)
    assert a == clip_captions("dataset-2_walk_elderly_001", "walk", "elderly", 8, seed=3)
    assert a != clip_captions("dataset-2_walk_elderly_002", "walk", "elderly", 8, seed=3)
    assert a != clip_captions("dataset-2_walk_elderly_001", "walk", "elderly", 8, seed=4)
    assert len(a) == 8 and len({c.lower() for c in a}) == 8
    assert all(re.fullmatch(r"[A-Z][^.]*\.", c) for c in a)


def test_style_is_woven_in_and_style_free_captions_exist():
    for content in CONTENTS:
        for style in STYLES:
            caps = clip_captions(f"{content}_{style}", content, style, 8)
            assert 6 <= len(caps) <= 10
            words = style_words(style)
            styled = [c for c in caps if any(w.lower() in c.lower() for w in words)]
            plain = [c for c in caps if c not in styled]
            assert plain, (content, style, caps)
            if style != "normal":
                assert len(styled) >= 4, (content, style, caps)


def test_variety_over_many_clips():
    caps = [c for i in range(40) for c in clip_captions(f"clip{i}", "wave-right-hand", "elderly", 8)]
    assert len(set(caps)) >= 150
    openings = {c.split()[0] for c in caps}
    assert len(openings) >= 6
    assert any("an elderly person" in c.lower() for c in caps)
    assert any(" slowly " in c.lower() for c in caps)
