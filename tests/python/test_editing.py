"""The chain and compose split rules (contracts/editing.json) on every hand-written case of prompt_split.json,
the body-part columns, and the seam plan and seeds of contracts/README.md."""
import itertools
import json

import pytest

from motionscribe import editing, editing_bundle
from motionscribe.editing import EDITING, chain_split, column_names, compose_split, part_columns, plan_chain
from motionscribe.paths import REPO_ROOT
from motionscribe.requests import RequestError

SPLIT = json.loads((REPO_ROOT / "tests" / "fixtures" / "golden" / "prompt_split.json").read_text())
C6 = [[9, 10], [2, 3, 4], [0, 14, 15, 16, 17], [1, 8, 11], [5, 6, 7], [12, 13]]


@pytest.mark.parametrize("case", SPLIT["chain"], ids=lambda c: c["text"])
def test_chain_split_golden(case):
    assert chain_split(case["text"]) == case["segments"]


@pytest.mark.parametrize("case", SPLIT["compose"], ids=lambda c: c["text"])
def test_compose_split_golden(case):
    split = compose_split(case["text"])
    assert (split.base, split.part, list(split.parts)) == (case["base"], case["part"], case["parts"])


def test_every_golden_case_is_run():
    assert len(SPLIT["chain"]) >= 15 and len(SPLIT["compose"]) >= 10


def test_too_many_segments_names_the_limit():
    text = ", ".join(f"step {i}" for i in range(EDITING.max_segments + 1))
    with pytest.raises(RequestError, match=f"makes {EDITING.max_segments + 1} segments; at most {EDITING.max_segments}"):
        chain_split(text)
    assert len(chain_split(", ".join(f"step {i}" for i in range(EDITING.max_segments)))) == EDITING.max_segments


def test_segments_are_tidy_and_never_empty():
    vocabulary = ["walk", "Bow", "then", "and", ",", "1.", "2)", "First", "arm.", "x;"]
    for words in itertools.product(vocabulary, repeat=4):   # every 4-word text over these words
        for segment in chain_split(" ".join(words)):
            assert segment and segment == segment.strip() and "  " not in segment, words
            assert segment[-1] not in EDITING.end_punctuation, words


def test_columns_are_named_from_the_contract_body_parts():
    assert column_names(C6, 6) == ["right leg", "right arm", "head", "torso", "left arm", "left leg"]
    assert column_names(None, 2) == ["column 1", "column 2"]
    assert part_columns(("right arm", "left arm"), C6, 6) == [1, 4]
    with pytest.raises(RequestError, match="Unknown body part 'tail'"):
        part_columns(("tail",), C6, 6)


def test_seam_plan_and_seeds():
    plan = plan_chain([10, 3, 1, 12], seed=2**32 - 2)
    assert plan.starts == (0, 10, 13, 14) and plan.total == 26
    assert plan.base_seeds == (2**32 - 2, 0, 2, 4) and plan.part_seeds == (2**32 - 1, 1, 3, 5)
    # h_l = min(2, N_j // 2), h_r = min(2, N_j+1 // 2), context 6 each side, clipped to the map
    assert [(s.boundary, s.editable, s.window) for s in plan.seams] == [
        (10, (8, 11), (2, 17)), (13, (12, 13), (6, 19)), (14, (14, 16), (8, 22))]
    assert [s.seed for s in plan.seams] == [6, 7, 8]          # (s + 2n + j) mod 2^32, n = 4
    assert plan_chain([5], seed=9).seams == () and plan_chain([5], seed=9).base_seeds == (9,)


def test_segments_from_a_prompt_or_a_list():
    segments = editing_bundle.segments_of("walk forward while waving the right hand, then bow", seconds=2.0)
    assert [(s.base, s.part, s.parts, s.seconds) for s in segments] == [
        ("walk forward", "waving the right hand", ("right arm",), 2.0), ("bow", None, (), 2.0)]
    assert editing_bundle.segments_of(["walk, then run"])[0].base == "walk, then run"   # a list is taken as given
    with pytest.raises(RequestError, match="at most 8"):
        editing_bundle.segments_of(["walk"] * 9)
