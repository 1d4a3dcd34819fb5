"""Each tiny model exported to ONNX agrees with torch (onnx_export checks it and raises otherwise)."""
import numpy as np
import pytest
import torch

from motionscribe import onnx_export
from motionscribe.manifest import CONTRACT_IO
from motionscribe.models import config_path
from motionscribe.models.ar import ARConfig, ARStep, ARTransformer
from motionscribe.models.fixture_text import HashedTextEncoder
from motionscribe.models.length_estimator import LengthConfig, LengthEstimator
from motionscribe.models.mask_transformer import MaskedConfig, MaskedTransformer
from motionscribe.models.vq import VQConfig, build_tokenizer
from motionscribe.step_functions import write_slot


def _names(entry):
    return [t["name"] for t in entry["inputs"]], [t["name"] for t in entry["outputs"]]


@pytest.mark.parametrize("name", ["vq_conv1d_tiny", "vq_conv2d_tiny", "vq_joint2d_c6_tiny"])
def test_tokenizer_export(tmp_path, name):
    torch.manual_seed(0)
    vq = build_tokenizer(VQConfig.load(config_path(name)))
    vq.set_normalisation(torch.randn(18, 2) * 0.1, torch.rand(18, 2) + 0.5)
    enc, dec = onnx_export.export_tokenizer(vq, tmp_path / "enc.onnx", tmp_path / "dec.onnx")
    assert _names(enc) == tuple(CONTRACT_IO["tokenizer_encoder"])
    assert _names(dec) == tuple(CONTRACT_IO["tokenizer_decoder"])
    assert enc["inputs"][0]["shape"] == ["B", "T", 18, 2]
    assert dec["outputs"][0]["shape"] == ["B", "T", 18, 2]
    columns = vq.columns
    assert enc["outputs"][0]["shape"] == (["B", "N"] if columns == 1 else ["B", "N", columns])
    # the graph takes motion units: same tokens as torch on a new length and batch
    motion = np.random.default_rng(1).normal(0, 0.5, (3, 28, 18, 2)).astype(np.float32)
    (tokens,) = onnx_export.session(tmp_path / "enc.onnx").run(None, {"motion": motion})
    assert np.array_equal(tokens, vq.eval().encode(torch.from_numpy(motion)).numpy())


def test_text_encoder_export(tmp_path):
    torch.manual_seed(0)
    entry = onnx_export.export_text_encoder(HashedTextEncoder(), tmp_path / "text.onnx")
    assert _names(entry) == tuple(CONTRACT_IO["text_encoder"])
    ids = np.array([[101, 2023, 2003, 102, 0]], np.int64)
    mask = np.array([[1, 1, 1, 1, 0]], np.int64)
    states, sentence = onnx_export.session(tmp_path / "text.onnx").run(None, {"input_ids": ids, "attention_mask": mask})
    assert states.shape == (1, 5, 384)
    np.testing.assert_allclose(np.linalg.norm(sentence, axis=1), 1.0, atol=1e-5)
    np.testing.assert_allclose(sentence[0], states[0, :4].mean(0) / np.linalg.norm(states[0, :4].mean(0)), atol=1e-5)


def test_ar_step_export_chains_like_the_full_forward(tmp_path):
    torch.manual_seed(0)
    cfg = ARConfig.load(config_path("ar_tiny"))
    cfg.max_tokens = 8
    model = ARTransformer(cfg).eval()
    entry, text_entry = onnx_export.export_ar(model, tmp_path / "ar.onnx", tmp_path / "ar_text.onnx")
    assert _names(entry) == tuple(CONTRACT_IO["autoregressive"])
    assert _names(text_entry) == tuple(CONTRACT_IO["autoregressive_text"])
    assert entry["inputs"][5]["shape"] == [cfg.layers, "B", cfg.heads, cfg.max_tokens + 1, cfg.d_model // cfg.heads]
    assert entry["outputs"][0]["shape"] == ["B", cfg.codebook_size + 3]
    sess = onnx_export.session(tmp_path / "ar.onnx")
    states = np.random.default_rng(0).normal(size=(2, 3, 384)).astype(np.float32)
    mask = np.array([[1, 1, 0], [0, 0, 0]], np.int64)
    cross_k, cross_v, bias = onnx_export.session(tmp_path / "ar_text.onnx").run(
        None, {"text_states": states, "text_mask": mask})
    assert cross_k.shape == (cfg.layers, 2, cfg.heads, 4, cfg.d_model // cfg.heads)
    seq = np.random.default_rng(1).integers(0, cfg.codebook_size, (2, cfg.max_tokens + 1))
    seq[:, 0] = cfg.special_tokens["begin"]
    ck, cv = (np.zeros((cfg.layers, 2) + ARStep(model).cache_shape[1:], np.float32) for _ in range(2))
    steps = []
    for s in range(seq.shape[1]):
        logits, new_k, new_v = sess.run(None, {"token": seq[:, s:s + 1], "step": np.array([s]), "cross_k": cross_k,
                                               "cross_v": cross_v, "memory_bias": bias, "cache_k": ck, "cache_v": cv})
        assert new_k.shape == (cfg.layers, 2, cfg.heads, 1, cfg.d_model // cfg.heads)
        write_slot(ck, new_k, s)
        write_slot(cv, new_v, s)
        steps.append(logits)
    with torch.no_grad():
        full = model(torch.from_numpy(seq), torch.from_numpy(states), torch.from_numpy(mask))["logits"].numpy()
    assert np.abs(np.stack(steps, 1) - full).max() <= 1e-4


def test_torch_and_ort_step_adapters_agree_through_a_guided_generation_start(tmp_path):
    from motionscribe import step_functions
    from motionscribe.models.ar.transformer import ARTextKV

    torch.manual_seed(1)
    model = ARTransformer(ARConfig.load(config_path("ar_tiny"))).eval()
    onnx_export.export_ar(model, tmp_path / "ar.onnx", tmp_path / "ar_text.onnx")
    step = ARStep(model)
    cache = step.cache_info
    states = np.random.default_rng(2).normal(size=(1, 5, 384)).astype(np.float32)
    mask = np.array([[1, 1, 1, 1, 0]], np.int64)
    ort_fn = step_functions.OrtAutoregressiveStep(onnx_export.session(tmp_path / "ar.onnx"),
                                            onnx_export.session(tmp_path / "ar_text.onnx"), states, mask, cache, True)
    torch_fn = step_functions.TorchAutoregressiveStep(step, ARTextKV(model), states, mask, True)
    for s, token in enumerate([model.config.special_tokens["begin"], 3, 7]):
        a, b = ort_fn(token, s), torch_fn(token, s)
        assert a.shape == (2, model.config.vocab_size) and np.abs(a - b).max() <= 1e-4


def test_ar_step_graph_has_no_shape_arithmetic(tmp_path):
    """The step runs 49 times per generation and each WASM node costs a fixed overhead: the step graph must
    not compute reshape targets from runtime shapes (the text graph, run once, may)."""
    import onnx

    model = ARTransformer(ARConfig.load(config_path("ar_tiny"))).eval()
    onnx_export.export_ar(model, tmp_path / "ar.onnx", tmp_path / "ar_text.onnx")
    ops = {n.op_type for n in onnx.load(str(tmp_path / "ar.onnx")).graph.node}
    assert "MatMul" in ops and not ops & {"Shape", "ConstantOfShape"}


def test_masked_and_length_export(tmp_path):
    torch.manual_seed(0)
    masked = MaskedTransformer(MaskedConfig.load(config_path("masked_tiny")))
    entry = onnx_export.export_masked(masked, tmp_path / "m.onnx")
    assert _names(entry) == tuple(CONTRACT_IO["masked"])
    assert entry["outputs"][0]["shape"] == ["B", "N", 6, 32]
    length = LengthEstimator(LengthConfig.load(config_path("length_estimator_tiny")))
    entry = onnx_export.export_length_estimator(length, tmp_path / "len.onnx")
    assert _names(entry) == tuple(CONTRACT_IO["length_estimator"])
    assert entry["outputs"][0]["shape"] == ["B", 49]


def test_parity_check_catches_a_mismatch(tmp_path):
    torch.manual_seed(0)
    model = LengthEstimator(LengthConfig.load(config_path("length_estimator_tiny")))
    onnx_export.export_length_estimator(model, tmp_path / "len.onnx")
    with torch.no_grad():
        model.net[-1].bias.add_(1e-2)   # torch now differs from the exported graph
    feeds = {"sentence_embedding": np.full((1, 384), 384 ** -0.5, np.float32)}
    with pytest.raises(onnx_export.ParityError):
        onnx_export.check_parity(onnx_export.OutputOf(model, "length_logits"), tmp_path / "len.onnx", feeds)
