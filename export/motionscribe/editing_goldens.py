"""<bundle>_editing.json: chains, composition and AR prefixes through a bundle (Bundle.chain, Bundle.generate with
a prefix, editing.composite_parts), with every intermediate map, for the TypeScript twin (tests/fixtures/golden/,
format in its README.md). Written by `python -m motionscribe.goldens --bundle ...` beside the bundle goldens."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .golden_io import FORMAT_VERSION, GENERATIONS, GOLDEN_CAPTION, settings_json, tensor_json
from .paths import REPO_ROOT

# (name, request, seed, settings overrides): request {"prompt", "seconds"} is split by the chain rule,
# {"segments": [...]} is taken as given; run on the bundle's first masked generator.
CHAINS = [
    ("chain_of_the_caption", {"prompt": GOLDEN_CAPTION, "seconds": "auto"}, 1234, {}),
    ("three_segments_composed_seed_wraps",
     {"prompt": "walk forward while waving the right hand, then bow, then turn around", "seconds": 1.2},
     2**32 - 2, {}),
    ("composed_single_segment", {"prompt": "a person walks while raising the left arm", "seconds": "auto"}, 5, {}),
    ("past_max_tokens_one_token_segments",
     {"segments": [{"base": "a person runs", "part": None, "parts": [], "seconds": 9.8},
                   {"base": "jump", "part": "raise both arms", "parts": ["right arm", "left arm"], "seconds": 0.2},
                   {"base": "bow", "part": None, "parts": [], "seconds": 0.2},
                   {"base": "kick", "part": "shake the head", "parts": [], "seconds": 0.4}]},
     77, {"temperature": 0.7, "top_k": 8, "top_p": 0.9, "guidance_scale": 3.0, "steps": 6}),
]
# (name, seed, settings overrides, n_tokens, prefix: (index of the golden generation whose codes start it, k)
# or a literal list), on every autoregressive generator
PREFIXES = [
    ("auto_from_a_generation", 1234, {}, None, (0, 4)),
    ("fixed_duration", 99, {"temperature": 0.8, "top_k": 10, "top_p": 1.0, "guidance_scale": 1.0}, 10, (0, 5)),
    ("one_code_left", 3, {}, None, [5] * 48),
]


def _segment_json(seg) -> dict:
    return {"base": seg.base, "part": seg.part, "parts": list(seg.parts), "seconds": seg.seconds}


def build_editing_goldens(bundle_dir: str | Path) -> dict:
    """Chained and composed generations (Bundle.chain) and AR prefix generations (Bundle.generate(prefix=...)),
    with every intermediate map, so the TypeScript twin can find where it parts from the contract."""
    from . import editing_bundle
    from .api import Bundle
    from .manifest import sha256_file

    runtime = Bundle(bundle_dir)
    manifest = runtime.manifest
    chains = []
    masked = [g for g in manifest["generators"] if g["kind"] == "masked"]
    for gen in masked[:1]:
        for name, request, seed, overrides in CHAINS:
            if "prompt" in request:
                segments = editing_bundle.segments_of(request["prompt"], request["seconds"])
            else:
                segments = [editing_bundle.Segment(s["base"], s["part"], tuple(s["parts"]), s["seconds"])
                            for s in request["segments"]]
            motion = runtime.chain(segments, generator=gen["id"], seed=seed, **overrides)
            chains.append({
                "name": name, "generator": gen["id"], "seed": seed, "request": request,
                "settings": settings_json(motion.settings, masked=True),
                "segments": [{**_segment_json(r.segment), "n_tokens": r.span[1] - r.span[0], "span": list(r.span),
                              "columns": list(r.columns), "base_tokens": r.base_tokens.tolist(),
                              "tokens": r.tokens.tolist()} for r in motion.segments],
                "seams": [{"boundary": s.boundary, "window": list(s.window), "editable": list(s.editable),
                           "seed": s.seed} for s in motion.seams],
                "tokens": motion.tokens.tolist(), "frame_count": int(motion.frames.shape[0]),
                "frames_head": tensor_json(motion.frames[:8]), "frames_tail": tensor_json(motion.frames[-8:]),
                # a composition's frames are a joint composite (contracts/README.md); this is the whole decode
                **({"decoded_head": tensor_json(motion.decoded[:8]), "decoded_tail": tensor_json(motion.decoded[-8:])}
                   if motion.decoded is not None else {})})
    prefixes = []
    for gen in (g for g in manifest["generators"] if g["kind"] == "autoregressive"):
        for name, seed, overrides, n_tokens, source in PREFIXES:
            if isinstance(source, tuple):
                index, k = source
                seed0, overrides0, n0 = GENERATIONS["autoregressive"][index]
                first = runtime.generate(GOLDEN_CAPTION, generator=gen["id"], seed=seed0, token_count=n0, **overrides0)
                prefix = first.tokens.reshape(-1)[:k].tolist()
            else:
                prefix = list(source)
            motion = runtime.generate(GOLDEN_CAPTION, generator=gen["id"], seed=seed, token_count=n_tokens,
                                      prefix=prefix, **overrides)
            text = runtime.encode_text(GOLDEN_CAPTION)
            floor = 1 if n_tokens is not None else runtime.min_auto_tokens(gen, text, motion.settings)
            prefixes.append({"name": name, "generator": gen["id"], "seed": seed,
                             "settings": settings_json(motion.settings), "n_tokens": n_tokens, "min_tokens": floor,
                             "prefix": prefix, "tokens": motion.tokens.reshape(-1).tolist()})
    return {"format": FORMAT_VERSION, "spec": "contracts/README.md#editing-chaining-and-composing",
            "bundle": runtime.folder.resolve().relative_to(REPO_ROOT).as_posix(),
            "manifest_sha256": sha256_file(runtime.folder / "manifest.json"), "caption": GOLDEN_CAPTION,
            "chains": chains, "prefixes": prefixes, "composites": _composite_cases(runtime, masked[0])}


# (name, edited body parts) composited over a composed chain's decodes, as contracts/README.md's "Joint compositing"
COMPOSITES = [("right_arm", ["right arm"]), ("left_leg_and_head", ["left leg", "head"]),
              ("torso_and_left_arm", ["torso", "left arm"]), ("every_part", None), ("a_column_without_a_part", ["column 7"])]


def _composite_cases(runtime, gen: dict) -> list[dict]:
    """editing.composite_parts on real decodes: the previous tokens' decode D0 (a composition's base map), the new
    decode D1 (its whole map), and a previous motion P = D0 moved by a per-joint offset (a motion shown before
    that is itself a composite, so kept joints and the parent offset are told apart), the 16 frames up to 4 past
    the last one D1 changes (in the plain segment after the composed one), so every frame-level rule is in them."""
    from . import editing, editing_bundle

    motion = runtime.chain("a person walks while raising the left arm, then bows", generator=gen["id"], seed=5,
                           joint_compositing=False)
    d1 = motion.frames
    d0 = runtime.decode(gen["tokenizer"], editing_bundle.base_map(motion.tokens, motion.segments, motion.seams))
    last = int(np.flatnonzero((d1 != d0).any((1, 2)))[-1])
    at = min(len(d1) - 16, last - 11)
    d0, d1 = d0[at: at + 16], d1[at: at + 16]
    previous = (d0 + np.linspace(-0.2, 0.2, 36, dtype=np.float32).reshape(18, 2)).astype(np.float32)
    cases = []
    for name, parts in COMPOSITES:
        parts = list(editing.EDITING.part_names) if parts is None else parts
        cases.append({"name": name, "edited": parts, "previous": tensor_json(previous),
                      "previous_decoded": tensor_json(d0), "decoded": tensor_json(d1),
                      "frames": tensor_json(editing.composite_parts(previous, d0, d1, parts))})
    return cases


def editing_golden_name(bundle_golden_name: str) -> str:
    """fixture_bundle.json -> fixture_editing.json (the bundle goldens' name with _editing for _bundle)."""
    stem = bundle_golden_name.removesuffix(".json").removesuffix("_bundle")
    return f"{stem}_editing.json"
