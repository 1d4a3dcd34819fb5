"""Left-right mirroring of 2D motion, visibility, captions and content labels (2CM-GPT style augmentation)."""
from __future__ import annotations

import re

import numpy as np

from ..skeleton import MIRROR

_SWAPS = {
    "left": "right", "right": "left",
    "leftward": "rightward", "rightward": "leftward",
    "leftwards": "rightwards", "rightwards": "leftwards",
    "clockwise": "counterclockwise", "counterclockwise": "clockwise",
    "counter-clockwise": "clockwise", "anticlockwise": "clockwise", "anti-clockwise": "clockwise",
}
# longest first so "counter-clockwise" wins over "clockwise"
_WORD = re.compile(
    r"(?<![A-Za-z])(" + "|".join(sorted(map(re.escape, _SWAPS), key=len, reverse=True)) + r")(?![A-Za-z])",
    re.IGNORECASE,
)


def mirror_motion(motion: np.ndarray) -> np.ndarray:
    """Mirror [..., 18, 2] motion about x = 0: joints swap sides through the coco18 mirror map, x negates.
    The build puts x = 0 at the first frame's mid-hip, so a mirrored clip starts in the same place."""
    out = motion[..., list(MIRROR), :]
    out[..., 0] = -out[..., 0]
    return out


def mirror_visibility(visible: np.ndarray) -> np.ndarray:
    return visible[..., list(MIRROR)]


def _swap(m: re.Match) -> str:
    word = m.group(0)
    new = _SWAPS[word.lower()]
    if word.isupper():
        return new.upper()
    if word[0].isupper():
        return new[0].upper() + new[1:]
    return new


def mirror_text(text: str) -> str:
    """Swap left/right (and clockwise/counterclockwise) words, keeping case: 'turns Left' -> 'turns Right'."""
    return _WORD.sub(_swap, text)


def mirror_label(label: str) -> str:
    """Content label of the mirrored clip: 'walk-turn-left' -> 'walk-turn-right'; side-free labels stay."""
    return mirror_text(label)
