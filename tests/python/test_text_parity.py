"""The committed goldens and browser files agree with the Python encoder (the web side: text-parity.test.ts)."""

import json

import jsonschema

import numpy as np
import onnxruntime as ort
import pytest
import torch

from motionscribe.checksum import sha256_file
from motionscribe.paths import CONTRACTS_DIR
from motionscribe.int8_weights import symmetric_int8
from motionscribe.text.export import DEFAULT_BUNDLE, INT8_FILE
from motionscribe.text.goldens import load_goldens
from motionscribe.text.minilm import SentenceEncoder

torch.set_num_threads(1)
MIN_COSINE = 0.995


@pytest.fixture(scope="module")
def goldens():
    return load_goldens()


@pytest.fixture(scope="module")
def encoder():
    return SentenceEncoder()


def test_golden_ids_are_the_python_tokenizer(goldens, encoder):
    meta, _ = goldens
    for caption in meta["captions"]:
        assert encoder.tokenizer.encode(caption["text"]).ids == caption["ids"], caption["text"]


def test_golden_embeddings_are_the_python_encoder(goldens, encoder):
    meta, embeddings = goldens
    sample = list(range(0, meta["count"], max(1, meta["count"] // 50)))
    fresh = encoder.encode([meta["captions"][i]["text"] for i in sample])
    np.testing.assert_allclose(fresh, embeddings[sample], atol=2e-3 if meta["embeddings_dtype"] == "float16" else 1e-5)


def test_int8_bundle_holds_cosine_on_every_golden(goldens, encoder):
    meta, embeddings = goldens
    path = DEFAULT_BUNDLE / INT8_FILE
    entry = json.loads((DEFAULT_BUNDLE / "text_encoder.json").read_text())["manifest_entry"]
    assert entry["onnx"]["sha256"] == sha256_file(path) and entry["onnx"]["bytes"] == path.stat().st_size < 30e6
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
    cosines = []
    for start in range(0, meta["count"], 32):
        texts = [c["text"] for c in meta["captions"][start:start + 32]]
        encodings = encoder.tokenizer.encode_batch(texts)
        ids = np.array([e.ids for e in encodings], np.int64)
        mask = np.array([e.attention_mask for e in encodings], np.int64)
        (sentence,) = session.run(["sentence_embedding"], {"input_ids": ids, "attention_mask": mask})
        cosines.extend((sentence * embeddings[start:start + 32]).sum(1) / np.linalg.norm(sentence, axis=1))
    assert len(cosines) == meta["count"] and min(cosines) >= MIN_COSINE


def test_bundle_entry_is_a_valid_manifest_text_encoder():
    schema = json.loads((CONTRACTS_DIR / "manifest.schema.json").read_text())
    entry = json.loads((DEFAULT_BUNDLE / "text_encoder.json").read_text())["manifest_entry"]
    subschema = {**schema["properties"]["text_encoder"], "definitions": schema["definitions"]}
    jsonschema.validate(entry, subschema)
    for name in ("tokenizer.json", "tokenizer_config.json", "special_tokens_map.json", "NOTICE", "LICENSE"):
        assert (DEFAULT_BUNDLE / name).is_file(), name


def test_symmetric_int8_per_channel():
    weight = np.array([[1.0, -0.01], [-2.0, 0.02], [0.5, 0.0]], np.float32)
    codes, scale = symmetric_int8(weight, axis=1)
    assert codes.dtype == np.int8 and scale.shape == (1, 2)
    assert codes[1, 0] == -127 and codes[1, 1] == 127  # each column uses its full range
    np.testing.assert_allclose(codes * scale, weight, atol=scale.max() / 2 + 1e-9)
