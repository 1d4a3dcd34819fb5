"""Generator trainings (AR, masked, length estimator) and their caches, on a tiny synthetic dataset with
tiny random tokenizers and a hashed stand-in text cache: the caches hold what they should, every trainer
lowers the loss on a fixed batch, checkpoints resume at the right step, and the trained models still
export to ONNX with ORT parity."""
import json
import math
import random

import numpy as np
import pytest
import torch

from motionscribe import onnx_export
from motionscribe.data.dataset import MotionDataset
from motionscribe.data.store import write_dataset
from motionscribe.models import config_path
from motionscribe.models.ar.transformer import ARConfig, ARTransformer
from motionscribe.models.length_estimator import LengthConfig, LengthEstimator
from motionscribe.models.mask_transformer.transformer import MaskedConfig, MaskedTransformer
from motionscribe.models.vq import VQConfig, build_tokenizer
from motionscribe.train import ar as train_ar
from motionscribe.train import length as train_length
from motionscribe.train import loop, textcache, tokens
from motionscribe.train import masked as train_masked
from motionscribe.train.runtime import Checkpointer, Runtime, seed_everything

from hashed_text import hashed_encoder

torch.set_num_threads(1)

TRAIN_LENGTHS = [40, 57, 81, 120, 160, 250, 430]   # 250 and 430 frames: cut into 2 and 3 pieces
VAL_LENGTHS = [64, 90]
CONTENTS = ["walks forward", "waves the right hand", "bows politely", "kicks", "dances", "runs", "jumps",
            "sits down", "turns left"]


def _dataset(root):
    rng = np.random.default_rng(0)
    base = rng.normal(0, 0.3, (18, 2)).astype(np.float32)
    motions, visibles, entries = {}, {}, []
    for c, (frames, split) in enumerate([(n, "train") for n in TRAIN_LENGTHS] + [(n, "val") for n in VAL_LENGTHS]):
        t = np.arange(frames, dtype=np.float32)[:, None, None] / 20.0
        m = base + 0.1 * np.sin(2 * math.pi * (0.5 + 0.2 * c) * t + rng.normal(0, 1, (1, 18, 2)))
        key = f"clip{c}"
        motions[key], visibles[key] = m.astype(np.float32), np.ones((frames, 18), np.uint8)
        entries.append({"block": key, "id": key, "source_id": key, "mirror": False, "yaw": 0,
                        "content": CONTENTS[c], "style": "normal", "dataset": 0, "split": split,
                        "captions": [f"a person {CONTENTS[c]}", f"someone {CONTENTS[c]} slowly"]})
    write_dataset(root, entries, motions, visibles, {"fps": 20, "joints": 18})


def _save_tokenizer(ckpt_dir, name, seed):
    torch.manual_seed(seed)
    config = json.loads(config_path(name).read_text())
    vq = build_tokenizer(VQConfig.from_dict(config))
    vq.train()
    with torch.no_grad():   # seeds the codebook from encoder outputs, so encoding uses many codes
        vq(torch.randn(4, 64, 18, 2) * 0.3)
    (ckpt_dir / name).mkdir(parents=True, exist_ok=True)
    torch.save({"model": vq.state_dict(), "step": 7, "config": config}, ckpt_dir / name / "final.pt")
    return vq.eval()


@pytest.fixture(scope="module")
def ws(tmp_path_factory):
    root = tmp_path_factory.mktemp("gen")
    data, ckpt = root / "ds", root / "ckpt"
    _dataset(data)
    vqs = {name: _save_tokenizer(ckpt, name, seed) for seed, name in enumerate(["vq_conv2d_tiny", "vq_joint2d_c6_tiny"])}
    for split in ("train", "val"):
        textcache.build(textcache.split_captions(data, split), textcache.cache_dir(data) / split, *hashed_encoder())
    return {"root": root, "data": data, "ckpt": ckpt, "vqs": vqs}


def _inputs(ws, tokenizer):
    meta, sets = tokens.load(ws["data"], tokenizer, ws["ckpt"], ("train", "val"))
    texts = {s: textcache.TextCache(textcache.cache_dir(ws["data"]) / s) for s in ("train", "val")}
    return meta, sets, texts


# --- caches ---

def test_pieces_cover_long_clips_with_full_windows():
    assert tokens.pieces(196) == [(0, 196)]
    assert tokens.pieces(57) == [(0, 57)]
    assert tokens.pieces(250) == [(0, 196), (54, 250)]
    cuts = tokens.pieces(430)
    assert len(cuts) == 3 and cuts[0][0] == 0 and cuts[-1][1] == 430 and all(e - s == 196 for s, e in cuts)


def test_token_cache_holds_each_pieces_codes_and_rebuilds_for_a_new_checkpoint(ws, monkeypatch):
    meta, sets = tokens.load(ws["data"], "vq_joint2d_c6_tiny", ws["ckpt"], ("train", "val"))
    assert meta["columns"] == 6 and meta["codebook_size"] == 32 and meta["step"] == 7
    train = sets["train"]
    assert len(train) == len(TRAIN_LENGTHS) + 1 + 2
    assert sorted(train.lengths().tolist()) == sorted([10, 15, 21, 30, 40] + [49] * 5)
    ds = MotionDataset(ws["data"], "train")
    vq = ws["vqs"]["vq_joint2d_c6_tiny"]
    i = next(p for p in range(len(train)) if len(train.codes[p]) == 15)       # the 57-frame clip, padded to 60
    m = tokens.pad_to_multiple(ds.motion(int(train.item[i])))
    with torch.no_grad():
        want = vq.encode(torch.from_numpy(m[None]))[0].numpy()
    np.testing.assert_array_equal(train.codes[i], want)
    assert train.piece_captions(i) == ds.captions(int(train.item[i]))

    # a second load reads the cache; a changed checkpoint is encoded again
    monkeypatch.setattr(tokens, "encode_split", lambda *a, **k: pytest.fail("cache not reused"))
    tokens.load(ws["data"], "vq_joint2d_c6_tiny", ws["ckpt"], ("train", "val"))
    monkeypatch.undo()
    path = ws["ckpt"] / "vq_conv2d_tiny" / "final.pt"
    tokens.load(ws["data"], "vq_conv2d_tiny", ws["ckpt"], ("train",))
    state = torch.load(path, weights_only=False)
    torch.save({**state, "step": 8}, path)
    meta, sets = tokens.load(ws["data"], str(path), ws["ckpt"], ("train",))
    assert meta["step"] == 8 and sets["train"].codes[0].ndim == 1


def test_text_cache_pads_lookups_and_matches_minilm(tmp_path):
    encode, meta = hashed_encoder()
    captions = ["a person waves", "someone walks forward slowly", "kick"]
    textcache.build(captions, tmp_path / "t", encode, meta)
    cache = textcache.TextCache(tmp_path / "t")
    states, mask = cache.batch(["kick", "a person waves"])
    assert states.shape == (2, 5, 384) and mask.tolist() == [[1, 1, 1, 0, 0], [1, 1, 1, 1, 1]]
    ref_states, _, ref_sentence = encode(["kick"])
    np.testing.assert_allclose(states[0, :3].numpy(), ref_states[0], atol=2e-3)
    assert float(states[0, 3:].abs().max()) == 0.0
    np.testing.assert_allclose(cache.sentence_embedding(["kick"]).numpy(), ref_sentence, atol=1e-3)

    # the real frozen MiniLM, on three captions
    mini, mini_meta = textcache.minilm_encoder()
    textcache.build(captions, tmp_path / "m", mini, mini_meta)
    cache = textcache.TextCache(tmp_path / "m")
    want_states, want_mask, want_sentence = mini(captions)
    states, mask = cache.batch(captions)
    np.testing.assert_array_equal(mask.numpy(), want_mask)
    np.testing.assert_allclose(states.numpy() * want_mask[..., None], want_states * want_mask[..., None], atol=1e-2)
    np.testing.assert_allclose(cache.sentence_embedding(captions).numpy(), want_sentence, atol=1e-3)
    assert cache.meta["encoder"] == "sentence-transformers/all-MiniLM-L6-v2"


# --- training pieces ---

def test_corruption_touches_codes_only():
    cfg = ARConfig.load(config_path("ar_tiny"))
    sp = cfg.special_tokens
    inputs = torch.tensor([[sp["begin"]] + [3] * 30 + [sp["pad"]] * 5] * 20)
    torch.manual_seed(0)
    out = train_ar.corrupt(inputs, cfg, 0.5)
    assert (out[:, 0] == sp["begin"]).all() and (out[:, -5:] == sp["pad"]).all()
    share = (out[:, 1:31] != 3).float().mean().item()
    assert 0.4 < share < 0.55          # 0.5 replaced, 1/32 of those by the same code
    assert (out[:, 1:31] < cfg.codebook_size).all()


def test_masking_is_temporal_or_spatial_and_never_past_the_length():
    cfg = MaskedConfig.load(config_path("masked_tiny"))
    sp = cfg.special_tokens
    codes = torch.randint(0, cfg.codebook_size, (200, 12, cfg.columns))
    lengths = torch.randint(1, 13, (200,))
    g = torch.Generator().manual_seed(0)
    inputs, chosen = train_masked.mask_tokens(codes, lengths, cfg, 1.0, 0.0, 0.0, g)
    real = (torch.arange(12)[None, :, None] < lengths[:, None, None]).expand_as(codes)
    assert (inputs[~real] == sp["pad"]).all() and not chosen[~real].any()
    assert (chosen.all(2) | ~chosen.any(2)).all(), "temporal masking takes whole time steps"
    assert (inputs[chosen] == sp["mask"]).all() and (inputs[real & ~chosen] == codes[real & ~chosen]).all()
    assert (chosen.flatten(1).sum(1) >= 1).all()

    inputs, chosen = train_masked.mask_tokens(codes, lengths, cfg, 0.0, 0.1, 0.1, g)
    partial = chosen.any(2) & ~chosen.all(2)
    assert partial.any(), "spatial masking takes single tokens"
    masked_share = (inputs[chosen] == sp["mask"]).float().mean().item()
    assert 0.7 < masked_share < 0.9    # 80% mask id, 10% random, 10% kept


def _overfit(model, loss_fn, steps=40, lr=3e-3):
    optimizer = torch.optim.AdamW(model.parameters(), lr=lr)
    model.train()
    losses = []
    for _ in range(steps):
        optimizer.zero_grad()
        loss = loss_fn(model)
        loss.backward()
        optimizer.step()
        losses.append(loss.item())
    return losses


def _task_train(defaults):
    return {**defaults, "batch": 8, "length_buckets": 2, "corruption": 0.0, "cond_drop": 0.0}


def test_each_task_overfits_a_fixed_batch(ws):
    seed_everything(0)
    _, sets, texts = _inputs(ws, "vq_conv2d_tiny")
    model = ARTransformer(ARConfig.load(config_path("ar_tiny")))
    task = train_ar.ARTask(model, _task_train(train_ar.TRAIN_DEFAULTS), sets, texts, "cpu")
    micro = task.sample(random.Random(0))
    assert len(micro) == 2 and micro[0]["inputs"].shape[1] <= micro[1]["inputs"].shape[1]   # short ones together
    assert sum(b["inputs"].shape[0] for b in micro) == 8
    losses = _overfit(model, lambda m: sum(task.loss(m, b)["loss"] for b in micro) / sum(b["count"] for b in micro))
    assert losses[-1] < 0.3 * losses[0]

    _, sets, texts = _inputs(ws, "vq_joint2d_c6_tiny")
    model = MaskedTransformer(MaskedConfig.load(config_path("masked_tiny")))
    task = train_masked.MaskedTask(model, _task_train(train_masked.TRAIN_DEFAULTS), sets, texts, "cpu")
    micro = task.sample(random.Random(0))
    losses = _overfit(model, lambda m: sum(task.loss(m, b)["loss"] for b in micro) / sum(b["count"] for b in micro))
    assert losses[-1] < 0.3 * losses[0]

    model = LengthEstimator(LengthConfig.load(config_path("length_estimator_tiny")))
    task = train_length.LengthTask(model, _task_train(train_length.TRAIN_DEFAULTS),
                                   sets, texts, "cpu")
    (batch,) = task.sample(random.Random(0))
    losses = _overfit(model, lambda m: task.loss(m, batch)["loss"] / batch["count"], steps=60)
    assert losses[-1] < 0.3 * losses[0]


def test_content_weights_span_uniform_to_one_share_per_content():
    contents = ["walk"] * 8 + ["kick"] * 2     # one label per piece
    assert loop.content_weights(contents, 0.0) == [1.0] * 10
    whole = loop.content_weights(contents, 1.0)
    assert sum(whole[:8]) == pytest.approx(sum(whole[8:]))          # each content drawn equally often
    half = loop.content_weights(contents, 0.5)
    kick_share = sum(half[8:]) / sum(half)
    assert 2 / 10 < kick_share < 1 / 2


def test_balanced_draws_follow_the_items_content(ws):
    _, sets, texts = _inputs(ws, "vq_conv2d_tiny")
    model = ARTransformer(ARConfig.load(config_path("ar_tiny")))
    train = {**_task_train(train_ar.TRAIN_DEFAULTS), "batch": 4000, "balance": 1.0}
    task = train_ar.ARTask(model, train, sets, texts, "cpu")
    uniform = np.bincount(sets["train"].item[task.draw(random.Random(0))], minlength=len(TRAIN_LENGTHS))
    # a long clip is cut into several pieces, so uniform draws favour its item; each item is its own content
    assert uniform[-1] > 2 * uniform[0]
    task.balance_contents(CONTENTS[:len(TRAIN_LENGTHS)])
    balanced = np.bincount(sets["train"].item[task.draw(random.Random(0))], minlength=len(TRAIN_LENGTHS))
    assert balanced.min() > 0.8 * balanced.max()
    task.balance_contents(["walk"] * (len(TRAIN_LENGTHS) - 1) + ["kick"])   # one item holds "kick"
    kick = (sets["train"].item[task.draw(random.Random(1))] == len(TRAIN_LENGTHS) - 1).mean()
    assert 0.45 < kick < 0.55


def test_bf16_step_follows_the_fp32_step_and_keeps_fp32_weights(ws):
    seed_everything(0)
    _, sets, texts = _inputs(ws, "vq_joint2d_c6_tiny")
    model = MaskedTransformer(MaskedConfig.load(config_path("masked_tiny"))).eval()   # eval: no dropout
    task = train_masked.MaskedTask(model, _task_train(train_masked.TRAIN_DEFAULTS), sets, texts, "cpu")
    micro = task.sample(random.Random(0))
    rt = Runtime(torch.device("cpu"))
    losses, grads = {}, {}
    for precision in ("fp32", "bf16"):
        model.zero_grad()
        losses[precision] = loop._step(model, task, micro, rt, precision)["loss"]
        grads[precision] = torch.cat([p.grad.flatten() for p in model.parameters() if p.grad is not None])
    assert all(p.dtype == torch.float32 and p.grad.dtype == torch.float32 for p in model.parameters()
               if p.grad is not None)
    assert losses["bf16"] != losses["fp32"]                     # autocast did run the matmuls in bf16
    assert abs(losses["bf16"] - losses["fp32"]) < 0.02 * losses["fp32"]
    assert torch.nn.functional.cosine_similarity(grads["fp32"], grads["bf16"], dim=0) > 0.99
    with pytest.raises(SystemExit, match="precision"):
        loop.autocast("fp16", "cpu")


# --- the command-line trainings ---

def _main(module, ws, config, tokenizer, steps, extra=()):
    module.main(["--config", str(config_path(config)), "--data", str(ws["data"]), "--tokenizer", tokenizer,
                 "--runs", str(ws["root"] / "runs"), "--checkpoints", str(ws["ckpt"]), "--threads", "1",
                 "--device", "cpu", "--set", f"train.steps={steps}", "train.batch=6", "train.warmup=2",
                 "train.val_every=2", *extra])


def _log_steps(ws, name):
    return [json.loads(l)["step"] for l in (ws["root"] / "runs" / name / "log.jsonl").read_text().splitlines()]


def _final(ws, name, step):
    final = torch.load(ws["ckpt"] / name / "final.pt", weights_only=False)
    assert final["step"] == step and "optimizer" not in final
    return final


def test_ar_trains_resumes_and_exports(ws, tmp_path):
    _main(train_ar, ws, "ar_tiny", "vq_conv2d_tiny", 4)
    _final(ws, "ar_tiny", 4)
    _main(train_ar, ws, "ar_tiny", "vq_conv2d_tiny", 6)                      # resumes from full.pt
    (ws["root"] / "runs" / "ar_tiny" / "full.pt").unlink()
    _main(train_ar, ws, "ar_tiny", "vq_conv2d_tiny", 8)                      # from the small latest.pt
    assert _log_steps(ws, "ar_tiny") == [2, 4, 6, 8]
    log = [json.loads(l) for l in (ws["root"] / "runs" / "ar_tiny" / "log.jsonl").read_text().splitlines()]
    assert all(np.isfinite(r["val_loss"]) and 0 <= r["val_end_accuracy"] <= 1 for r in log)
    final = _final(ws, "ar_tiny", 8)
    assert final["special_tokens"] == {"end": 32, "begin": 33, "pad": 34} and final["tokenizer"] == "vq_conv2d_tiny"
    model = ARTransformer(ARConfig.from_dict(final["config"]))
    model.load_state_dict(final["model"])
    onnx_export.export_ar(model, tmp_path / "ar.onnx", tmp_path / "ar_text.onnx")


def test_masked_trains_resumes_and_exports(ws, tmp_path):
    _main(train_masked, ws, "masked_tiny", "vq_joint2d_c6_tiny", 4)
    (ws["root"] / "runs" / "masked_tiny" / "full.pt").unlink()
    _main(train_masked, ws, "masked_tiny", "vq_joint2d_c6_tiny", 6)
    assert _log_steps(ws, "masked_tiny") == [2, 4, 6]
    final = _final(ws, "masked_tiny", 6)
    assert final["special_tokens"] == {"mask": 32, "pad": 33}
    model = MaskedTransformer(MaskedConfig.from_dict(final["config"]))
    model.load_state_dict(final["model"])
    onnx_export.export_masked(model, tmp_path / "masked.onnx")


def test_length_estimator_trains_resumes_and_exports(ws, tmp_path):
    _main(train_length, ws, "length_estimator_tiny", "vq_joint2d_c6_tiny", 4, ["--max-minutes", "1e-9"])
    small = ws["ckpt"] / "length_estimator_tiny"
    assert torch.load(small / "latest.pt", weights_only=False)["step"] == 1 and not (small / "final.pt").exists()
    _main(train_length, ws, "length_estimator_tiny", "vq_joint2d_c6_tiny", 4)
    _main(train_length, ws, "length_estimator_tiny", "vq_joint2d_c6_tiny", 6)
    assert _log_steps(ws, "length_estimator_tiny") == [2, 4, 6]
    final = _final(ws, "length_estimator_tiny", 6)
    model = LengthEstimator(LengthConfig.from_dict(final["config"]))
    model.load_state_dict(final["model"])
    onnx_export.export_length_estimator(model, tmp_path / "length.onnx")


def test_a_mismatched_tokenizer_is_refused(ws):
    with pytest.raises(SystemExit, match="column"):
        _main(train_ar, ws, "ar_tiny", "vq_joint2d_c6_tiny", 2, ["--name", "ar_wrong"])


def test_unknown_config_keys_are_refused_with_the_known_ones(ws, tmp_path):
    raw = json.loads(config_path("masked_tiny").read_text())
    bad = tmp_path / "masked_bad.json"
    bad.write_text(json.dumps({**raw, "d_modle": 64, "train": {"temporal_shar": 0.5}}))
    with pytest.raises(SystemExit, match=r"masked_bad.json: unknown key d_modle \(known: codebook_size, columns, "
                                         r"d_model, .*train\)"):
        train_masked.main(["--config", str(bad), "--data", str(ws["data"])])
    bad.write_text(json.dumps({**raw, "train": {"temporal_shar": 0.5}}))
    with pytest.raises(SystemExit, match=r"unknown key train.temporal_shar \(known: .*temporal_share, tokenizer, "):
        train_masked.main(["--config", str(bad), "--data", str(ws["data"])])
    with pytest.raises(SystemExit, match=r"--set train.corruptoin=0.2: unknown key train.corruptoin \(known: .*corruption"):
        _main(train_ar, ws, "ar_tiny", "vq_conv2d_tiny", 2, ["train.corruptoin=0.2"])
    with pytest.raises(SystemExit, match=r"--set hiden=8: unknown key hiden \(known: dropout, hidden, "):
        _main(train_length, ws, "length_estimator_tiny", "vq_joint2d_c6_tiny", 2, ["hiden=8"])
    for cls in (ARConfig, MaskedConfig, LengthConfig):
        with pytest.raises(ValueError, match=f"{cls.__name__}: unknown key d_modle"):
            cls.from_dict({"d_modle": 64})


def test_every_committed_training_config_loads_strictly():
    from motionscribe.models.vq import VQConfig
    from motionscribe.train import vq as train_vq
    from motionscribe.train.runtime import load_config

    trainers = {"vq_": (VQConfig, train_vq), "ar_": (ARConfig, train_ar), "masked_joint2d": (MaskedConfig, train_masked),
                "masked_tiny": (MaskedConfig, train_masked), "length_": (LengthConfig, train_length)}
    seen = 0
    for path in sorted(config_path("x").parent.glob("*.json")):
        for prefix, (cls, module) in trainers.items():
            if path.name.startswith(prefix):
                cls.from_dict(load_config(path, [], loop.known_keys(cls, module.TRAIN_DEFAULTS)))
                seen += 1
    assert seen >= 15


def test_resume_refuses_tokens_of_another_tokenizer_checkpoint(ws, tmp_path):
    small, runs = tmp_path / "small", tmp_path / "runs"
    small.mkdir()
    ckpt = Checkpointer(runs, small)
    torch.save({"model": {}, "step": 3, "config": {"train": {"inputs": {"tokenizer_sha256": "a" * 64}}}},
               small / "final.pt")
    loop.check_same_data(ckpt, {"train": {"inputs": {"tokenizer_sha256": "a" * 64}}})
    with pytest.raises(SystemExit, match="final.pt was trained on tokens of another tokenizer"):
        loop.check_same_data(ckpt, {"train": {"inputs": {"tokenizer_sha256": "b" * 64}}})
    # the checkpoint resume() prefers is the one checked: a full.pt from the old tokens on this machine
    runs.mkdir()
    torch.save({"model": {}, "step": 5, "config": {"train": {"inputs": {"tokenizer_sha256": "b" * 64}}}},
               runs / "full.pt")
    assert ckpt.resume_source() == runs / "full.pt"
    with pytest.raises(SystemExit, match="full.pt was trained on tokens of another tokenizer"):
        loop.check_same_data(ckpt, {"train": {"inputs": {"tokenizer_sha256": "a" * 64}}})


def test_resume_names_a_checkpoint_of_another_architecture(tmp_path):
    small = tmp_path / "small"
    small.mkdir()
    old = MaskedTransformer(MaskedConfig.load(config_path("masked_tiny")))
    torch.save({"model": old.state_dict(), "step": 4, "config": {}}, small / "final.pt")
    new = MaskedTransformer(MaskedConfig.from_dict({**json.loads(config_path("masked_tiny").read_text()),
                                                    "sentence_condition": True}))
    with pytest.raises(SystemExit, match=r"final.pt holds a model of another shape.*sentence.weight.*--name"):
        Checkpointer(tmp_path / "runs", small).resume(new, torch.optim.AdamW(new.parameters()))


def test_real_configs_ignore_their_train_block_and_match_the_tokenizers():
    for gen, vq in (("ar_conv2d", "vq_conv2d"), ("ar_conv1d", "vq_conv1d"), ("masked_joint2d_c6", "vq_joint2d_c6")):
        raw = json.loads(config_path(gen).read_text())
        tok = json.loads(config_path(vq).read_text())
        assert raw["train"]["tokenizer"] == vq and raw["codebook_size"] == tok["codebook_size"]
        cfg = (MaskedConfig if gen.startswith("masked") else ARConfig).from_dict(raw)
        if gen.startswith("masked"):
            assert cfg.columns == len(tok["joint_groups"])
    raw = json.loads(config_path("length_estimator").read_text())
    assert LengthConfig.from_dict(raw).max_tokens == 49


def test_fit_report_scores_training_pieces_against_val(ws):
    from motionscribe.eval import fit

    _, sets, _ = _inputs(ws, "vq_joint2d_c6_tiny")
    subset = fit.evenly_spaced(sets["train"], 3)
    assert len(subset) == 3 and subset.codes[0] is sets["train"].codes[0]
    assert [subset.piece_captions(i) for i in range(3)] == \
        [sets["train"].piece_captions(i * len(sets["train"]) // 3) for i in range(3)]

    _main(train_masked, ws, "masked_tiny", "vq_joint2d_c6_tiny", 2, ["--name", "masked_fit_tiny"])
    key, entry = fit.fit_report(ws["ckpt"] / "masked_fit_tiny" / "final.pt", ws["data"], ws["ckpt"])
    assert key == "masked_tiny@2" and entry["pieces"] == len(sets["val"]) and entry["kind"] == "masked"
    assert entry["train"]["val_loss"] != entry["val"]["val_loss"]      # different pieces, different loss
    assert all(math.isfinite(entry[s]["val_loss"]) for s in ("train", "val"))

    vq_path = ws["ckpt"] / "vq_joint2d_c6_tiny" / "final.pt"
    saved = vq_path.read_bytes()
    try:
        _save_tokenizer(ws["ckpt"], "vq_joint2d_c6_tiny", 99)            # other weights under the same name
        with pytest.raises(SystemExit, match="trained on the tokens of another tokenizer checkpoint"):
            fit.fit_report(ws["ckpt"] / "masked_fit_tiny" / "final.pt", ws["data"], ws["ckpt"])
    finally:
        vq_path.write_bytes(saved)
