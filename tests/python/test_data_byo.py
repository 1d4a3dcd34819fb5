"""Bring your own BVH: a folder of clips with any names (or one .bvh file), a captions file, the built-in rig
maps for CMU and Mixamo names, one summary of rejections by reason, meaningful exit codes, and the card
written next to the data. Every BVH is generated here from the tiny humanoid in test_data_helpers."""
import json

import numpy as np
import pytest

from motionscribe.data.build import (DEFAULT_CONFIG, EXIT_ALL_CONVERTED, EXIT_NOTHING_CONVERTED, EXIT_SOME_REJECTED,
                                     BuildError, build, main)
from motionscribe.data.captions_file import CaptionsFileError, read_captions_file
from motionscribe.data.card import card_matches
from motionscribe.paths import REPO_ROOT
from test_data_helpers import RIG_NAMES, humanoid_bvh, swing, walking_root

CARD_COPY = REPO_ROOT / "docs" / "dataset-card.md"


def walk(rig="cmu", frames=40, frame_time=1 / 30, names=None):
    return humanoid_bvh(frames, rig, names=names, root_pos=walking_root(frames), frame_time=frame_time,
                        rotations={"r_upleg": swing(frames), "l_upleg": -swing(frames),
                                   "l_arm": swing(frames, 20), "r_arm": -swing(frames, 20)})


def wave(rig="mixamo", frames=40):
    z = np.zeros((frames, 3))
    z[:, 2] = np.linspace(0, 150, frames)
    return humanoid_bvh(frames, rig, rotations={"l_arm": z})


def run(argv):
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    return exit_.value.code


@pytest.fixture(scope="module")
def own(tmp_path_factory):
    """Own clips, some of them bad, built through the CLI."""
    root = tmp_path_factory.mktemp("own")
    src = root / "clips"
    (src / "session 2").mkdir(parents=True)
    (src / "Stroll_01.BVH").write_text(walk("cmu"))
    (src / "session 2" / "greet.bvh").write_text(wave("mixamo"))
    (src / "jog24.bvh").write_text(walk("cmu", frames=32, frame_time=1 / 24))
    (src / "cartwheel.bvh").write_text(walk("cmu"))  # content with no phrase bank and no captions
    (src / "strut.bvh").write_text(walk("cmu"))  # style with no phrase bank
    (src / "unnamed.bvh").write_text(walk("cmu"))  # no captions row, not a Bandai name
    alien = dict(RIG_NAMES["cmu"], l_arm="arm_upper_l", r_arm="arm_upper_r", head="skull")
    for i in range(3):  # one reason, three clips: reported once
        (src / f"alien_{i}.bvh").write_text(walk(names=alien))
    (src / "notes.txt").write_text("not a clip")
    captions = root / "captions.csv"
    captions.write_text(
        "file,captions,content,style\n"
        "stroll_01,,walk,\n"  # file names match case-sensitively: this row names no clip
        "Stroll_01,A person strolls forward.|Someone takes a slow walk.,walk,\n"
        "session 2/greet.bvh,,wave-left-hand,happy\n"
        "jog24,A person jogs in place.,,\n"
        "cartwheel,,cartwheel,\n"
        "strut,,walk,sassy\n"
        + "".join(f"alien_{i},A person walks.,walk,\n" for i in range(3)))
    out = root / "out"
    card_before = CARD_COPY.read_text() if CARD_COPY.exists() else None
    code = run(["--source", str(src), "--out", str(out), "--captions", str(captions), "--workers", "1",
                "--name", "My clips", "--licence", "CC0"])
    index = json.loads((out / "clips.json").read_text())
    return {"root": root, "out": out, "index": index, "code": code, "card_before": card_before}


def test_any_names_and_case_convert(own):
    ids = {c["source_id"] for c in own["index"]["clips"]}
    assert ids == {"Stroll_01", "greet", "jog24"}
    greet = next(c for c in own["index"]["clips"] if c["id"] == "greet")
    assert greet["rig"] == "mixamo" and greet["content"] == "wave-left-hand" and greet["style"] == "happy"
    assert any("happ" in t.lower() or "cheer" in t.lower() or "joy" in t.lower() for t in greet["captions"]), greet["captions"]
    stroll = next(c for c in own["index"]["clips"] if c["id"] == "Stroll_01")
    assert stroll["rig"] == "cmu" and stroll["captions"] == ["A person strolls forward.", "Someone takes a slow walk."]
    assert stroll["dataset"] == "clips" and stroll["style"] == "none"
    jog = next(c for c in own["index"]["clips"] if c["id"] == "jog24")
    assert jog["content"] == "unlabelled" and jog["src_fps"] == pytest.approx(24, abs=1e-3)


def test_rejections_have_reasons_and_the_exit_code_says_some(own):
    assert own["code"] == EXIT_SOME_REJECTED
    reasons = {r["id"]: r["reason"] for r in own["index"]["rejected"]}
    assert set(reasons) == {"cartwheel", "strut", "unnamed", "alien_0", "alien_1", "alien_2"}
    assert "no phrase bank for content 'cartwheel'" in reasons["cartwheel"]
    assert "no phrase bank for style 'sassy'" in reasons["strut"]
    assert "no captions" in reasons["unnamed"] and "--captions" in reasons["unnamed"]
    rig = reasons["alien_0"]
    assert reasons["alien_1"] == rig  # same skeleton, same reason: the summary counts it once
    cmu = next(line for line in rig.splitlines() if line.strip().startswith("cmu:"))
    assert "LeftArm" in cmu and "RightArm" in cmu and "Head" in cmu and "of 14 required joints found" in cmu
    assert "_End" not in rig  # End Sites are never listed
    assert "arm_upper_l" in rig  # the file's own joints are, to write a map from


def test_one_summary_line_per_reason(own, capsys, tmp_path):
    src = own["root"] / "clips"
    run(["--source", str(src), "--out", str(tmp_path / "o"), "--captions", str(own["root"] / "captions.csv"),
         "--workers", "1"])
    out = capsys.readouterr().out
    assert out.count("no rig map covers this skeleton") == 1
    assert "3 clip(s), e.g. alien_0, alien_1, alien_2: RigMapError: no rig map covers" in out
    assert "3 clips converted, 6 rejected" in out
    assert "1 captions file row(s) name no BVH in the source: stroll_01" in out  # names match case-sensitively


def test_card_next_to_the_data_with_real_fps(own):
    card = (own["out"] / "CARD.md").read_text()
    assert card.startswith("# Dataset card: My clips") and "CC0" in card
    assert "CC BY-NC" not in card and "Bandai-Namco-Research" not in card and "2306.08861" not in card
    assert "frames in the source BVH (24-30 fps)" in card
    assert "| 3 | `alien_0`, `alien_1`, `alien_2` | RigMapError: no rig map covers" in card
    after = CARD_COPY.read_text() if CARD_COPY.exists() else None
    assert after == own["card_before"]  # the committed card describes the Bandai build only


def test_single_bvh_file_as_source(tmp_path):
    clip = tmp_path / "Spin.BVH"
    clip.write_text(walk("mixamo"))
    caps = tmp_path / "caps.json"
    caps.write_text(json.dumps([{"file": "Spin.BVH", "captions": ["A person walks forward."]}]))
    assert run(["--source", str(clip), "--out", str(tmp_path / "out"), "--captions", str(caps)]) == EXIT_ALL_CONVERTED
    index = json.loads((tmp_path / "out" / "clips.json").read_text())
    assert [c["id"] for c in index["clips"]] == ["Spin", "Spin_M"] and index["clips"][0]["rig"] == "mixamo"
    assert index["clips"][1]["captions"] == ["A person walks forward."]


def test_nothing_converted_and_bad_arguments_exit_2(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert run(["--source", str(empty), "--out", str(tmp_path / "o1")]) == EXIT_NOTHING_CONVERTED
    assert "no .bvh files" in capsys.readouterr().err
    assert run(["--source", str(tmp_path / "missing"), "--out", str(tmp_path / "o2")]) == EXIT_NOTHING_CONVERTED
    assert "does not exist" in capsys.readouterr().err
    not_archive = tmp_path / "clip.txt"
    not_archive.write_text("hello")
    assert run(["--source", str(not_archive), "--out", str(tmp_path / "o3")]) == EXIT_NOTHING_CONVERTED
    assert "not a folder, a .bvh file" in capsys.readouterr().err
    one = tmp_path / "one.bvh"
    one.write_text(walk())
    assert run(["--source", str(one), "--out", str(tmp_path / "o4")]) == EXIT_NOTHING_CONVERTED  # no captions
    assert "0 clips converted, 1 rejected" in capsys.readouterr().out
    assert run(["--source", str(one), "--out", str(tmp_path / "o5"), "--rig-map", "nosuchrig"]) == EXIT_NOTHING_CONVERTED
    assert "built-in maps: bandai, cmu, mixamo, smpl22" in capsys.readouterr().err


def test_captions_file_names_every_bad_row(tmp_path):
    bad = tmp_path / "caps.csv"
    bad.write_text("file,captions,content,style,mood\n"
                   "a,,walk,,calm\n"            # unknown column
                   ",A person walks.,,,\n"      # no file
                   "b,,,,\n"                    # neither captions nor content
                   "c,A person walks.||,,,\n"   # an empty caption
                   "d,A person walks.,,,\n"
                   "d.bvh,A person runs.,,,\n")  # d twice
    with pytest.raises(CaptionsFileError) as err:
        read_captions_file(bad)
    msg = str(err.value)
    assert "5 bad row(s)" in msg
    for expected in ('line 1: unknown column "mood"', 'line 3: "file" is empty',
                     'line 4: give "captions" or a "content"', "line 5: \"captions\" holds an empty caption",
                     'line 7: "d" is already given on caps.csv line 6'):
        assert expected in msg, expected
    bad_json = tmp_path / "caps.json"
    bad_json.write_text(json.dumps([{"file": "a", "captions": [1, 2]}, "x", {"file": 3, "content": "walk"}]))
    with pytest.raises(CaptionsFileError) as err:
        read_captions_file(bad_json)
    msg = str(err.value)
    assert "row 0: \"captions\" must be a list of strings" in msg and "row 1: expected an object" in msg
    assert 'row 2: "file" must be a string' in msg
    src = tmp_path / "src"
    src.mkdir()
    (src / "a.bvh").write_text(walk())
    with pytest.raises(BuildError, match="bad row"):
        build(str(src), str(tmp_path / "out"), json.loads(DEFAULT_CONFIG.read_text()), workers=1, progress=False,
              captions=str(bad))


def test_phrase_bank_adds_a_content(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    (src / "cw.bvh").write_text(walk())
    caps = tmp_path / "caps.csv"
    caps.write_text("file,content\ncw,cartwheel\n")
    bank = tmp_path / "bank.json"
    bank.write_text(json.dumps({"contents": {"cartwheel": {"present": ["does a cartwheel"], "ing": ["doing a cartwheel"]}}}))
    index = build(str(src), str(tmp_path / "out"), json.loads(DEFAULT_CONFIG.read_text()), workers=1,
                  progress=False, captions=str(caps), phrase_bank=str(bank))
    caps0 = index["clips"][0]["captions"]
    assert caps0 and all("cartwheel" in c for c in caps0)
    bank.write_text(json.dumps({"contents": {"cartwheel": {"present": []}}}))
    with pytest.raises(BuildError, match="contents.cartwheel lacks 'ing'.*present must be a non-empty list"):
        build(str(src), str(tmp_path / "out2"), json.loads(DEFAULT_CONFIG.read_text()), workers=1, progress=False,
              captions=str(caps), phrase_bank=str(bank))


def test_card_copy_ignores_the_build_time():
    a = "# Dataset card\n\n| build | 24.1 s from `x` (3 BVH files seen) |\n| rows | 3 |\n"
    assert card_matches(a, a.replace("24.1", "31.9"))
    assert not card_matches(a, a.replace("| 3 |", "| 4 |"))


def test_every_shared_rig_map_meets_the_schema():
    from motionscribe.data.rigmap import RIG_DIR, load_rig_map
    names = sorted(p.stem for p in RIG_DIR.glob("*.json"))
    assert names == ["bandai", "cmu", "mixamo", "smpl22"]
    for name in names:
        assert load_rig_map(name).name == name


def test_rig_map_schema_errors_name_the_field(tmp_path):
    from motionscribe.data.rigmap import load_rig_map
    spec = json.loads((REPO_ROOT / "contracts" / "rigs" / "cmu.json").read_text())
    spec["joints"]["neck"] = ""
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(spec))
    with pytest.raises(ValueError, match="joints/neck"):
        load_rig_map(p)


def test_bvh_import_golden_is_current():
    from motionscribe.data.bvh_golden import GOLDEN, golden
    assert json.loads(GOLDEN.read_text()) == json.loads(json.dumps(golden())), \
        "rerun: cd export && uv run python -m motionscribe.data.bvh_golden"


def test_cgspeed_and_namespaced_mixamo_skeletons_build(tmp_path):
    """The fuller CMU skeleton (hip, lower-back, neck and clavicle joints) and a 'mixamorig1:' namespace."""
    from motionscribe.data.bvh_golden import synthetic_bvh
    from motionscribe.data.source import count_bvh
    import zipfile
    src = tmp_path / "src"
    src.mkdir()
    (src / "01_01.bvh").write_text(synthetic_bvh(36, 30.0, "ZXY"))
    with zipfile.ZipFile(src / "more.ZIP", "w") as zf:
        zf.writestr("takes/Take 7.Bvh", synthetic_bvh(30, 24.0, "XYZ", "mixamorig1:", positions_everywhere=True))
    assert count_bvh(src) == 2
    caps = tmp_path / "caps.json"
    caps.write_text(json.dumps({"clips": [{"file": "01_01", "content": "walk"},
                                          {"file": "takes/Take 7.bvh", "content": "walk", "style": "happy"}]}))
    index = build(str(src), str(tmp_path / "out"), json.loads(DEFAULT_CONFIG.read_text()), workers=1, progress=False,
                  captions=str(caps))
    assert index["rejected"] == []
    rigs = {c["id"]: c["rig"] for c in index["clips"] if not c["mirror"]}
    assert rigs == {"01_01": "cmu", "Take 7": "mixamo"}


def _json_values():
    from hypothesis import strategies as st
    scalars = st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=12)
    fields = st.sampled_from(["file", "captions", "content", "style", "mood"])
    return st.recursive(scalars, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(fields | st.text(max_size=5), inner, max_size=5),
                        max_leaves=12)


def test_any_captions_file_gives_rows_or_a_clear_error(tmp_path_factory):
    """Hypothesis: arbitrary JSON values and CSV text either read as rows or raise CaptionsFileError."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st
    folder = tmp_path_factory.mktemp("caps")

    def check(name: str, text: str) -> None:
        p = folder / name
        p.write_text(text, encoding="utf-8")
        try:
            rows = read_captions_file(p)
        except CaptionsFileError as exc:
            assert str(exc) and len(str(exc).splitlines()[0]) < 400
            return
        for label in rows.values():
            assert label.captions or label.content

    @settings(max_examples=300, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
    @given(_json_values())
    def json_files(value):
        check("c.json", json.dumps(value))

    @settings(max_examples=300, derandomize=True)
    @given(st.lists(st.lists(st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=8), max_size=5), max_size=6))
    def csv_files(cells):
        check("c.csv", "file,captions,content,style\n" + "\n".join(",".join(r) for r in cells))

    json_files()
    csv_files()


def test_card_copy_only_for_a_full_bandai_build_whose_data_changed(tmp_path):
    from motionscribe.data.build import copy_card
    out = tmp_path / "out"
    out.mkdir()
    card = "# Dataset card: x\n\n| build | 24.1 s from `x` (3 BVH files seen) |\n| rows | 3 |\n"
    (out / "CARD.md").write_text(card)
    dest = tmp_path / "docs" / "dataset-card.md"
    cfg = {"card_copy": str(dest)}  # absolute: REPO_ROOT / it is itself
    assert copy_card({"bandai_release": False}, out, cfg, None) is None and not dest.exists()
    assert copy_card({"bandai_release": True}, out, cfg, 10) is None and not dest.exists()  # --limit
    assert copy_card({"bandai_release": True}, out, cfg, None) == dest and dest.read_text() == card
    (out / "CARD.md").write_text(card.replace("24.1", "30.5"))
    assert copy_card({"bandai_release": True}, out, cfg, None) is None and dest.read_text() == card
    (out / "CARD.md").write_text(card.replace("| 3 |", "| 4 |"))
    assert copy_card({"bandai_release": True}, out, cfg, None) == dest and "| 4 |" in dest.read_text()
