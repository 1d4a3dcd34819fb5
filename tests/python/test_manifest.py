import copy
import json
import shutil

import pytest

from motionscribe.fixtures import DEFAULT_OUT
from motionscribe.manifest import BundleError, dumps, onnx_entry, validate_bundle, validate_manifest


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


def test_schema_rejects_bad_manifests(manifest):
    bad = copy.deepcopy(manifest)
    bad["skeleton"] = "coco17"
    with pytest.raises(BundleError, match="schema"):
        validate_manifest(bad)
    bad = copy.deepcopy(manifest)
    bad["generators"][0]["tokenizer"] = "nope"
    with pytest.raises(BundleError, match="unknown tokenizer"):
        validate_manifest(bad)
    bad = copy.deepcopy(manifest)
    bad["generators"][0]["special_tokens"]["end"] = 0
    with pytest.raises(BundleError, match="special_tokens"):
        validate_manifest(bad)
    bad = copy.deepcopy(manifest)
    bad["generators"][0]["cache"]["length"] += 1
    with pytest.raises(BundleError, match="cache.length"):
        validate_manifest(bad)
    bad = copy.deepcopy(manifest)
    del bad["generators"][0]["text_onnx"]
    with pytest.raises(BundleError, match="needs text_onnx"):
        validate_manifest(bad)
    bad = copy.deepcopy(manifest)
    masked = next(g for g in bad["generators"] if g["kind"] == "masked")
    masked["text_onnx"] = bad["generators"][0]["text_onnx"]
    with pytest.raises(BundleError, match="only autoregressive generators have text_onnx"):
        validate_manifest(bad)


def test_a_bundle_of_tokenizers_only_is_valid(manifest):
    # no text-to-motion yet, but reconstruction works: generators may be empty, tokenizers may not
    tokenizers_only = copy.deepcopy(manifest)
    tokenizers_only["generators"] = []
    validate_manifest(tokenizers_only)
    tokenizers_only["tokenizers"] = []
    with pytest.raises(BundleError, match="schema"):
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
