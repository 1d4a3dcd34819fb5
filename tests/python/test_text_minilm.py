"""The Python MiniLM encoder against sentence-transformers, and its fp32 ONNX export against torch."""

import numpy as np
import onnxruntime as ort
import pytest
import torch

from motionscribe.text.export import export_fp32
from motionscribe.requests import RequestError
from motionscribe.text.minilm import MAX_TOKENS, SentenceEncoder, model_dir, tokenize

torch.set_num_threads(1)

CAPTIONS = [
    "a person walks forward happily",
    "A man jumps up and down, waving both arms!",
    "kick",
    "the dancer spins around twice, then bows slowly to the audience in a tired, old way",
]


@pytest.fixture(scope="module")
def encoder():
    return SentenceEncoder()


def test_matches_sentence_transformers(encoder):
    st = pytest.importorskip("sentence_transformers")
    reference = st.SentenceTransformer(str(model_dir()), device="cpu").encode(CAPTIONS, convert_to_numpy=True)
    ours = encoder.encode(CAPTIONS)
    np.testing.assert_allclose(ours, reference, atol=1e-5)


def test_sentence_embedding_is_normalised_mask_mean(encoder):
    states, mask, sentence = encoder.encode_tokens(CAPTIONS)
    assert mask.sum(1).min() < mask.shape[1]  # the batch really is padded
    pooled = (states * mask[..., None]).sum(1) / mask.sum(1, keepdims=True)
    np.testing.assert_allclose(sentence, pooled / np.linalg.norm(pooled, axis=1, keepdims=True), atol=1e-6)
    # Padding must not change a caption's embedding.
    alone = encoder.encode([CAPTIONS[2]])
    np.testing.assert_allclose(sentence[2], alone[0], atol=1e-6)


def test_refuses_text_over_max_tokens_and_blank_text(encoder):
    """As the app does (web/engine/text.ts): a text over MAX_TOKENS is refused, naming the limit, not cut."""
    at_limit = "walk " * (MAX_TOKENS - 2)                # + [CLS] and [SEP]
    ids, _ = tokenize(encoder.tokenizer, [at_limit, "a person walks"])
    assert ids.shape[1] == MAX_TOKENS and ids[0, 0] == 101 and ids[0, -1] == 102
    with pytest.raises(RequestError, match=f"202 tokens long; this model reads at most {MAX_TOKENS} "):
        tokenize(encoder.tokenizer, ["a person walks", "walk " * 200])
    with pytest.raises(RequestError, match=f"at most {MAX_TOKENS}"):
        encoder.encode(["walk " * 200])
    ids, _ = tokenize(encoder.tokenizer, [at_limit])       # the refusal left truncation as it was
    assert encoder.tokenizer.truncation["max_length"] == MAX_TOKENS
    with pytest.raises(RequestError, match="Type a description"):
        encoder.encode_tokens(["a person walks", "  "])


def test_fp32_onnx_matches_torch(encoder, tmp_path):
    path = export_fp32(tmp_path / "minilm.onnx")
    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    assert [i.name for i in session.get_inputs()] == ["input_ids", "attention_mask"]
    assert [o.name for o in session.get_outputs()] == ["token_states", "sentence_embedding"]
    ids, mask = tokenize(encoder.tokenizer, CAPTIONS)
    states, sentence = session.run(None, {"input_ids": ids, "attention_mask": mask})
    with torch.no_grad():
        ref_states, ref_sentence = encoder.model(torch.from_numpy(ids), torch.from_numpy(mask))
    np.testing.assert_allclose(sentence, ref_sentence.numpy(), atol=1e-5)
    np.testing.assert_allclose(states, ref_states.numpy(), atol=1e-4)
