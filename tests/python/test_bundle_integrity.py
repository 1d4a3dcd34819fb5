"""A bundle whose files do not match its manifest (issue #21 item 4): the shared bundle cases of
tests/fixtures/bad_manifests.json (also run by tests/web/bundleIntegrity.test.ts) each stop `api.Bundle` with a
BundleError that says what is wrong and names the file, and a good bundle still loads afterwards. The shipped
bundles record every file's sha256, the text tokenizer's included, exactly as the bundle writer writes them."""
import json
import shutil

import pytest

from motionscribe.api import Bundle
from motionscribe.checksum import sha256_file
from motionscribe.fixtures import DEFAULT_OUT
from motionscribe.manifest import BundleError, add_file_sums, onnx_roles, validate_bundle
from motionscribe.paths import REPO_ROOT

CASES = json.loads((REPO_ROOT / "tests" / "fixtures" / "bad_manifests.json").read_text())["bundle_cases"]
MODELS = REPO_ROOT / "public" / "models"
NOT_ONNX = b"this text is no ONNX graph\n" * 40


def _patch(manifest: dict, ops: list[dict]) -> None:
    """The JSON Patch operations the bundle cases use (replace, add, remove) on object and list members."""
    for op in ops:
        *parents, last = op["path"].split("/")[1:]
        node = manifest
        for part in parents:
            node = node[int(part)] if isinstance(node, list) else node[part]
        key = int(last) if isinstance(node, list) else last
        if op["op"] == "remove":
            del node[key]
        else:
            node[key] = op["value"]


def _damage(folder, manifest: dict, damage: dict) -> None:
    path = folder / damage["file"]
    how = damage["how"]
    if how == "remove":
        path.unlink()
    elif how == "truncate":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    elif how == "flip":
        data = bytearray(path.read_bytes())
        data[len(data) // 2] ^= 0xFF
        path.write_bytes(bytes(data))
    elif how == "not_onnx":
        path.write_bytes(NOT_ONNX)
        entry = next(e for _, _, e in onnx_roles(manifest) if e["file"] == damage["file"])
        entry.update(sha256=sha256_file(path), bytes=len(NOT_ONNX))
    else:
        raise AssertionError(f"unknown damage {how!r}")


@pytest.fixture
def copy_of_fixtures(tmp_path):
    folder = tmp_path / "fixtures"
    shutil.copytree(DEFAULT_OUT, folder)
    return folder


@pytest.mark.parametrize("case", CASES, ids=lambda case: case["name"])
def test_a_bundle_that_does_not_match_its_manifest_is_refused_naming_the_file(case, copy_of_fixtures):
    manifest = json.loads((copy_of_fixtures / "manifest.json").read_text())
    _patch(manifest, case.get("patch", []))
    if "damage" in case:
        _damage(copy_of_fixtures, manifest, case["damage"])
    (copy_of_fixtures / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(BundleError) as refused:
        Bundle(copy_of_fixtures)
    message = str(refused.value)
    assert case["expect"]["python"] in message
    named = case.get("names") or case["damage"]["file"].split("/")[-1]
    assert named in message, message
    # Nothing is left broken for the next bundle: the intact one still loads and generates.
    motion = Bundle(DEFAULT_OUT).generate("a person waves", generator="ar_conv2d", seconds=1, seed=1)
    assert motion.frames.shape[1:] == (18, 2)


def test_a_folder_without_a_manifest_or_with_broken_json_is_named(tmp_path):
    with pytest.raises(BundleError, match="no manifest.json in this folder"):
        Bundle(tmp_path)
    (tmp_path / "manifest.json").write_text('{"schema_version": 1,')
    with pytest.raises(BundleError, match=r"manifest.json: is not valid JSON"):
        Bundle(tmp_path)


@pytest.mark.parametrize("entry", json.loads((MODELS / "index.json").read_text())["bundles"], ids=lambda e: e["id"])
def test_shipped_bundles_record_every_files_sha256(entry, tmp_path):
    folder = (MODELS / entry["path"]).parent
    manifest = validate_bundle(folder)
    recorded = {f["file"] for f in manifest["text_encoder"].get("tokenizer_files", [])}
    assert recorded == {"tokenizer.json", "tokenizer_config.json"}, "run: uv run python -m motionscribe.manifest <bundle>"
    assert all(len(e["sha256"]) == 64 for _, _, e in onnx_roles(manifest))
    # The committed manifest is what the writer writes: recording the sums again changes no byte.
    copy = tmp_path / "bundle"
    copy.mkdir()
    shutil.copy(folder / "manifest.json", copy / "manifest.json")
    tokenizer_dir = manifest["text_encoder"]["tokenizer_dir"]
    (copy / tokenizer_dir).mkdir(parents=True, exist_ok=True)
    for name in recorded:
        shutil.copy(folder / tokenizer_dir / name, copy / tokenizer_dir / name)
    add_file_sums(copy)
    assert (copy / "manifest.json").read_bytes() == (folder / "manifest.json").read_bytes()
