"""Golden vectors shared with the TypeScript side (tests/fixtures/golden/, format in its README.md).

    uv run python -m motionscribe.goldens                      # sampling.json only
    uv run python -m motionscribe.goldens --bundle ../public/models/fixtures   # + fixture_bundle.json, fixture_editing.json

`sampling.json` pins the seeded sampler with fake models (logits tables), so the TS twin can be checked
without ONNX; `fixture_bundle.json` pins the fixture bundle's graphs and full generations through ORT.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from . import sampling, step_functions
from .editing_goldens import build_editing_goldens, editing_golden_name
from .golden_io import FORMAT_VERSION, GENERATIONS, GOLDEN_CAPTION, GOLDEN_DIR, settings_json, tensor_json, write_json
from .paths import REPO_ROOT
from .sampling import Mulberry32, SamplerSettings

def _f32(values) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=np.float32).reshape(-1)]


# --- sampling.json ---------------------------------------------------------------------------------------

def _draw_cases(rand: np.random.Generator) -> list[dict]:
    r8 = _f32(rand.normal(0, 1.5, 8))
    r8u = _f32(rand.normal(0, 1.5, 8))
    r512 = _f32(rand.normal(0, 2.0, 512))
    r512u = _f32(rand.normal(0, 2.0, 512))
    S = SamplerSettings
    return [
        ("argmax_all_tied", [0.0] * 6, None, S(temperature=0), [], 1),
        ("argmax_tie_lowest_index", [1.0, 3.0, 3.0, 2.0], None, S(temperature=0), [], 1),
        ("argmax_banned", [1.0, 3.0, 3.0, 2.0], None, S(temperature=0), [1, 2], 1),
        ("plain_t1", r8, None, S(), [], 12),
        ("uniform_t1", [0.5] * 5, None, S(), [], 12),
        ("t0.5", r8, None, S(temperature=0.5), [], 12),
        ("t2.0", r8, None, S(temperature=2.0), [], 12),
        ("top_k1", r8, None, S(top_k=1), [], 4),
        ("top_k3", r8, None, S(top_k=3), [], 12),
        ("top_k_ties_at_boundary", [2.0, 5.0, 5.0, 5.0, 1.0, 5.0], None, S(top_k=2), [], 12),
        ("top_k_larger_than_vocab", r8, None, S(top_k=100), [], 6),
        ("top_p0.5", r8, None, S(top_p=0.5), [], 12),
        ("top_p0.9", r8, None, S(top_p=0.9), [], 12),
        ("top_p_tiny", r8, None, S(top_p=0.01), [], 4),
        ("top_p_prob_ties", [1.0, 2.0, 2.0, 0.0, 2.0, 1.0], None, S(top_p=0.6), [], 12),
        ("top_k_and_top_p", r8, None, S(top_k=5, top_p=0.7, temperature=0.8), [], 12),
        ("guidance3", r8, r8u, S(guidance_scale=3.0), [], 12),
        ("guidance1_skipped", r8, r8u, S(guidance_scale=1.0), [], 12),
        ("guidance0_uncond_only", r8, r8u, S(guidance_scale=0.0), [], 12),
        ("guidance_t0", r8, r8u, S(guidance_scale=2.5, temperature=0), [], 1),
        ("guidance_banned", r8, r8u, S(guidance_scale=2.0), [0, 7], 12),
        ("peaked_underflow", [0.0, 800.0, 0.0, 799.0], None, S(), [], 8),
        ("k512_mix", r512, r512u, S(guidance_scale=2.0, temperature=0.9, top_k=50, top_p=0.95), [], 16),
        ("k512_plain", r512, None, S(), [], 16),
    ]


def _ar_case(rand, name, K, max_tokens, n_tokens, seed, settings, end_bias, min_tokens=1, prefix=None):
    rows = 2 if settings.guidance_scale != 1 else 1
    table = rand.normal(0, 1.0, (max_tokens, rows, K + 3)).astype(np.float32)
    table[:, :, K] += np.float32(end_bias)  # makes auto-duration cases stop early
    calls = []

    def step_fn(token, step):
        calls.append([token, step])
        return table[step]

    special = {"end": K, "begin": K + 1, "pad": K + 2}
    codes = sampling.generate_autoregressive(step_fn, special_tokens=special, max_tokens=max_tokens, seed=seed,
                                             settings=settings, n_tokens=n_tokens, min_tokens=min_tokens,
                                             prefix=prefix or ())
    case = {"name": name, "codebook_size": K, "special_tokens": special, "max_tokens": max_tokens,
            "n_tokens": n_tokens, "min_tokens": min_tokens, "seed": seed,
            "settings": settings_json(settings), "logits": tensor_json(table),
            "calls": calls, "codes": codes}
    return case if prefix is None else {**case, "prefix": list(prefix)}


def _masked_case(rand, name, N, C, K, seed, settings, inpaint):
    rows = 2 if settings.guidance_scale != 1 else 1
    table = rand.normal(0, 1.0, (settings.steps, rows, N, C, K)).astype(np.float32)
    kept = editable = None
    if inpaint:
        kept = rand.integers(0, K, (N, C))
        editable = np.zeros((N, C), bool)
        editable[N // 3: N // 3 + max(1, N // 2)] = True
        editable[0, C - 1] = True
    calls = []

    def model_fn(ids):
        calls.append(ids.tolist())
        return table[len(calls) - 1]

    trace = []
    special = {"mask": K, "pad": K + 1}
    tokens = sampling.generate_masked(model_fn, n_tokens=N, columns=C, codebook_size=K, special_tokens=special,
                                      seed=seed, settings=settings, kept=kept, editable=editable, trace=trace)
    return {"name": name, "n_tokens": N, "columns": C, "codebook_size": K, "special_tokens": special, "seed": seed,
            "settings": settings_json(settings, masked=True),
            "kept": None if kept is None else kept.tolist(),
            "editable": None if editable is None else editable.tolist(),
            "logits": tensor_json(table), "model_inputs": calls, "trace": trace, "tokens": tokens.tolist()}


def build_sampling_goldens() -> dict:
    rand = np.random.default_rng(20260513)
    prng = []
    for seed in (0, 1, 42, 123456789, 2**32 - 1):
        rng = Mulberry32(seed)
        uints = [rng.next_uint32() for _ in range(16)]
        prng.append({"seed": seed, "uint32": uints, "float": [u / 4294967296.0 for u in uints]})
    draws = []
    for i, (name, cond, uncond, settings, banned, count) in enumerate(_draw_cases(rand)):
        seed = 1000 + i
        rng = Mulberry32(seed)
        ids = [sampling.draw(cond, uncond, settings, rng, banned) for _ in range(count)]
        draws.append({"name": name, "seed": seed, "cond": cond, "uncond": uncond,
                      "settings": settings_json(settings), "banned": banned, "ids": ids})
    schedules = [{"editable": m, "steps": s, "masked": sampling.masked_schedule(m, s)}
                 for m, s in ((1, 1), (3, 3), (10, 4), (49, 10), (294, 10), (882, 18), (7, 12), (5, 1))]
    S = SamplerSettings
    autoregressive = [
        _ar_case(rand, "auto_plain", 6, 10, None, 7, S(), 1.0),
        _ar_case(rand, "auto_guided_topk", 6, 10, None, 8, S(guidance_scale=2.0, top_k=3), 0.5),
        _ar_case(rand, "fixed_duration", 6, 10, 7, 9, S(top_p=0.8), 3.0),
        _ar_case(rand, "fixed_t0_end_banned", 6, 8, 8, 10, S(temperature=0), 5.0),
        _ar_case(rand, "auto_reaches_max", 6, 5, None, 11, S(temperature=0.7), -5.0),
    ]
    masked = [
        _masked_case(rand, "plain", 5, 3, 8, 21, S(steps=4), False),
        _masked_case(rand, "guided_filtered", 6, 2, 8, 22, S(steps=5, guidance_scale=3.0, top_k=4, top_p=0.9), False),
        _masked_case(rand, "t0", 4, 3, 6, 23, S(steps=3, temperature=0), False),
        _masked_case(rand, "inpaint", 7, 3, 8, 24, S(steps=4, guidance_scale=2.0), True),
        _masked_case(rand, "one_step", 3, 2, 5, 25, S(steps=1), False),
    ]
    # cases added later draw their tables after the older ones, so those stay as they were
    autoregressive += [
        _ar_case(rand, "auto_end_banned_before_min_tokens", 6, 10, None, 12, S(), 4.0, min_tokens=4),
        _ar_case(rand, "auto_t0_min_tokens", 6, 10, None, 13, S(temperature=0), 6.0, min_tokens=3),
    ]
    length_floors = []
    for i, (quantile, scale) in enumerate(((0.05, 1.0), (0.5, 2.0), (0.0, 1.0), (1.0, 1.0), (0.3, 0.0))):
        logits = _f32(rand.normal(0, scale, 12))
        length_floors.append({"length_logits": logits, "quantile": quantile, "max_tokens": 10,
                              "min_tokens": sampling.min_auto_tokens(logits, quantile, 10),
                              "auto_length": sampling.auto_length(logits, 10)})
    # prefix-conditioned generation (contracts/README.md, "Autoregressive prefix"): the prefix codes are
    # written without a draw; the end-heavy tables show `end` banned until one code past the prefix
    autoregressive_prefix = [
        _ar_case(rand, "prefix_auto_end_banned_past_prefix", 6, 10, None, 14, S(), 6.0, prefix=[5, 0, 3]),
        _ar_case(rand, "prefix_auto_min_tokens_above_prefix", 6, 10, None, 15, S(), 6.0, min_tokens=6,
                 prefix=[1, 1]),
        _ar_case(rand, "prefix_auto_guided", 6, 10, None, 16, S(guidance_scale=2.0, top_p=0.9), 0.5,
                 prefix=[2, 4, 4, 0]),
        _ar_case(rand, "prefix_fixed_duration", 6, 10, 7, 17, S(top_k=3), 3.0, prefix=[0, 1, 2, 3, 4]),
        _ar_case(rand, "prefix_t0_fills_to_max", 6, 5, None, 18, S(temperature=0), -5.0, prefix=[3, 3, 3, 3]),
    ]
    return {"format": FORMAT_VERSION, "spec": "contracts/README.md#sampling", "prng": prng, "draws": draws,
            "masked_schedules": schedules, "length_floors": length_floors, "autoregressive": autoregressive,
            "masked": masked, "autoregressive_prefix": autoregressive_prefix}


# --- fixture_bundle.json --------------------------------------------------------------------------------

def _generation(bundle, text, gen_id: str, seed: int, overrides: dict, n_tokens: int | None, kept=None,
                editable=None) -> dict:
    gen = bundle.generator(gen_id)
    settings = SamplerSettings.from_defaults(gen["defaults"], **overrides)
    tokens = bundle.tokens(gen, text, settings, seed, n_tokens, kept, editable)
    out = {"generator": gen_id, "seed": seed, "settings": settings_json(settings, gen["kind"] == "masked"),
           "n_tokens": n_tokens}
    if gen["kind"] == "autoregressive":
        out["tokens"] = tokens.reshape(-1).tolist()
        out["min_tokens"] = 1 if n_tokens is not None else bundle.min_auto_tokens(gen, text, settings)
    else:
        out["tokens"] = tokens.tolist()
    if kept is not None:
        out["kept"] = np.asarray(kept).tolist()
        out["editable"] = np.asarray(editable).tolist()
    return out


def build_bundle_goldens(bundle_dir: str | Path) -> dict:
    """Python ORT outputs of the bundle's graphs for fixed inputs, plus full seeded generations (through the
    Python API, motionscribe.api, which runs a bundle as the app does)."""
    from .api import Bundle
    from .manifest import sha256_file
    from .synthetic import synthetic_motion

    runtime = Bundle(bundle_dir)
    bundle, manifest = runtime.folder, runtime.manifest
    prompt = runtime.encode_text(GOLDEN_CAPTION)
    input_ids, attention_mask = prompt.ids, prompt.mask
    token_states, sentence = prompt.token_states, prompt.sentence
    text = {"caption": GOLDEN_CAPTION, "input_ids": tensor_json(input_ids),
            "attention_mask": tensor_json(attention_mask), "token_states": tensor_json(token_states),
            "sentence_embedding": tensor_json(sentence)}

    motion = synthetic_motion(16, seed=5)
    tokenizer_goldens = []
    for tok in manifest["tokenizers"]:
        (encoded,) = runtime.session(tok["encoder"]).run(None, {"motion": motion})
        k, c = tok["codebook_size"], tok["columns"]
        fixed = (np.arange(6 * c, dtype=np.int64) * 7 % k).reshape((1, 6) if c == 1 else (1, 6, c))
        (decoded,) = runtime.session(tok["decoder"]).run(None, {"tokens": fixed})
        tokenizer_goldens.append({"id": tok["id"], "encoder_input": tensor_json(motion),
                                  "encoder_tokens": tensor_json(encoded), "decoder_input": tensor_json(fixed),
                                  "decoder_motion": tensor_json(decoded)})

    generator_goldens = []
    for gen in manifest["generators"]:
        entry = {"id": gen["id"]}
        sess = runtime.session(gen["onnx"])
        k = next(t for t in manifest["tokenizers"] if t["id"] == gen["tokenizer"])["codebook_size"]
        if gen["kind"] == "autoregressive":
            fed = [gen["special_tokens"]["begin"], 3, k - 1, 0]
            step_fn = step_functions.OrtAutoregressiveStep(sess, runtime.session(gen["text_onnx"]), token_states,
                                                     attention_mask, gen["cache"], guided=True)
            entry["ar_steps"] = {"batch_rows": ["cond", "uncond (all-zero text_mask)"], "tokens": fed,
                                 "logits": [tensor_json(step_fn(t, s)) for s, t in enumerate(fed)]}
        else:
            columns = next(t for t in manifest["tokenizers"] if t["id"] == gen["tokenizer"])["columns"]
            ids = (np.arange(5 * columns, dtype=np.int64) * 5 % (k + 1)).reshape(1, 5, columns)
            ids[0, 1] = gen["special_tokens"]["mask"]
            (logits,) = sess.run(None, {"tokens": ids, "text_states": token_states, "text_mask": attention_mask})
            entry["masked_pass"] = {"tokens": tensor_json(ids), "logits": tensor_json(logits)}
        if "length_estimator" in gen:
            length_logits = runtime.length_logits(gen, prompt)[None]
            quantile = gen["defaults"].get("min_length_quantile", 0.0)
            entry["length"] = {"length_logits": tensor_json(length_logits),
                               "argmax_tokens": sampling.auto_length(length_logits[0], gen["max_tokens"]),
                               "min_length_quantile": quantile,
                               "min_tokens": sampling.min_auto_tokens(length_logits[0], quantile, gen["max_tokens"])}
        generator_goldens.append(entry)

    generations = [_generation(runtime, prompt, gen["id"], *spec)
                   for gen in manifest["generators"] for spec in GENERATIONS[gen["kind"]]]
    # inpainting: keep each masked generator's first generation, re-generate time steps 3..6 and one extra cell
    for gen in (g for g in manifest["generators"] if g["kind"] == "masked"):
        base = next(g for g in generations if g["generator"] == gen["id"])
        kept = np.asarray(base["tokens"])
        editable = np.zeros(kept.shape, bool)
        editable[3:7] = True
        editable[0, 0] = True
        generations.append(_generation(runtime, prompt, gen["id"], 55, {}, kept.shape[0], kept=kept,
                                       editable=editable))
    return {"format": FORMAT_VERSION, "bundle": bundle.resolve().relative_to(REPO_ROOT).as_posix(),
            "manifest_sha256": sha256_file(bundle / "manifest.json"),
            "text": text, "tokenizers": tokenizer_goldens, "generators": generator_goldens,
            "generations": generations}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=GOLDEN_DIR)
    parser.add_argument("--bundle", type=Path, help="also write the bundle goldens for this bundle")
    parser.add_argument("--golden-name", default="fixture_bundle.json",
                        help="file name of the bundle goldens (shipped bundles: <id>_bundle.json)")
    parser.add_argument("--editing", action=argparse.BooleanOptionalAction, default=None,
                        help="also write <name>_editing.json (default: where one is already in --out, as the "
                             "fixture bundle's is; shipped bundles' editing goldens are not committed)")
    args = parser.parse_args(argv)
    print(write_json(args.out / "sampling.json", build_sampling_goldens()))
    if args.bundle is not None:
        print(write_json(args.out / args.golden_name, build_bundle_goldens(args.bundle)))
        editing_path = args.out / editing_golden_name(args.golden_name)
        if args.editing or (args.editing is None and editing_path.is_file()):
            print(write_json(editing_path, build_editing_goldens(args.bundle)))


if __name__ == "__main__":
    main()
