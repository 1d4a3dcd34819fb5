import numpy as np
import pytest

from motionscribe.eval import durations
from motionscribe.eval.generators import TokenGenerator


def test_shortest_real_clip_by_content():
    assert durations.shortest_by_content([40, 13, 60, 25], ["bow", "dash", "bow", "dash"]) == {"bow": 40, "dash": 13}


def test_short_motions_count_against_a_generator_only_where_no_real_clip_is_that_short():
    shortest = {"bow": 47, "dash": 13}
    frames = [10, 60, 12, 30]                      # at 20 fps: 0.5 s bow (a fault), 3 s bow, 0.6 s dash (fine), 1.5 s dash
    summary = durations.duration_summary(frames, ["bow", "bow", "dash", "dash"], shortest, fps=20)
    assert summary["under_1s"] == 0.5 and summary["under_1s_count"] == 2
    assert summary["under_1s_where_no_real_clip_is"] == 0.5
    assert summary["under_1s_where_no_real_clip_is_count"] == 1 and summary["motions_where_no_real_clip_is"] == 2
    assert summary["by_content"]["bow"]["min_seconds"] == 0.5
    assert summary["by_content"]["dash"]["shortest_real_seconds"] == pytest.approx(0.65)


class _Fixed(TokenGenerator):
    """A TokenGenerator whose motions have the frame counts given, made in auto duration only."""

    def __init__(self, frames):  # no sampler, tokenizer or text: __call__ below stands in for them
        self.duration, self.frames = "fixed", frames

    def __call__(self, captions, lengths, rng):
        assert self.duration == "auto" and lengths is None
        return [np.zeros((n, 18, 2), np.float32) for n in self.frames[: len(captions)]]


def test_auto_duration_row_switches_the_generator_to_auto_and_back():
    generate = _Fixed([8, 40])
    row = durations.auto_duration_row(generate, ["a bow", "a dash"], ["bow", "dash"], {"bow": 47, "dash": 13}, 20)
    assert generate.duration == "fixed"
    assert row["under_1s_where_no_real_clip_is_count"] == 1 and row["motions"] == 2


def test_bundle_prompts_time_every_generator_as_the_app_does_with_and_without_the_ar_floor():
    from motionscribe.paths import MODELS_DIR

    doc = durations.bundle_prompts(MODELS_DIR / "fixtures", prompts=["a person bows"], seeds=[1, 2])
    assert doc["bundle"] == "public/models/fixtures"
    assert [(r["generator"], r["variant"]) for r in doc["runs"]] == [
        ("ar_conv2d", "shipped"), ("ar_conv2d", "no floor"), ("masked_joint2d", "shipped")]
    shipped, no_floor = doc["runs"][0], doc["runs"][1]
    assert shipped["motions"] == 2 and len(shipped["seconds"]["a person bows"]) == 2
    assert min(shipped["seconds"]["a person bows"]) >= min(no_floor["seconds"]["a person bows"])
    assert "| ar_conv2d | no floor |" in durations.prompts_markdown(doc)
