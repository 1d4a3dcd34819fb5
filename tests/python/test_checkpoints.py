"""motionscribe.checkpoints: the one reader, finder, builder and tokenizer/generator pair check."""
import json
import re
from fractions import Fraction

import pytest
import torch

from motionscribe import checkpoints
from motionscribe.checkpoints import CheckpointError
from motionscribe.checksum import sha256_file
from motionscribe.models import config_path
from motionscribe.models.ar.transformer import ARConfig, ARTransformer
from motionscribe.models.length_estimator import LengthConfig, LengthEstimator
from motionscribe.models.mask_transformer.transformer import MaskedConfig, MaskedTransformer
from motionscribe.models.vq import Conv1dVQ, Conv2dVQ, Joint2dVQ, build_tokenizer
from motionscribe.paths import CHECKPOINTS_DIR
from motionscribe.train.runtime import Checkpointer

torch.set_num_threads(1)
TINY = {  # config -> (model builder, class, the "kind" a finished run's final.pt records)
    "vq_conv1d_tiny": (build_tokenizer, Conv1dVQ, None),
    "vq_conv2d_tiny": (build_tokenizer, Conv2dVQ, None),
    "vq_joint2d_c6_tiny": (build_tokenizer, Joint2dVQ, None),
    "ar_tiny": (lambda c: ARTransformer(ARConfig.from_dict(c)), ARTransformer, "autoregressive"),
    "masked_tiny": (lambda c: MaskedTransformer(MaskedConfig.from_dict(c)), MaskedTransformer, "masked"),
    "length_estimator_tiny": (lambda c: LengthEstimator(LengthConfig.from_dict(c)), LengthEstimator,
                              "length_estimator"),
}


def _config(name, **train):
    return {**json.loads(config_path(name).read_text()), "train": {"steps": 3, **train}}


def _save(path, name, seed=0, kind="recorded", **train):
    """A checkpoint as the training loop saves it; kind="recorded" adds the final.pt "kind" where there is one."""
    torch.manual_seed(seed)
    build, _, recorded = TINY[name]
    config = _config(name, **train)
    model = build(config)
    extra = {"kind": recorded} if kind == "recorded" and recorded else ({"kind": kind} if kind != "recorded" else {})
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"model": model.state_dict(), "step": 3, "config": config, **extra}, path)
    return path, model


@pytest.mark.parametrize("name", list(TINY))
def test_every_kind_round_trips(tmp_path, name):
    path, saved = _save(tmp_path / name / "final.pt", name)
    model, state = checkpoints.load_model(path)
    assert type(model) is TINY[name][1] and not model.training and state["step"] == 3
    for key, value in saved.state_dict().items():
        torch.testing.assert_close(model.state_dict()[key], value, rtol=0, atol=0)


def test_typed_loaders_check_the_kind_they_expect(tmp_path):
    ar, _ = _save(tmp_path / "ar.pt", "ar_tiny")
    masked, _ = _save(tmp_path / "masked.pt", "masked_tiny")
    vq, _ = _save(tmp_path / "vq.pt", "vq_joint2d_c6_tiny")
    length, _ = _save(tmp_path / "length.pt", "length_estimator_tiny")
    assert isinstance(checkpoints.load_ar(ar)[0], ARTransformer)
    assert isinstance(checkpoints.load_masked(masked)[0], MaskedTransformer)
    assert isinstance(checkpoints.load_generator(masked)[0], MaskedTransformer)
    assert isinstance(checkpoints.load_tokenizer(vq)[0], Joint2dVQ)
    assert isinstance(checkpoints.load_length_estimator(length)[0], LengthEstimator)
    with pytest.raises(CheckpointError, match=re.escape(f"{ar}: kind 'autoregressive' is not the one expected (masked)")):
        checkpoints.load_masked(ar)
    with pytest.raises(CheckpointError, match="kind 'length_estimator' is not a generator \\(masked, autoregressive\\)"):
        checkpoints.load_generator(length)
    with pytest.raises(CheckpointError, match="kind 'joint2d' is not a generator"):
        checkpoints.load_generator(vq)
    with pytest.raises(CheckpointError, match="kind 'masked' is not a tokenizer \\(conv1d, conv2d, joint2d\\)"):
        checkpoints.load_tokenizer(masked)


def test_a_generator_checkpoint_that_records_no_kind_takes_the_expected_one(tmp_path):
    """latest.pt (written while the run trains) has no "kind"; its reader names the kind."""
    path, _ = _save(tmp_path / "run" / "latest.pt", "masked_tiny", kind=None)
    assert isinstance(checkpoints.load_masked(path)[0], MaskedTransformer)
    with pytest.raises(CheckpointError, match="unknown checkpoint kind None"):
        checkpoints.load_model(path)


def test_unknown_kind_is_named(tmp_path):
    path, _ = _save(tmp_path / "odd.pt", "ar_tiny", kind="diffusion")
    with pytest.raises(CheckpointError, match=re.escape(f"{path}: unknown checkpoint kind 'diffusion' (this code "
                                                        "builds conv1d, conv2d, joint2d, autoregressive")):
        checkpoints.load_model(path)


def test_missing_and_foreign_files_are_named(tmp_path):
    with pytest.raises(CheckpointError, match=re.escape(f"{tmp_path / 'none.pt'}: no such checkpoint file")):
        checkpoints.read(tmp_path / "none.pt")
    (tmp_path / "notes.pt").write_text("not a checkpoint\n")
    with pytest.raises(CheckpointError, match=re.escape(f"{tmp_path / 'notes.pt'}: not a torch checkpoint")):
        checkpoints.read(tmp_path / "notes.pt")
    torch.save([torch.zeros(2)], tmp_path / "list.pt")
    with pytest.raises(CheckpointError, match=re.escape(f"{tmp_path / 'list.pt'}: not a training checkpoint")):
        checkpoints.read(tmp_path / "list.pt")
    # a pickle of arbitrary objects is refused (weights_only), not run
    torch.save({"model": {}, "config": {}, "note": Fraction(1, 3)}, tmp_path / "code.pt")
    with pytest.raises(CheckpointError, match="not a torch checkpoint"):
        checkpoints.read(tmp_path / "code.pt")


def test_a_full_checkpoint_with_numpy_rng_state_reads(tmp_path):
    model = LengthEstimator(LengthConfig.from_dict(_config("length_estimator_tiny")))
    ckpt = Checkpointer(tmp_path / "runs", tmp_path / "small")
    ckpt.save(model, torch.optim.AdamW(model.parameters()), 2, _config("length_estimator_tiny"))
    state = checkpoints.read(tmp_path / "runs" / "full.pt")
    assert state["step"] == 2 and state["rng"]["numpy"][0] == "MT19937" and "optimizer" in state


def test_resolve_a_run_name_or_a_path(tmp_path):
    run = tmp_path / "vq_run"
    latest, _ = _save(run / "latest.pt", "vq_conv2d_tiny")
    assert checkpoints.resolve("vq_run", tmp_path) == latest                   # a run: latest.pt while it trains
    with pytest.raises(CheckpointError, match=re.escape(f"no checkpoint 'vq_run': looked for {run / 'final.pt'}")):
        checkpoints.resolve("vq_run", tmp_path, allow_latest=False)
    with pytest.raises(CheckpointError, match="no checkpoint"):                # a file named outright is that file
        checkpoints.resolve(run / "final.pt", tmp_path)
    assert checkpoints.resolve(run / "final.pt", allow_latest=True) == latest  # the bundle's --allow-latest
    assert checkpoints.find(run / "final.pt") is None
    final, _ = _save(run / "final.pt", "vq_conv2d_tiny")
    assert checkpoints.resolve("vq_run", tmp_path) == final == checkpoints.resolve(run, tmp_path)
    assert checkpoints.candidates(run) == [final, latest]


def test_check_pair_accepts_the_tokenizer_the_generator_was_trained_on(tmp_path):
    vq, _ = _save(tmp_path / "vq" / "final.pt", "vq_conv2d_tiny", seed=1)
    other, _ = _save(tmp_path / "vq_retrained" / "final.pt", "vq_conv2d_tiny", seed=2)   # same shapes, other codes
    _, gen = _save(tmp_path / "ar.pt", "ar_tiny", inputs={"tokenizer_sha256": sha256_file(vq)})
    state = checkpoints.read(tmp_path / "ar.pt")
    checkpoints.check_pair(vq, state)
    tokenizer, tok_state = checkpoints.load_tokenizer(vq)
    checkpoints.check_pair(tokenizer, state, tokenizer_sha256=sha256_file(vq))
    checkpoints.check_pair(tok_state, state)                 # no sha256 given: the shapes only
    checkpoints.check_pair(checkpoints.load_tokenizer(other)[0], gen)   # a built generator records no sha256
    with pytest.raises(CheckpointError, match=r"ar: trained on the tokens of another tokenizer checkpoint \(sha256 "
                                              + sha256_file(vq)[:12] + r"\.\.\.\) than tokenizer b's \("
                                              + sha256_file(other)[:12] + r"\.\.\.\); retrain"):
        checkpoints.check_pair(other, state, generator_name="ar", tokenizer_name="tokenizer b", sha_hint="; retrain")


def test_check_pair_refuses_other_shapes(tmp_path):
    ar, _ = _save(tmp_path / "ar.pt", "ar_tiny")                             # K 32, one column, records no sha256
    masked, _ = _save(tmp_path / "masked.pt", "masked_tiny")                 # K 32, 6 columns
    joint, _ = _save(tmp_path / "joint.pt", "vq_joint2d_c6_tiny")            # 6 columns
    big = {**_config("vq_conv2d_tiny"), "codebook_size": 64}
    torch.save({"model": build_tokenizer(big).state_dict(), "step": 1, "config": big}, tmp_path / "big.pt")
    with pytest.raises(CheckpointError, match="the generator: codebook 32 != the tokenizer's 64"):
        checkpoints.check_pair(tmp_path / "big.pt", checkpoints.read(ar))
    with pytest.raises(ValueError, match="g: 1 columns != t's 6"):
        checkpoints.check_pair(joint, checkpoints.read(ar), generator_name="g", tokenizer_name="t", error=ValueError)
    checkpoints.check_pair(joint, checkpoints.read(masked))
    # a token cache's meta knows max_tokens too (train/tokens.py: max_frames // 4)
    meta = {"sha256": "f" * 64, "codebook_size": 32, "columns": 6, "max_tokens": 49}
    checkpoints.check_pair(meta, checkpoints.read(masked))
    with pytest.raises(CheckpointError, match="max_tokens 49 != the tokenizer's 25"):
        checkpoints.check_pair({**meta, "max_tokens": 25}, checkpoints.read(masked))
    with pytest.raises(CheckpointError, match="kind 'joint2d' is not a generator"):
        checkpoints.check_pair(joint, checkpoints.read(joint))


def test_the_committed_checkpoints_load_and_pair():
    paths = sorted(CHECKPOINTS_DIR.rglob("*.pt"))
    assert len(paths) >= 7
    for path in paths:
        model, state = checkpoints.load_model(path)
        assert not model.training, path
    for generator, tokenizer in (("ar_conv1d", "vq_conv1d"), ("ar_conv2d", "vq_conv2d"),
                                 ("masked_joint2d_c6", "vq_joint2d_c6")):
        state = checkpoints.read(CHECKPOINTS_DIR / generator / "final.pt")
        checkpoints.check_pair(checkpoints.resolve(tokenizer), state)
        assert checkpoints.trained_on(state) == sha256_file(checkpoints.resolve(tokenizer))
