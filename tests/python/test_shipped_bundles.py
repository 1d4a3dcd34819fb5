"""Every shipped bundle listed in public/models/index.json (fixtures aside) is valid, says it is non-commercial,
and its Python ORT outputs are the goldens the Node parity test holds ORT-web to."""
import json

import pytest

from motionscribe import goldens
from motionscribe.manifest import validate_bundle
from motionscribe.paths import CONFIG_DIR, MODELS_DIR, RESULTS_DIR

from closeness import assert_close_json

INDEX = json.loads((MODELS_DIR / "index.json").read_text())
SHIPPED = [b for b in INDEX["bundles"] if b["id"] != "fixtures"]


def test_index_default_is_listed():
    assert INDEX["default"] in {b["id"] for b in INDEX["bundles"]}


@pytest.mark.parametrize("entry", SHIPPED, ids=[b["id"] for b in SHIPPED])
def test_shipped_bundle_is_valid_and_non_commercial(entry):
    folder = (MODELS_DIR / entry["path"]).parent
    manifest = validate_bundle(folder)
    assert not manifest.get("fixture", False)
    assert manifest["provenance"]["commercial_use"] is False and "NC" in manifest["provenance"]["licence"]
    assert (folder / "NOTICE").read_text().lower().count("non-commercial") >= 1


@pytest.mark.parametrize("entry", SHIPPED, ids=[b["id"] for b in SHIPPED])
def test_shipped_bundle_goldens_are_current(entry):
    folder = (MODELS_DIR / entry["path"]).parent
    path = goldens.GOLDEN_DIR / f"{entry['id']}_bundle.json"
    assert path.exists(), f"write them: uv run python -m motionscribe.goldens --bundle {folder} --golden-name {path.name}"
    assert_close_json(json.loads(path.read_text()), goldens.build_bundle_goldens(folder))


def test_sampling_defaults_are_the_validation_sweeps_picks():
    """The test table and the app sample as the validation sweep chose (never tuned on test)."""
    sweep = json.loads((RESULTS_DIR / "sampling_sweep.json").read_text())
    evaluation = json.loads((CONFIG_DIR / "generation_eval.json").read_text())["rows"]
    bundle = {g["id"]: g["defaults"] for g in json.loads((CONFIG_DIR / "bundle_bandai.json").read_text())["generators"]}
    assert sweep["split"] == "val" and sweep["rows"]
    plan = json.loads((CONFIG_DIR / "sampling_sweep.json").read_text())
    # a sweep row standing for another row ("row") is an ablation: it applies nothing (motionscribe.eval.sweep)
    targets = {**{key: key for key in sweep["rows"] if "row" not in plan["rows"].get(key, {})}, **plan.get("follow", {})}
    for key, leader in targets.items():
        picked = sweep["rows"][leader]["picked"]
        assert picked, f"{leader}: no setting kept Diversity near real"
        for name, value in picked.items():
            assert evaluation[key]["sampling"][name] == value, (key, name)
            if key in bundle:   # a swept row that does not ship (a study's row) is a test-table row only
                assert bundle[key][name] == value, (key, name)
    assert set(bundle) <= set(targets), f"shipped without a validation pick: {sorted(set(bundle) - set(targets))}"
