"""Generation evaluation on a tiny synthetic dataset with tiny random generators, tokenizers and evaluator,
and a hashed stand-in for MiniLM: batched samplers against unbatched references (full-prefix AR forward,
the contract's masked decoder), seeding, guidance, the retrieval baseline, the results file and its tables,
and the held-out paraphrases."""
import itertools
import json
import math

import numpy as np
import pytest
import torch

from motionscribe import batched_sampling, checkpoints, sampling
from motionscribe.data.captions import article, load_bank
from motionscribe.data.dataset import MotionDataset
from motionscribe.data.store import write_dataset
from motionscribe.eval import generation, generation_rows, generation_tables, generators, paraphrase, retrieval, text_features
from motionscribe.eval.evaluator import Evaluator, EvaluatorConfig, EvaluatorModel, save_weights
from motionscribe.models import config_path
from motionscribe.models.ar.transformer import ARConfig, ARTransformer
from motionscribe.models.length_estimator import LengthConfig, LengthEstimator
from motionscribe.models.mask_transformer.transformer import MaskedConfig, MaskedTransformer
from motionscribe.models.vq import build_tokenizer
from motionscribe.sampling import SamplerSettings
from motionscribe.train import textcache

from hashed_text import hashed_encoder, hashed_text
from tiny_world import HashedSentences

torch.set_num_threads(1)
REPO = config_path("x").parents[2]
CONTENTS = ["walk", "bow", "wave-left-hand", "run"]
PHRASES = {"walk": "walks forward", "bow": "bows politely", "wave-left-hand": "waves the left hand", "run": "runs"}


def _dataset(root):
    rng = np.random.default_rng(0)
    motions, visibles, entries = {}, {}, []
    plan = [("train", 40 + 9 * i) for i in range(8)] + [("val", 50), ("val", 61)] + \
           [("test", n) for n in (23, 37, 44, 58, 71, 90, 120, 210)]
    for c, (split, frames) in enumerate(plan):
        content = CONTENTS[c % len(CONTENTS)]
        t = np.arange(frames, dtype=np.float32)[:, None, None] / 20.0
        m = rng.normal(0, 0.3, (1, 18, 2)) + 0.1 * np.sin(2 * math.pi * (0.4 + 0.1 * c) * t + rng.normal(0, 1, (1, 18, 2)))
        key = f"clip{c}"
        motions[key], visibles[key] = m.astype(np.float32), np.ones((frames, 18), np.uint8)
        verb = PHRASES[content]
        entries.append({"block": key, "id": key, "source_id": key, "mirror": False, "yaw": 0, "content": content,
                        "style": "normal", "dataset": 0, "split": split,
                        "captions": [f"a person {verb}", f"someone {verb} {'slowly' if c % 2 else 'quickly'}"]})
    write_dataset(root, entries, motions, visibles, {"fps": 20, "joints": 18})


def _save(path, model, config, step=5, **extra):
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"model": model.state_dict(), "step": step, "config": config, **extra}, path)
    return path


def _sharpen(model, factor):
    """Random init gives near-uniform, text-blind logits: a larger head separates greedy decoding and a larger
    text projection makes the prompt matter."""
    with torch.no_grad():
        model.head.weight.mul_(factor)
        model.text.proj.weight.mul_(factor)
    return model


@pytest.fixture(scope="module")
def ws(tmp_path_factory):
    root = tmp_path_factory.mktemp("generation")
    data = root / "ds"
    _dataset(data)
    for split in ("train", "val", "test"):
        textcache.build(textcache.split_captions(data, split), textcache.cache_dir(data) / split, *hashed_encoder())
    torch.manual_seed(0)
    paths = {}
    for name in ("vq_conv1d_tiny", "vq_conv2d_tiny", "vq_joint2d_c6_tiny"):
        config = json.loads(config_path(name).read_text())
        paths[name] = _save(root / name / "final.pt", build_tokenizer(config).eval(), config)
    ar_config = json.loads(config_path("ar_tiny").read_text())
    for name in ("ar_conv1d", "ar_conv2d"):
        paths[name] = _save(root / name / "final.pt", _sharpen(ARTransformer(ARConfig.from_dict(ar_config)), 30), ar_config)
    masked_config = json.loads(config_path("masked_tiny").read_text())
    paths["masked"] = _save(root / "masked" / "final.pt",
                            _sharpen(MaskedTransformer(MaskedConfig.from_dict(masked_config)), 30), masked_config)
    length_config = json.loads(config_path("length_estimator_tiny").read_text())
    paths["length"] = _save(root / "length" / "final.pt", LengthEstimator(LengthConfig.from_dict(length_config)),
                            length_config)
    weights = root / "evaluator.safetensors"
    save_weights(EvaluatorModel(EvaluatorConfig(width=32, layers=1, heads=2, embed_dim=16, text_hidden=32)), weights)
    evaluator = Evaluator(weights, sentence_encoder=HashedSentences())
    text = text_features.TextFeatures([textcache.TextCache(textcache.cache_dir(data) / s) for s in ("train", "test")],
                                   hashed_encoder)
    return {"root": root, "data": data, "paths": paths, "evaluator": evaluator, "text": text}


def _ar(ws, name="ar_conv2d"):
    return checkpoints.load_ar(ws["paths"][name])[0]


def _masked(ws):
    return checkpoints.load_masked(ws["paths"]["masked"])[0]


def _text(ws, captions):
    states, mask = ws["text"].batch(captions)
    return states, mask, ws["text"].sentence(captions)


CAPTIONS = ["a person walks forward", "someone bows politely quickly", "a person runs", "someone waves the left hand slowly"]


# --- autoregressive ---

def _full_prefix_greedy(model, states, mask, n, guidance):
    """Reference: one prompt, the whole prefix through ARTransformer.forward at every step."""
    sp = model.config.special_tokens
    tokens = [sp["begin"]]
    uncond = torch.zeros_like(mask)
    with torch.no_grad():
        for step in range(n):
            x = torch.tensor([tokens])
            cond = model(x, states, mask)["logits"][0, -1].double()
            logits = cond
            if guidance != 1:
                u = model(x, states, uncond)["logits"][0, -1].double()
                logits = u + guidance * (cond - u)
            logits[[sp["begin"], sp["pad"], sp["end"]]] = float("-inf")
            tokens.append(int(logits.argmax()))
    return tokens[1:]


@pytest.mark.parametrize("guidance", [1.0, 2.5])
def test_kv_cache_greedy_equals_the_full_prefix_forward(ws, guidance):
    model = _ar(ws)
    states, mask, sentence = _text(ws, CAPTIONS)
    n_tokens = [7, 3, 12, 5]
    settings = SamplerSettings(temperature=0, guidance_scale=guidance)
    seeds = [0, 1, 2, 3]
    cached = batched_sampling.ARSampler(model, settings, "text_cached")(states, mask, sentence, n_tokens, seeds)
    export = batched_sampling.ARSampler(model, settings, "export")(states, mask, sentence, n_tokens, seeds)
    for i, n in enumerate(n_tokens):
        want = _full_prefix_greedy(model, states[i:i + 1, : int(mask[i].sum())], mask[i:i + 1, : int(mask[i].sum())],
                                   n, guidance)
        assert cached[i].tolist() == want
        assert export[i].tolist() == want
    assert len({tuple(c[:3]) for c in cached}) > 1, "prompts must lead to different tokens"


def test_cached_step_logits_match_the_exported_step(ws):
    model = _ar(ws)
    states, mask, _ = _text(ws, CAPTIONS)
    step = batched_sampling.ARStep(model)
    fast, slow = batched_sampling.TextCachedStep(step, states, mask), batched_sampling.ExportStep(step, states, mask)
    token = torch.full((4, 1), model.config.special_tokens["begin"])
    with torch.no_grad():
        for s in range(4):
            a, b = fast(token, s), slow(token, s)
            torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-5)
            token = a.argmax(-1, keepdim=True).clamp_max(model.config.codebook_size - 1)


def test_auto_duration_stops_at_end_and_never_gives_an_empty_motion(ws):
    model = _ar(ws)
    end = model.config.special_tokens["end"]
    with torch.no_grad():                       # make `end` the most likely token everywhere
        model.head.bias[end] = 50.0
    states, mask, sentence = _text(ws, CAPTIONS)
    codes = batched_sampling.ARSampler(model, SamplerSettings(temperature=0))(states, mask, sentence, None,
                                                                        [0, 1, 2, 3])
    assert [len(c) for c in codes] == [1, 1, 1, 1]
    with torch.no_grad():
        model.head.bias[end] = -50.0
    codes = batched_sampling.ARSampler(model, SamplerSettings(temperature=0))(states, mask, sentence, None,
                                                                        [0, 1, 2, 3])
    assert [len(c) for c in codes] == [model.config.max_tokens] * 4
    assert all((c < model.config.codebook_size).all() for c in codes)


# --- masked ---

def test_masked_length_estimator_picks_the_most_likely_lengths(ws):
    model = _masked(ws)
    estimator = checkpoints.load_length_estimator(ws["paths"]["length"])[0]
    states, mask, sentence = _text(ws, CAPTIONS)
    sampler = batched_sampling.MaskedSampler(model, SamplerSettings(steps=3), estimator)
    maps = sampler(states, mask, sentence, None, [0, 1, 2, 3])
    with torch.no_grad():
        want = estimator(torch.from_numpy(sentence))["length_logits"].argmax(-1) + 1
    assert [len(m) for m in maps] == want.tolist()


# --- guidance, filtering, seeding ---

def test_guidance_one_equals_unguided_even_with_the_uncond_rows_computed(ws, monkeypatch):
    states, mask, sentence = _text(ws, CAPTIONS)
    settings = SamplerSettings(temperature=1.0, top_p=0.9, guidance_scale=1.0, steps=4)
    samplers = [batched_sampling.ARSampler(_ar(ws), settings), batched_sampling.MaskedSampler(_masked(ws), settings)]
    plain = [s(states, mask, sentence, [5, 3, 6, 2], [3, 4, 5, 6]) for s in samplers]
    original = batched_sampling.with_uncond
    monkeypatch.setattr(batched_sampling, "with_uncond", lambda s, m, guided: original(s, m, True))
    doubled = [s(states, mask, sentence, [5, 3, 6, 2], [3, 4, 5, 6]) for s in samplers]
    for a, b in zip(plain, doubled):
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
    cond, uncond = torch.tensor([[1.0, 0.0]]), torch.tensor([[2.0, 0.5]])
    rows = torch.cat([cond, uncond])
    assert batched_sampling.guide(rows, 1, 1.0).tolist() == [[1.0, 0.0]]
    assert batched_sampling.guide(rows, 1, 3.0).tolist() == [[-1.0, -1.0]]


def test_top_k_and_top_p_keep_what_the_reference_sampler_keeps():
    rng = np.random.default_rng(0)
    for _ in range(20):
        logits = rng.normal(0, 2, 12)
        for top_k, top_p in [(3, 1.0), (0, 0.7), (5, 0.5), (0, 1.0)]:
            want = sampling._top_p(sampling._top_k(logits.tolist(), top_k), top_p)
            got = batched_sampling.restrict(torch.tensor(logits)[None], top_k, top_p)[0]
            assert (got.isinf().numpy() == np.isinf(want)).all()


def _token_generator(ws, kind, duration="fixed"):
    if kind == "ar":
        sampler = batched_sampling.ARSampler(_ar(ws), SamplerSettings(top_p=0.95, guidance_scale=2.0))
        tokenizer = checkpoints.load_tokenizer(ws["paths"]["vq_conv2d_tiny"])[0]
    else:
        estimator = checkpoints.load_length_estimator(ws["paths"]["length"])[0]
        sampler = batched_sampling.MaskedSampler(_masked(ws), SamplerSettings(guidance_scale=2.0, steps=4), estimator)
        tokenizer = checkpoints.load_tokenizer(ws["paths"]["vq_joint2d_c6_tiny"])[0]
    return generators.TokenGenerator(sampler, tokenizer, ws["text"], 49, batch_size=3, duration=duration)


@pytest.mark.parametrize("kind", ["ar", "masked"])
def test_generators_give_motions_of_the_asked_length_and_a_seed_repeats(ws, kind):
    generate = _token_generator(ws, kind)
    lengths = [23, 40, 8, 250]                     # 250 frames: capped at 49 tokens = 196 frames
    motions = generate(CAPTIONS, lengths, np.random.default_rng(5))
    assert [m.shape for m in motions] == [(23, 18, 2), (40, 18, 2), (8, 18, 2), (196, 18, 2)]
    again = generate(CAPTIONS, lengths, np.random.default_rng(5))
    other = generate(CAPTIONS, lengths, np.random.default_rng(6))
    for a, b in zip(motions, again):
        np.testing.assert_array_equal(a, b)
    assert any(not np.array_equal(a, b) for a, b in zip(motions, other))
    auto = _token_generator(ws, kind, "auto")(CAPTIONS, None, np.random.default_rng(5))
    assert all(len(m) % 4 == 0 and 4 <= len(m) <= 196 and m.shape[1:] == (18, 2) for m in auto)
    assert generate.timer.samples == 12 and generate.timer.seconds > 0


# --- retrieval ---

def test_reconstruction_rows_score_the_real_motions_through_the_tokens(ws):
    spec = {"kind": "reconstruction", "title": "reconstruction", "tokenizer": str(ws["paths"]["vq_joint2d_c6_tiny"])}
    row = generation_rows.build_row("recon", spec, text=ws["text"], data=ws["data"], batch_size=2)
    assert row.generate is None and row.info["tokenizer_step"] is not None
    assert "what these tokens keep" in generation_rows.describe(row)
    motion = np.random.default_rng(0).normal(size=(13, 18, 2)).astype(np.float32)
    out = row.transform(motion)
    assert out.shape == motion.shape                     # 13 frames in, 13 out (4 tokens decoded, then cut)
    tokenizer = checkpoints.load_tokenizer(ws["paths"]["vq_joint2d_c6_tiny"])[0]
    padded = np.concatenate([motion, np.repeat(motion[-1:], 3, 0)])
    with torch.no_grad():
        expected = tokenizer.decode(tokenizer.encode(torch.from_numpy(padded[None])))[0].numpy()[:13]
    np.testing.assert_allclose(out, expected, atol=1e-6)
    assert not np.allclose(out, motion, atol=1e-2)       # quantised: the round trip loses something


def test_retrieval_returns_a_motion_of_the_nearest_train_caption(ws):
    train = MotionDataset(ws["data"], "train")
    baseline = retrieval.NearestCaptionRetrieval(retrieval.retrieval_index(train, ws["text"]), ws["text"])
    prompts = ["a person bows politely now", "someone walks forward slowly", "quickly, someone runs"]
    out = baseline(prompts, [30, 500, 12], np.random.default_rng(0))
    captions = sorted({c for i in range(len(train)) for c in train.captions(i)})
    similarity = hashed_text(prompts)[2] @ hashed_text(captions)[2].T
    for prompt, motion, length, best in zip(prompts, out, [30, 500, 12], similarity.argmax(1)):
        pool = [train.motion(i)[:length] for i in range(len(train)) if captions[best] in train.captions(i)]
        assert any(np.array_equal(motion, m) for m in pool), prompt
    assert captions[similarity[0].argmax()] == "a person bows politely"


# --- the command-line run, results file and tables ---

def _config(ws, **rows):
    p = ws["paths"]
    ar = {"duration": "fixed", "sampling": {"temperature": 1.0, "top_p": 0.95, "guidance_scale": 2.0}}
    return {
        "protocol": {"batch_size": 4, "repeats": 2, "mm_texts": 3, "mm_generations": 2, "mm_pairs": 2},
        "batch_size": 3,
        "rows": rows or {
            "real": {"kind": "real", "title": "real motions"},
            "ar_conv1d": {"kind": "autoregressive", "title": "AR (conv1d tokens)", "checkpoint": str(p["ar_conv1d"]),
                          "tokenizer": str(p["vq_conv1d_tiny"]), **ar},
            "masked": {"kind": "masked", "title": "masked (joint2d tokens)", "checkpoint": str(p["masked"]),
                       "tokenizer": str(p["vq_joint2d_c6_tiny"]), "length_estimator": str(p["length"]),
                       "duration": "fixed", "sampling": {"guidance_scale": 2.0, "steps": 3}},
            "recon_joint2d": {"kind": "reconstruction", "title": "reconstruction (joint2d tokens)",
                              "tokenizer": str(p["vq_joint2d_c6_tiny"])},
            "retrieval": {"kind": "retrieval", "title": "retrieval baseline", "split": "train"},
        },
        "paraphrase": {"file": str(REPO / "export" / "configs" / "paraphrases.json"), "repeats": 2, "duration": "auto"},
        "timing": {"single_prompt_runs": 2},
    }


@pytest.fixture(scope="module")
def results(ws):
    out, table = ws["root"] / "generation.json", ws["root"] / "generation.md"
    generation.run(_config(ws), data=ws["data"], evaluator=ws["evaluator"], out=out, table=table,
                   text_encoder=hashed_encoder, log=lambda _: None)
    return json.loads(out.read_text()), table.read_text(), out


def test_results_file_records_rows_breakdown_timing_and_paraphrases(results):
    doc, _, _ = results
    assert [r["key"] for r in doc["rows"]] == ["real", "ar_conv1d", "masked", "recon_joint2d", "retrieval"]
    recon = doc["rows"][3]
    assert "multimodality" not in recon["metrics"] and "timing" not in recon and recon["metrics"]["fid"]["mean"] > 0
    assert set(recon["metrics"]["by_group"]) == set(CONTENTS)
    assert doc["protocol"]["repeats"] == 2 and doc["protocol"]["mm_generations"] == 2 and doc["count"] == 8
    assert doc["run"]["generations_per_generator"] == 2 * (8 + 3 * 2) + 2 * 72
    real, ar = doc["rows"][0], doc["rows"][1]
    assert "multimodality" not in real["metrics"] and "timing" not in real
    assert real["metrics"]["fid"]["mean"] == pytest.approx(0.0, abs=1e-4)
    assert set(real["metrics"]["by_group"]) == set(CONTENTS)
    pairs = sum(g["pairs"]["mean"] for g in real["metrics"]["by_group"].values())
    assert pairs == 8                                           # two full batches of 4
    top3 = sum(g["r_precision_top3"]["values"][0] * g["pairs"]["values"][0]
               for g in real["metrics"]["by_group"].values()) / 8
    assert top3 == pytest.approx(real["metrics"]["r_precision_top3"]["values"][0])
    assert ar["generator"]["sampling"] == {"temperature": 1.0, "top_k": 0, "top_p": 0.95, "guidance_scale": 2.0,
                                           "min_length_quantile": 0.0}
    assert ar["timing"]["protocol"]["samples"] == 2 * (8 + 3 * 2) and ar["timing"]["batch_size"] == 3
    assert ar["timing"]["paraphrase"]["samples"] == 2 * 72 and ar["timing"]["threads"] == torch.get_num_threads()
    assert len(ar["paraphrase"]["ranks"]) == 2 and len(ar["paraphrase"]["ranks"][0]) == 72
    assert 0 <= ar["paraphrase"]["top1"]["mean"] <= ar["paraphrase"]["top3"]["mean"] <= 1
    para = doc["paraphrase"]
    assert para["prompts"] == 72 and len(para["contents"]) == 24 and para["real_test_motions"]["count"] == 8
    assert para["canonical_captions"]["walk"] == "A person walks forward."
    for row in (real, ar, next(r for r in doc["rows"] if r["key"] == "masked")):
        assert row["auto_duration"]["motions"] == 8 and 0 <= row["auto_duration"]["under_1s"] <= 1
    assert "auto_duration" not in recon and set(doc["auto_duration"]["shortest_real_seconds"]) == set(CONTENTS)


def test_tables_render_from_the_results_file(results, tmp_path):
    doc, table, path = results
    assert table == generation_tables.generation_markdown(path)
    for needle in ("| real motions |", "| AR (conv1d tokens) |", "| masked (joint2d tokens) |",
                   "| retrieval baseline |", "| reconstruction (joint2d tokens) |",
                   "### Top-3 R-precision by content", "| wave-left-hand |", "### Auto-duration lengths",
                   "### Generation time", "### Paraphrase generalisation", "ceiling"):
        assert needle in table, needle
    fid = doc["rows"][1]["metrics"]["fid"]
    assert f"{fid['mean']:.3f} ± {fid['ci95']:.3f}" in table


def test_rows_run_apart_merge_into_one_results_file(ws, results, tmp_path):
    full, _, path = results
    out = tmp_path / "merged.json"
    out.write_text(path.read_text())
    doc = generation.run(_config(ws), data=ws["data"], evaluator=ws["evaluator"], out=out, table=None,
                         rows=["retrieval", "real"], text_encoder=hashed_encoder, merge=True, log=lambda _: None)
    assert [r["key"] for r in doc["rows"]] == ["real", "ar_conv1d", "masked", "recon_joint2d", "retrieval"]
    kept = {r["key"]: r for r in full["rows"]}
    assert doc["rows"][1] == kept["ar_conv1d"] and doc["rows"][2] == kept["masked"]
    assert doc["run"]["rows"] == ["real", "retrieval"]
    assert [m["rows"] for m in doc["run"]["merged"]] == [["ar_conv1d", "masked", "recon_joint2d"]]
    # a row the config no longer names leaves the results with the next merge
    config = _config(ws)
    del config["rows"]["masked"]
    doc = generation.run(config, data=ws["data"], evaluator=ws["evaluator"], out=out, table=None,
                         rows=["real"], text_encoder=hashed_encoder, merge=True, log=lambda _: None)
    assert [r["key"] for r in doc["rows"]] == ["real", "ar_conv1d", "recon_joint2d", "retrieval"]
    assert doc["run"]["dropped"] == ["masked"]
    other = json.loads(path.read_text())
    other["protocol"]["repeats"] += 1
    out.write_text(json.dumps(other))
    with pytest.raises(SystemExit, match="differ in protocol"):
        generation.run(_config(ws), data=ws["data"], evaluator=ws["evaluator"], out=out, table=None, rows=["real"],
                       text_encoder=hashed_encoder, merge=True, log=lambda _: None)


def test_sampling_sweep_scores_every_setting_and_picks_by_the_rule(ws, tmp_path):
    from motionscribe.eval import sweep

    config = _config(ws)
    plan = {"split": "test", "protocol": {"repeats": 1, "mm_texts": 2, "mm_generations": 2, "mm_pairs": 1},
            "diversity_tolerance": 0.15, "rows": {"ar_conv1d": {"grid": {"guidance_scale": [1.0, 3.0], "top_p": [0.9]}}}}
    out = tmp_path / "sweep.json"
    doc = sweep.run(plan, config, data=ws["data"], evaluator=ws["evaluator"], out=out, text_encoder=hashed_encoder,
                    log=lambda _: None)
    row = doc["rows"]["ar_conv1d"]
    assert [s["setting"] for s in row["settings"]] == [{"guidance_scale": 1.0, "top_p": 0.9},
                                                        {"guidance_scale": 3.0, "top_p": 0.9}]
    assert all(s["sampling"]["top_p"] == 0.9 for s in row["settings"])
    best = sweep.pick(row["settings"], doc["real"]["diversity"], 0.15)
    assert row["picked"] == (best["setting"] if best else None)
    assert "| guidance_scale 3.0, top_p 0.9 |" in sweep.markdown(json.loads(out.read_text()))
    # a sweep row standing for another checkpoint of a configured row (an ablation), merged into the same file
    plan["rows"] = {"masked_two_steps": {"row": "masked", "overrides": {"sampling": {"steps": 2}},
                                         "grid": {"guidance_scale": [2.0]}}}
    doc = sweep.run(plan, config, data=ws["data"], evaluator=ws["evaluator"], out=out, text_encoder=hashed_encoder,
                    log=lambda _: None)
    assert list(doc["rows"]) == ["ar_conv1d", "masked_two_steps"]
    assert [s["sampling"]["steps"] for s in doc["rows"]["masked_two_steps"]["settings"]] == [2]
    # a config row written as {"like": ...} is swept as the row it resolves to
    config["rows"]["ar_like"] = {"like": "ar_conv1d", "title": "AR, written as like"}
    plan["rows"] = {"ar_like": {"grid": {"guidance_scale": [2.0]}}}
    doc = sweep.run(plan, config, data=ws["data"], evaluator=ws["evaluator"], out=out, text_encoder=hashed_encoder,
                    log=lambda _: None)
    assert [s["sampling"]["guidance_scale"] for s in doc["rows"]["ar_like"]["settings"]] == [2.0]


def test_the_sweep_pick_is_the_best_top3_with_diversity_near_real():
    from motionscribe.eval.sweep import pick

    rows = [{"setting": {"g": g}, "metrics": {"r_precision_top3": r, "diversity": d}}
            for g, r, d in ((1, 0.80, 1.0), (2, 0.90, 0.80), (3, 0.85, 1.10), (4, 0.85, 0.95))]
    assert pick(rows, real_diversity=1.0, tolerance=0.15)["setting"] == {"g": 3}   # g=2 collapsed (-20 %)
    assert pick(rows, real_diversity=1.0, tolerance=0.25)["setting"] == {"g": 2}
    assert pick(rows[1:2], real_diversity=1.0, tolerance=0.15) is None


def test_applying_the_picks_writes_the_table_config_and_the_bundle_defaults(tmp_path):
    from motionscribe.eval.sweep import apply_picks

    evaluation = {"rows": {"ar_a": {"sampling": {"top_p": 0.9, "guidance_scale": 3.0}}, "ar_b": {"sampling": {}},
                           "masked": {"sampling": {"steps": 10}}}}
    bundle = {"generators": [{"id": "ar_a", "defaults": {"top_p": 0.9}}, {"id": "masked", "defaults": {"steps": 10}}]}
    eval_path, bundle_path = tmp_path / "eval.json", tmp_path / "bundle.json"
    eval_path.write_text(json.dumps(evaluation))
    bundle_path.write_text(json.dumps(bundle))
    sweep_plan = {"rows": {"ar_a": {"grid": {}}, "ablation": {"row": "masked", "grid": {}}}, "follow": {"ar_b": "ar_a"}}
    document = {"rows": {"ar_a": {"picked": {"top_p": 0.8, "guidance_scale": 2.0}},
                         "ablation": {"picked": {"guidance_scale": 9.0}}}}
    changed = apply_picks(document, sweep_plan, eval_path, bundle_path)
    evaluation, bundle = json.loads(eval_path.read_text()), json.loads(bundle_path.read_text())
    assert evaluation["rows"]["ar_a"]["sampling"] == {"top_p": 0.8, "guidance_scale": 2.0}
    assert evaluation["rows"]["ar_b"]["sampling"] == {"top_p": 0.8, "guidance_scale": 2.0}   # follows ar_a
    assert evaluation["rows"]["masked"]["sampling"] == {"steps": 10}                          # ablation: untouched
    assert bundle["generators"][0]["defaults"] == {"top_p": 0.8, "guidance_scale": 2.0}
    assert bundle["generators"][1]["defaults"] == {"steps": 10}
    assert "ar_a.top_p: 0.9 -> 0.8" in changed
    eval_path.write_text("{ \"rows\": " + json.dumps(evaluation["rows"]) + "}")        # hand formatting
    kept = eval_path.read_text()
    assert apply_picks(document, sweep_plan, eval_path, bundle_path) == [] and eval_path.read_text() == kept
    with pytest.raises(SystemExit, match="no pick"):
        apply_picks({"rows": {}}, sweep_plan, eval_path, bundle_path)
    with pytest.raises(SystemExit, match="ablation"):
        apply_picks(document, {**sweep_plan, "applies_picks": False}, eval_path, bundle_path)


def test_missing_checkpoints_stop_the_run_unless_allowed(ws, tmp_path):
    rows = {"real": {"kind": "real"},
            "gone": {"kind": "autoregressive", "checkpoint": str(tmp_path / "none.pt"),
                     "tokenizer": str(ws["paths"]["vq_conv2d_tiny"])}}
    config = {**_config(ws, **rows), "timing": {}, "paraphrase": {**_config(ws)["paraphrase"], "repeats": 1}}
    with pytest.raises(SystemExit, match="none.pt"):
        generation.run(config, data=ws["data"], evaluator=ws["evaluator"], out=tmp_path / "r.json", table=None,
                       text_encoder=hashed_encoder, log=lambda _: None)
    doc = generation.run(config, data=ws["data"], evaluator=ws["evaluator"], out=tmp_path / "r.json", table=None,
                         text_encoder=hashed_encoder, allow_missing=True, log=lambda _: None)
    assert [r["key"] for r in doc["rows"]] == ["real"] and "gone" in doc["run"]["skipped"]


def test_the_tokenizer_is_the_one_the_generator_was_trained_on(ws, tmp_path):
    import shutil

    from motionscribe.checksum import sha256_file

    run = tmp_path / "vq_run"
    run.mkdir()
    shutil.copy(ws["paths"]["vq_conv2d_tiny"], run / "latest.pt")
    config = json.loads(config_path("vq_conv2d_tiny").read_text())
    torch.manual_seed(9)
    _save(run / "final.pt", build_tokenizer(config), config, step=9)           # a later, different tokenizer
    ar_config = {**json.loads(config_path("ar_tiny").read_text()),
                 "train": {"inputs": {"tokenizer_sha256": sha256_file(run / "latest.pt")}}}
    path = _save(tmp_path / "ar.pt", ARTransformer(ARConfig.from_dict(ar_config)), ar_config)
    spec = {"kind": "autoregressive", "checkpoint": str(path), "tokenizer": str(run)}
    row = generation_rows.build_row("ar", spec, text=ws["text"], data=ws["data"], batch_size=2)
    assert row.info["tokenizer"].endswith("latest.pt") and row.info["tokenizer_step"] == 5
    (run / "latest.pt").unlink()
    with pytest.raises(SystemExit, match="trained on"):
        generation_rows.build_row("ar", spec, text=ws["text"], data=ws["data"], batch_size=2)
    row = generation_rows.build_row("ar", spec, text=ws["text"], data=ws["data"], batch_size=2, check_sha=False)
    assert row.info["tokenizer"].endswith("final.pt")


# --- paraphrases ---

def _template_outputs(content: str, bank: dict) -> set[str]:
    """Every caption the templates of captions.py can make for one content, lower-cased, without the period."""
    phrases = bank["contents"][content]
    nouns = ["person", "figure", "character", "individual"]
    out = set()
    for style in bank["styles"].values():
        adjs = style.get("adj", [])
        adj_noun = [f"{article(a)} {a} {n}" for a in adjs for n in nouns]
        values = {"subject": bank["subjects"], "subject_noun": bank["subject_nouns"], "present": phrases["present"],
                  "ing": phrases["ing"], "adj_subject": adj_noun + [f"the {a} person" for a in adjs],
                  "adj_subject_noun": adj_noun, "adv_pre": style.get("adv_pre", []),
                  "adv_post": style.get("adv_post", []), "adv_post_cap": style.get("adv_post", []),
                  "style_noun": style.get("nouns", [])}
        for template in bank["templates"]["plain"] + bank["templates"]["styled"]:
            slots = [s for s in values if "{" + s + "}" in template]
            for combo in itertools.product(*(values[s] for s in slots)):
                text = template.format(**dict(zip(slots, combo)))
                out.add(" ".join(text.split()).lower())
    return out


def test_paraphrases_are_held_out_from_the_caption_templates_and_the_dataset():
    prompts = paraphrase.ParaphraseSet.load()
    bank = load_bank()
    assert len(prompts.contents) == 24 and set(prompts.contents) <= set(bank["contents"])
    assert 48 <= len(prompts.texts) <= 72 and len(set(prompts.texts)) == len(prompts.texts)
    for content in prompts.contents:
        assert prompts.labels.count(content) >= 2, content
    made = set().union(*(_template_outputs(c, bank) for c in bank["contents"]))
    assert {"a person walks forward", "someone walks forward happily"} <= made
    for text in prompts.texts:
        assert text.lower().rstrip(".") not in made, text
    clips = REPO / "data" / "bandai" / "clips.json"
    if clips.exists():
        index = json.loads(clips.read_text())
        captions = {c.lower().rstrip(".") for item in index["clips"] for c in item["captions"]}
        assert not [t for t in prompts.texts if t.lower().rstrip(".") in captions]
        assert set(prompts.contents) == {item["content"] for item in index["clips"]}


def test_content_ranks_count_ties_against_the_intended_class():
    classes = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0]])
    features = np.array([[0.1, 0.0], [0.5, 0.0], [0.9, 0.0]])
    ranks = paraphrase.content_ranks(features, classes, [0, 0, 2])
    assert ranks.tolist() == [0, 1, 2]
    assert paraphrase.accuracy(ranks) == {"top1": pytest.approx(1 / 3), "top3": 1.0}
