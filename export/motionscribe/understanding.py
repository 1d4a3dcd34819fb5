"""How a prompt was understood: the known caption nearest to it (cosine of the bundle's MiniLM sentence
embeddings), that caption's content and style, and whether the prompt lies inside what the models were
trained on. One rule, read from the bundle's understanding file (manifest `understanding`); the app runs the
same rule in web/engine/understanding.ts, held to this one by tests/web/understanding.test.ts on a golden
this module writes (tests/fixtures/golden/understanding.json).

The rule, for a prompt with sentence embedding e (L2-normalised, as the text encoder returns it):
- score = max over the file's exemplar captions x of e . x (float64 sum of float32 products, ascending
  index); the nearest exemplar (lowest index on ties) gives the content and the style (None when that
  caption names no style);
- english: False when the prompt has a letter past U+024F (a non-Latin script) or more of its words in the
  file's foreign function-word list than in its English one (the encoder is English-only);
- in_domain = english and score >= threshold; the threshold and how it was picked are in the file;
- suggestions: the nearest exemplars, at most one per content, best first;
- weak: the content has fewer source clips than the file's weak_below_clips.

The style menu (issue 18): a prompt generated with a style picked explicitly is not read by the generator as
typed. Its conditioning text is the style caption "A person <phrase> <adverb>." (the understood content's
`phrase`, the picked style's `adverb`, both from the file), one of the caption bank's own training shapes
("{subject} {present} {adv_post}"), so the style the menu names is the style the generator was taught with
those words. Without a picked style the prompt is read as typed.
"""
from __future__ import annotations

import base64
import json
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Sequence

import numpy as np

FORMAT = "motionscribe-understanding"
SUGGESTIONS = 3


@dataclass(frozen=True)
class UnderstoodAs:
    content: str                    # the dataset's content id, e.g. "walk-back"
    content_label: str              # for people: "walking backward"
    style: str | None               # style id, None when the nearest known caption names no style
    style_label: str | None
    score: float                    # cosine to the nearest known caption
    english: bool
    in_domain: bool
    weak: bool                      # the content has too few training clips to be reliable
    nearest: str                    # the nearest known caption
    suggestions: list[str] = field(default_factory=list)

    def line(self) -> str:
        """'walking backward, tired (0.82)', as the app's 'Understood as:' line."""
        parts = [self.content_label] + ([self.style_label] if self.style_label else [])
        weak = ", weakly supported" if self.weak else ""
        return f"{', '.join(parts)} ({self.score:.2f}{weak})"

    def message(self, known: Sequence[str]) -> str | None:
        """The out-of-domain message (None in domain), the words the app shows."""
        if self.in_domain:
            return None
        why = ("The text encoder only reads English, and this prompt does not look English."
               if not self.english else "This model was not trained on motion like this prompt.")
        return (f"{why} Nearest known motion: {self.line()}. It knows: {', '.join(known)}. "
                f"Try: {'; '.join(self.suggestions)}")


def letters(text: str) -> list[str]:
    """Lower-cased runs of Unicode letters (str.isalpha; the app's /\\p{L}+/gu)."""
    words, current = [], []
    for ch in text.lower():
        if ch.isalpha():
            current.append(ch)
        elif current:
            words.append("".join(current))
            current = []
    if current:
        words.append("".join(current))
    return words


def decode_matrix(block: dict) -> np.ndarray:
    if block.get("dtype") != "float32" or block.get("encoding") != "base64":
        raise ValueError("understanding exemplars: expected base64 float32 embeddings")
    data = np.frombuffer(base64.b64decode(block["data"]), dtype="<f4")
    return data.reshape(block["shape"])


def encode_matrix(matrix: np.ndarray) -> dict:
    matrix = np.ascontiguousarray(matrix, dtype="<f4")
    return {"dtype": "float32", "encoding": "base64", "shape": list(matrix.shape),
            "data": base64.b64encode(matrix.tobytes()).decode("ascii")}


class Understanding:
    """The understanding file of one bundle."""

    def __init__(self, data: dict):
        if data.get("format") != FORMAT:
            raise ValueError(f"not an understanding file (format {data.get('format')!r}, expected {FORMAT!r})")
        self.data = data
        self.threshold = float(data["threshold"])
        self.contents = data["contents"]
        self.styles = data["styles"]
        missing = [x["id"] for x in self.contents if "phrase" not in x] + [x["id"] for x in self.styles if "adverb" not in x]
        if missing:
            raise ValueError(f"understanding file: no style-menu phrase or adverb for {', '.join(missing)} "
                             "(rebuild it: python -m motionscribe.eval.understanding)")
        ex = data["exemplars"]
        self.texts = list(ex["texts"])
        self.content_of = np.asarray(ex["content"], np.int64)
        self.style_of = np.asarray(ex["style"], np.int64)
        self.embeddings = decode_matrix(ex["embeddings"]).astype(np.float64)
        if not (len(self.texts) == len(self.content_of) == len(self.style_of) == len(self.embeddings)):
            raise ValueError("understanding exemplars: texts, content, style and embeddings differ in length")
        language = data["language"]
        self.non_latin_above = int(language["non_latin_above"])
        self.english_words = set(language["english"])
        self.foreign_words = set(language["foreign"])

    @classmethod
    def load(cls, path: str | Path, encoder_sha256: str | None = None) -> "Understanding":
        """The file at `path`; with `encoder_sha256` (the bundle's text encoder), refused when its exemplars were
        embedded by another encoder, whose similarities would mean nothing."""
        understanding = cls(json.loads(Path(path).read_text(encoding="utf-8")))
        recorded = understanding.data.get("encoder", {}).get("sha256")
        if encoder_sha256 is not None and recorded != encoder_sha256:
            raise ValueError(f"{path}: its exemplars were embedded by text encoder {recorded}, and this bundle's is "
                             f"{encoder_sha256}; rebuild it (python -m motionscribe.eval.understanding)")
        return understanding

    @cached_property
    def style_ids(self) -> list[str]:
        return [s["id"] for s in self.styles]

    def style_caption(self, content: str, style: str) -> str:
        """The style menu's conditioning text for `content` in `style` (ids), e.g. 'A person walks backward wearily.'"""
        phrase = next((c["phrase"] for c in self.contents if c["id"] == content), None)
        adverb = next((s["adverb"] for s in self.styles if s["id"] == style), None)
        if phrase is None:
            raise ValueError(f"unknown content {content!r}")
        if adverb is None:
            raise ValueError(f"unknown style {style!r}; this bundle knows: {', '.join(self.style_ids)}")
        return f"A person {phrase} {adverb}."

    def conditioning(self, text: str, understood: UnderstoodAs, style: str | None) -> str:
        """What the generator reads for `text`: the text itself, or with a picked `style` the style caption of
        the content it is understood as (`understood`: this file's reading of it)."""
        return text if style is None else self.style_caption(understood.content, style)

    @cached_property
    def known(self) -> list[str]:
        return [c["label"] for c in self.contents]

    def english(self, text: str) -> bool:
        if any(ord(ch) > self.non_latin_above and ch.isalpha() for ch in text):
            return False
        words = letters(text)
        foreign = sum(w in self.foreign_words for w in words)
        return not (foreign > 0 and foreign > sum(w in self.english_words for w in words))

    def similarities(self, embedding: np.ndarray) -> np.ndarray:
        return self.embeddings @ np.asarray(embedding, np.float64).reshape(-1)

    def __call__(self, text: str, embedding: np.ndarray) -> UnderstoodAs:
        sims = self.similarities(embedding)
        order = np.argsort(-sims, kind="stable")
        best = int(order[0])
        content = self.contents[int(self.content_of[best])]
        style_index = int(self.style_of[best])
        style = self.styles[style_index] if style_index >= 0 else None
        english = self.english(text)
        score = float(sims[best])
        suggestions, seen = [], set()
        for i in order:
            c = int(self.content_of[i])
            if c not in seen:
                seen.add(c)
                suggestions.append(self.texts[int(i)])
                if len(suggestions) == SUGGESTIONS:
                    break
        return UnderstoodAs(content=content["id"], content_label=content["label"],
                            style=style["id"] if style else None, style_label=style["label"] if style else None,
                            score=score, english=english, in_domain=english and score >= self.threshold,
                            weak=bool(content["weak"]), nearest=self.texts[best], suggestions=suggestions)

    def ood_score(self, text: str, embedding: np.ndarray) -> float:
        """The calibrated score: the nearest-caption cosine, or -1 for a prompt that does not look English."""
        return float(self.similarities(embedding).max()) if self.english(text) else -1.0
