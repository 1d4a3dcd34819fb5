import copy
import json
import re
import shutil

import pytest

from motionscribe.fixtures import DEFAULT_OUT
from motionscribe.manifest import BundleError, dumps, onnx_entry, validate_bundle, validate_manifest
from motionscribe.paths import REPO_ROOT


@pytest.fixture(scope="module")
def manifest():
    return json.loads((DEFAULT_OUT / "manifest.json").read_text())


@pytest.fixture
def bundle(tmp_path):
    dest = tmp_path / "bundle"
    shutil.copytree(DEFAULT_OUT, dest)
    return dest


def _rewrite(bundle, change):
    path = bundle / "manifest.json"
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data))


def test_committed_fixture_bundle_validates():
    manifest = validate_bundle(DEFAULT_OUT)
    assert manifest["fixture"] is True


def test_onnx_entry_reads_the_graph():
    entry = onnx_entry(DEFAULT_OUT / "generator_ar_conv2d.onnx")
    assert entry["opset"] == 17
    assert [t["name"] for t in entry["inputs"]] == ["token", "step", "cross_k", "cross_v", "memory_bias", "cache_k",
                                                    "cache_v"]
    assert entry["inputs"][0] == {"name": "token", "dtype": "int64", "shape": ["B", 1]}
    assert entry["outputs"][1]["shape"][1] == "B"


BAD_MANIFESTS = json.loads((REPO_ROOT / "tests" / "fixtures" / "bad_manifests.json").read_text())


def _pointer(path):
    return [part.replace("~1", "/").replace("~0", "~") for part in path.split("/")[1:]]


def _parent(doc, path):
    *parents, last = _pointer(path)
    for part in parents:
        doc = doc[int(part)] if isinstance(doc, list) else doc[part]
    return doc, (int(last) if isinstance(doc, list) and last != "-" else last)


def _apply_patch(doc, patch):
    """The RFC 6902 operations the shared bad-manifest cases use: add, replace, remove, copy."""
    for op in patch:
        parent, key = _parent(doc, op["path"])
        if op["op"] == "remove":
            del parent[key]
            continue
        if op["op"] == "copy":
            source, source_key = _parent(doc, op["from"])
            value = copy.deepcopy(source[source_key])
        else:
            value = copy.deepcopy(op["value"])
        if op["op"] == "add" and isinstance(parent, list):
            parent.insert(len(parent) if key == "-" else key, value)
        else:
            parent[key] = value
    return doc


@pytest.mark.parametrize("case", BAD_MANIFESTS["cases"], ids=lambda case: case["name"])
def test_rejects_the_shared_bad_manifests(case):
    base = json.loads((REPO_ROOT / BAD_MANIFESTS["base"]).read_text())
    bad = copy.deepcopy(case["manifest"]) if "manifest" in case else _apply_patch(base, case["patch"])
    with pytest.raises(BundleError, match=re.escape(case["expect"]["python"])):
        validate_manifest(bad)


def test_a_bundle_of_tokenizers_only_is_valid(manifest):
    # no text-to-motion yet, but reconstruction works: generators may be empty (no tokenizers: a shared bad case)
    tokenizers_only = copy.deepcopy(manifest)
    tokenizers_only["generators"] = []
    validate_manifest(tokenizers_only)


def test_wrong_sha256_is_rejected(bundle):
    _rewrite(bundle, lambda m: m["tokenizers"][0]["encoder"].update(sha256="0" * 64))
    with pytest.raises(BundleError, match="sha256"):
        validate_bundle(bundle)


def test_tampered_file_is_rejected(bundle):
    path = bundle / "tokenizer_conv2d_decoder.onnx"
    data = bytearray(path.read_bytes())
    data[-1] ^= 1
    path.write_bytes(bytes(data))
    with pytest.raises(BundleError, match="sha256"):
        validate_bundle(bundle)


def test_missing_file_and_wrong_io_are_rejected(bundle):
    (bundle / "generator_masked_joint2d_length.onnx").unlink()
    with pytest.raises(BundleError, match="missing file"):
        validate_bundle(bundle)


def test_io_names_must_match_graph_and_contract(bundle):
    _rewrite(bundle, lambda m: m["generators"][1]["onnx"]["inputs"][0].update(name="ids"))
    with pytest.raises(BundleError, match="differ from the manifest"):
        validate_bundle(bundle)


def test_graph_in_the_wrong_role_is_rejected(bundle):
    # an encoder graph named as a decoder: sha/io recorded honestly, but its I/O breaks the contract
    def swap(m):
        tok = m["tokenizers"][0]
        tok["decoder"] = copy.deepcopy(tok["encoder"])
    _rewrite(bundle, swap)
    with pytest.raises(BundleError, match="contract"):
        validate_bundle(bundle)


def test_dumps_round_trips(manifest):
    assert json.loads(dumps(manifest)) == manifest
