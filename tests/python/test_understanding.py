"""'Understood as' (motionscribe.understanding): the prompt sets, the rule, the shipped file, the Python API."""
import json
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

from motionscribe.data.captions import load_bank
from motionscribe.eval import understanding as build
from motionscribe.manifest import BundleError, validate_bundle
from motionscribe.understanding import Understanding, decode_matrix, letters
from test_eval_generation import _template_outputs

REPO = Path(__file__).resolve().parents[2]
BANDAI = REPO / "public" / "models" / "bandai"
# the shipped bundle's autoregressive generator, whichever tokenizer it runs over
BANDAI_AR = next(g["id"] for g in json.loads((BANDAI / "manifest.json").read_text())["generators"]
                 if g["kind"] == "autoregressive")
FIXTURES = REPO / "public" / "models" / "fixtures"
GOLDEN = REPO / "tests" / "fixtures" / "golden" / "understanding.json"


def _texts(path: Path) -> list[str]:
    raw = json.loads(path.read_text())
    if "prompts" in raw:
        return [p["text"] for p in raw["prompts"]]
    return [p["text"] for p in raw["in_domain"]] + list(raw["out_of_domain"])


@pytest.fixture(scope="module")
def shipped() -> Understanding:
    return Understanding.load(BANDAI / "understanding.json")


# --- the prompt sets ---

def test_the_free_text_set_covers_every_content_and_style_in_several_voices():
    raw = json.loads(build.PARAPHRASE_SETS["free-text (216)"].read_text())
    bank = load_bank()
    prompts = raw["prompts"]
    assert len(prompts) >= 200 and len({p["text"] for p in prompts}) == len(prompts)
    assert {p["content"] for p in prompts} == set(raw["contents"]) and len(raw["contents"]) == 24
    styles = {p["style"] for p in prompts if "style" in p}
    assert styles <= set(bank["styles"]) and len(styles) == 19
    assert {p["voice"] for p in prompts} >= {"imperative", "fragment", "first_person", "descriptive", "synonym", "typo"}


def test_calibration_has_enough_prompts_each_way_with_valid_labels():
    raw = json.loads(build.CALIBRATION.read_text())
    bank = load_bank()
    assert len(raw["in_domain"]) >= 100 and len(raw["out_of_domain"]) >= 100
    assert {p["content"] for p in raw["in_domain"]} <= set(bank["contents"])
    assert {p["style"] for p in raw["in_domain"] if "style" in p} <= set(bank["styles"])


def test_test_sets_calibration_and_training_text_share_no_prompt():
    norm = lambda t: t.lower().rstrip(".").strip()
    sets = {name: {norm(t) for t in _texts(path)} for name, path in build.PARAPHRASE_SETS.items()}
    calibration = {norm(t) for t in _texts(build.CALIBRATION)}
    names = list(sets)
    assert not sets[names[0]] & sets[names[1]]
    for name in names:
        assert not sets[name] & calibration, name
    bank = load_bank()
    made = set().union(*(_template_outputs(c, bank) for c in bank["contents"]))
    assert not [t for t in sets[names[1]] if t in made]
    clips = REPO / "data" / "bandai" / "clips.json"
    if clips.exists():
        captions = {norm(c) for item in json.loads(clips.read_text())["clips"] for c in item["captions"]}
        assert not [t for t in sets[names[1]] | calibration if t in captions]


# --- the rule ---

def test_letters_are_runs_of_unicode_letters():
    assert letters("Une personne, marche-t-elle? 3x") == ["une", "personne", "marche", "t", "elle", "x"]
    assert letters("人が前に歩く") == ["人が前に歩く"]


def test_language_check(shipped):
    assert shipped.english("a person walks forward")
    assert shipped.english("I'm going for a jog")
    assert not shipped.english("una persona camina hacia adelante")
    assert not shipped.english("une femme marche avec le chien")
    assert not shipped.english("человек идет вперед")
    assert shipped.english("walk to the left, por favor")      # one foreign function word against two English


def test_an_exemplar_is_understood_as_itself(shipped):
    for i in (0, len(shipped.texts) // 2, len(shipped.texts) - 1):
        got = shipped(shipped.texts[i], shipped.embeddings[i])
        assert got.nearest == shipped.texts[i]
        assert got.content == shipped.contents[shipped.content_of[i]]["id"]
        assert got.score == pytest.approx(1.0, abs=1e-4)
        assert got.in_domain and got.english
        assert len(got.suggestions) == 3 and got.suggestions[0] == shipped.texts[i]
        assert len({shipped.content_of[shipped.texts.index(s)] for s in got.suggestions}) == 3


def test_a_non_english_prompt_is_out_of_domain_even_close_to_a_caption(shipped):
    got = shipped("una persona camina hacia adelante", shipped.embeddings[0])
    assert not got.english and not got.in_domain
    assert "only reads English" in got.message(shipped.known)
    assert shipped.ood_score("una persona camina hacia adelante", shipped.embeddings[0]) == -1.0


def test_far_from_every_caption_is_out_of_domain_with_a_message(shipped):
    away = -shipped.embeddings.mean(0)
    away /= np.linalg.norm(away)
    got = shipped("jumping jacks", away)
    assert got.score < shipped.threshold and not got.in_domain
    message = got.message(shipped.known)
    assert "not trained on motion like this" in message and "walking forward" in message


def test_rare_contents_are_marked_weak(shipped):
    weak = {c["id"] for c in shipped.contents if c["weak"]}
    assert weak == {c["id"] for c in shipped.contents if c["clips"] < build.WEAK_BELOW_CLIPS}
    assert {"kick", "dance-short"} <= weak and "walk" not in weak
    i = next(i for i, c in enumerate(shipped.content_of) if shipped.contents[c]["id"] == "kick")
    got = shipped(shipped.texts[i], shipped.embeddings[i])
    assert got.weak and got.line().endswith(", weakly supported)")


def test_threshold_pick_keeps_the_share_asked_for():
    scores = np.arange(100) / 100
    t = build.pick_threshold(scores, 0.95)
    assert (scores >= t).mean() >= 0.95 and (scores >= t + 0.01).mean() < 0.95
    assert build.auroc(np.array([0.9, 0.8]), np.array([0.1, 0.8])) == pytest.approx(0.875)


# --- the shipped file, its results and the golden the app's parity test reads ---

def test_shipped_file_matches_its_results_and_meets_the_calibration_goals(shipped):
    results = json.loads((REPO / "export" / "results" / "understanding.json").read_text())
    cal = results["calibration"]
    assert shipped.threshold == pytest.approx(cal["threshold"], abs=1e-6)
    assert cal["in_domain"] >= 100 and cal["out_of_domain"] >= 100
    assert cal["in_domain_pass"] >= 0.95
    manifest = json.loads((BANDAI / "manifest.json").read_text())
    assert manifest.get("understanding", {}).get("file") == "understanding.json", \
        "the bundle manifest lost its understanding entry (a rebuild?): rerun python -m motionscribe.eval.understanding"
    assert shipped.data["encoder"]["sha256"] == manifest["text_encoder"]["onnx"]["sha256"]


def test_golden_is_what_the_shipped_file_gives(shipped):
    golden = json.loads(GOLDEN.read_text())
    embeddings = decode_matrix(golden["embeddings"])
    assert len(golden["cases"]) == len(embeddings) >= 20
    assert {c["in_domain"] for c in golden["cases"]} == {True, False} and not all(c["english"] for c in golden["cases"])
    for case, e in zip(golden["cases"], embeddings):
        got = shipped(case["text"], e)
        assert (got.content, got.style, got.english, got.in_domain, got.nearest, got.suggestions, got.line()) == \
            (case["content"], case["style"], case["english"], case["in_domain"], case["nearest"], case["suggestions"], case["line"])
        assert got.score == pytest.approx(case["score"], abs=1e-9)
        assert shipped.conditioning(case["text"], got, case["menu_style"]) == case["conditioning"]
    assert len({c["menu_style"] for c in golden["cases"]}) >= 10


def test_a_picked_style_conditions_on_the_style_caption_of_the_understood_content(shipped):
    walk_back = next(i for i, t in enumerate(shipped.texts) if shipped.contents[shipped.content_of[i]]["id"] == "walk-back")
    e = shipped.embeddings[walk_back]
    assert shipped.conditioning("x", shipped("x", e), None) == "x"
    caption = shipped.conditioning("backwards, please", shipped("backwards, please", e), "tired")
    bank = load_bank()
    assert caption == f"A person {bank['contents']['walk-back']['present'][0]} {bank['styles']['tired']['adv_post'][0]}."
    assert sorted(shipped.style_ids) == sorted(bank["styles"])
    with pytest.raises(ValueError, match="unknown style 'sleepy'; this bundle knows: .*tired"):
        shipped.style_caption("walk-back", "sleepy")
    broken = json.loads((BANDAI / "understanding.json").read_text())
    del broken["styles"][0]["adverb"]
    with pytest.raises(ValueError, match="no style-menu phrase or adverb for " + broken["styles"][0]["id"]):
        Understanding(broken)


def test_a_damaged_understanding_file_fails_bundle_validation(tmp_path):
    copy = tmp_path / "fixtures"
    shutil.copytree(FIXTURES, copy)
    build.write_bundle_file(copy, json.loads((BANDAI / "understanding.json").read_text()))
    assert validate_bundle(copy)["understanding"]["file"] == "understanding.json"
    path = copy / "understanding.json"
    path.write_text(path.read_text().replace('"threshold":', '"threshold": ', 1))
    with pytest.raises(BundleError, match="understanding"):
        validate_bundle(copy)


# --- the Python API ---

def test_generate_says_how_the_prompt_was_understood_and_warns_out_of_domain():
    from motionscribe.api import Bundle, OutOfDomainWarning

    bundle = Bundle(BANDAI)
    with warnings.catch_warnings():
        warnings.simplefilter("error", OutOfDomainWarning)
        motion = bundle.generate("a person walks backward wearily", generator=BANDAI_AR, seconds=1, seed=1)
    u = motion.understood_as
    assert u.content == "walk-back" and u.in_domain and u.score > bundle.understanding.threshold
    styled = next(i for i, s in enumerate(bundle.understanding.style_of) if s >= 0)
    u = bundle.understand(bundle.understanding.texts[styled])
    assert u.style == bundle.understanding.styles[bundle.understanding.style_of[styled]]["id"] and u.style_label in u.line()
    with pytest.warns(OutOfDomainWarning, match="only reads English"):
        motion = bundle.generate("una persona camina hacia adelante", generator=BANDAI_AR, seconds=1, seed=1)
    assert not motion.understood_as.in_domain and motion.frames.shape == (20, 18, 2)     # still made: 1 s at 20 fps
    with pytest.warns(OutOfDomainWarning, match="not trained on motion like this"):
        bundle.generate("cooking dinner in the kitchen", generator=BANDAI_AR, seconds=1, seed=1)


def test_the_style_menu_in_the_python_api():
    from motionscribe.api import Bundle
    from motionscribe.requests import RequestError

    bundle = Bundle(BANDAI)
    plain = bundle.generate("a person walks backward", generator=BANDAI_AR, seconds=1, seed=3)
    styled = bundle.generate("a person walks backward", generator=BANDAI_AR, seconds=1, seed=3, style="elderly")
    caption = bundle.understanding.style_caption("walk-back", "elderly")
    assert styled.provenance["style"] == {"id": "elderly", "conditioning": caption} and "style" not in plain.provenance
    assert styled.provenance["prompt"] == "a person walks backward"
    # the generator read the caption: the same tokens as prompting with the caption itself
    direct = bundle.generate(caption, generator=BANDAI_AR, seconds=1, seed=3)
    assert np.array_equal(styled.tokens, direct.tokens) and not np.array_equal(styled.tokens, plain.tokens)
    with pytest.raises(RequestError, match="Unknown style 'sleepy'; this bundle knows: .*elderly"):
        bundle.generate("a person walks backward", generator=BANDAI_AR, seconds=1, style="sleepy")


def test_a_chain_with_a_picked_style_reads_each_segment_as_its_style_caption():
    from motionscribe.api import Bundle

    bundle = Bundle(BANDAI)
    styled = bundle.chain("walk forward, then bow", seconds=1, seed=3, style="tired")
    captions = [bundle.understanding.style_caption(bundle.understand(t).content, "tired") for t in ("walk forward", "bow")]
    direct = bundle.chain(captions, seconds=1, seed=3)
    assert np.array_equal(styled.tokens, direct.tokens)
    assert styled.provenance["style"] == {"id": "tired"} and "style" not in direct.provenance
    assert [s["prompt"] for s in styled.provenance["chain"]["segments"]] == ["walk forward", "bow"]
