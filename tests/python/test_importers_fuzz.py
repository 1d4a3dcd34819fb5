"""Property tests of the Python importers (issue #21 item 3): the BVH reader (motionscribe.data.bvh), the one place
Python reads a file a user brings (the motion and keypoint JSON readers are the browser's, fuzzed by
tests/web/importers.fuzz.test.ts). For any text or bytes, well-formed BVH broken by truncation, token swaps,
deletions, repeats, NaN/Infinity, huge numbers, wrong channel counts and types, `read_bvh` either returns a
motion whose channels and offsets are finite and whose forward kinematics is finite, or raises BvhError with a
short message; never another exception.

Derandomised (a fixed seed), so a run is reproducible; FUZZ_RUNS sets the examples per property (default 150), and
FUZZ_OUT a folder where the inputs tried are written (export/results/fuzzing.json gathers them). Inputs that once
broke the reader are replayed from tests/fixtures/fuzz_regressions.json.
"""
import base64
import json
import os
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from motionscribe.data.bvh import BvhError, forward_kinematics, read_bvh
from motionscribe.paths import REPO_ROOT

RUNS = int(os.environ.get("FUZZ_RUNS", "150"))
MAX_MESSAGE = 300
REGRESSIONS = json.loads((REPO_ROOT / "tests" / "fixtures" / "fuzz_regressions.json").read_text())["python"]
FUZZ = settings(max_examples=RUNS, derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.function_scoped_fixture])
COUNTS: dict[str, dict[str, int]] = {}

AXES = ["X", "Y", "Z"]
number = st.floats(-500, 500, allow_nan=False, width=32).map(lambda v: f"{v:.4f}")


@st.composite
def bvh_text(draw) -> str:
    """A well-formed BVH: a root with position and rotation channels, a chain of joints, End Sites, frames."""
    n_joints = draw(st.integers(1, 5))
    lines = ["HIERARCHY"]
    channel_count = 0

    def channels(position: bool) -> str:
        nonlocal channel_count
        order = draw(st.permutations(AXES))
        names = ([f"{a}position" for a in AXES] if position else []) + [f"{a}rotation" for a in order]
        channel_count += len(names)
        return f"CHANNELS {len(names)} {' '.join(names)}"

    def offset() -> str:
        return "OFFSET " + " ".join(draw(number) for _ in range(3))

    lines += ["ROOT Hips", "{", offset(), channels(True)]
    for j in range(1, n_joints):
        lines += [f"JOINT J{j}", "{", offset(), channels(draw(st.booleans()))]
    lines += ["End Site", "{", offset(), "}"]
    lines += ["}"] * n_joints
    frames = draw(st.integers(1, 4))
    lines += ["MOTION", f"Frames: {frames}", f"Frame Time: {draw(st.sampled_from(['0.0333333', '0.008333', '0.05']))}"]
    for _ in range(frames):
        lines.append(" ".join(draw(number) for _ in range(channel_count)))
    return "\n".join(lines) + "\n"


NASTY_NUMBERS = ["nan", "inf", "-inf", "1e999", "1e308", "-1e308", "1.7e308", "1e300", "1e200", "1e-320", "0", "-0", "0.0",
                 "1e9", "123456789012345678901234567890", "3", "-2", "0.000001", "7", "1"]
NASTY_TOKENS = ["nan", "NaN", "inf", "-inf", "Infinity", "1e999", "-1e400", "1e308", "1e300", "9" * 400, "abc", "", "{", "}",
                "ROOT", "JOINT", "End", "Site", "OFFSET", "CHANNELS", "MOTION", "Frames:", "Frame", "Time:", "0", "-1", "-3",
                "1000000000", "3.5", "0x10", "Xrotation", "Wrotation", "Xposition", "1e-320", "+", "-", "."]


@st.composite
def broken_bvh(draw) -> str:
    text = draw(bvh_text())
    how = draw(st.sampled_from(["swap", "swap", "swap", "renumber", "renumber", "delete", "repeat", "truncate", "random"]))
    if how == "truncate":
        return text[: draw(st.integers(0, len(text)))]
    if how == "random":
        return draw(st.text(max_size=300))
    if how == "renumber":  # the structure kept, only numbers changed: the files the reader most often opens
        tokens = text.replace("\n", " \n ").split(" ")
        numeric = [k for k, tok in enumerate(tokens) if tok.lstrip("-").replace(".", "", 1).isdigit()]
        for _ in range(draw(st.integers(1, 6))):
            tokens[draw(st.sampled_from(numeric))] = draw(st.sampled_from(NASTY_NUMBERS) | st.floats(allow_nan=True).map(repr)
                                                          | st.floats(-1e4, 1e4).map(repr))
        return " ".join(tokens)
    tokens = text.split(" ") if draw(st.booleans()) else text.replace("\n", " \n ").split(" ")
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, len(tokens) - 1))
        if how == "swap":
            tokens[at] = draw(st.sampled_from(NASTY_TOKENS) | st.text(max_size=6))
        elif how == "delete":
            del tokens[at]
            if not tokens:
                break
        else:
            tokens[at:at] = [tokens[at]] * draw(st.integers(1, 3))
    return " ".join(tokens)


def _count(importer: str, outcome: str) -> None:
    counts = COUNTS.setdefault(importer, {"inputs": 0, "accepted": 0, "refused": 0})
    counts["inputs"] += 1
    counts[outcome] += 1


def check_typed_outcome(importer: str, path: Path) -> None:
    """read_bvh gives a finite motion with a finite FK, or a short BvhError; any other exception fails the test."""
    try:
        bvh = read_bvh(path)
    except BvhError as err:
        message = str(err)
        assert 0 < len(message) <= MAX_MESSAGE, message[:400]
        _count(importer, "refused")
        return
    assert bvh.n_frames >= 1
    assert bvh.motion.shape == (bvh.n_frames, sum(len(c) for c in bvh.skeleton.channels))
    assert np.isfinite(bvh.motion).all() and np.isfinite(bvh.skeleton.offsets).all()
    assert np.isfinite(bvh.frame_time) and bvh.frame_time > 0 and np.isfinite(bvh.fps)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow inside FK is a failure too
        positions, _ = forward_kinematics(bvh)
    assert np.isfinite(positions).all()
    _count(importer, "accepted")


@pytest.fixture(scope="module", autouse=True)
def write_counts():
    yield
    out = os.environ.get("FUZZ_OUT")
    if out:
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / "python.json").write_text(json.dumps({"runs_per_property": RUNS, "importers": COUNTS}, indent=1))


@FUZZ
@given(text=broken_bvh())
def test_bvh_text_broken_every_way(text, tmp_path_factory):
    path = tmp_path_factory.getbasetemp() / "fuzz.bvh"
    path.write_text(text, encoding="utf-8")
    check_typed_outcome("BVH", path)


@FUZZ
@given(data=st.binary(max_size=400) | bvh_text().map(lambda t: t.encode("utf-16")) | st.just(b"\xff\xfe\x00HIERARCHY"))
def test_bvh_bytes_that_are_not_utf8_text(data, tmp_path_factory):
    path = tmp_path_factory.getbasetemp() / "fuzz_bytes.bvh"
    path.write_bytes(data)
    check_typed_outcome("BVH", path)


@settings(max_examples=min(RUNS, 10), derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(size=st.sampled_from(["frames", "channels", "depth"]))
def test_bvh_huge_headers(size, tmp_path_factory):
    """A frame count no file holds, thousands of channels on one joint, and joints nested thousands deep."""
    if size == "frames":
        text = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n}\nMOTION\nFrames: 99999999999999\nFrame Time: 0.03\n0 0 0\n"
    elif size == "channels":
        text = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 100000 " + "Xrotation " * 100000 + "\n}\nMOTION\nFrames: 1\nFrame Time: 0.03\n" + "0 " * 100000
    else:
        depth = 5000
        text = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 1\n" + "".join(f"JOINT j{i}\n{{\nOFFSET 0 0 1\n" for i in range(depth)) + "}\n" * (depth + 1)
        text += "MOTION\nFrames: 1\nFrame Time: 0.03\n\n"
    path = tmp_path_factory.getbasetemp() / f"huge_{size}.bvh"
    path.write_text(text)
    check_typed_outcome("BVH (huge)", path)


@pytest.mark.parametrize("case", REGRESSIONS, ids=lambda c: c["name"])
def test_bvh_regressions(case, tmp_path):
    path = tmp_path / "regression.bvh"
    if "base64" in case:
        path.write_bytes(base64.b64decode(case["base64"]))
    else:
        path.write_text(case["text"], encoding="utf-8")
    check_typed_outcome(f"{case['importer']} (regressions)", path)
