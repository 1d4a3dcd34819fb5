"""The generation evaluation's rows (configs/generation_eval.json): real motions, tokenizer round trips,
token generators over their checkpoints, the retrieval baseline; each built and checked from its entry."""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

from ..batched_sampling import ARSampler, MaskedSampler
from ..checkpoints import candidates, check_pair, load_ar, load_length_estimator, load_masked, load_tokenizer, trained_on
from ..checksum import sha256_file
from ..int8_weights import round_as_stored
from ..models import config_path
from ..paths import EXPORT_DIR, repo_relative as relative
from ..sampling import SamplerSettings
from .generators import Timer, TokenGenerator
from .reconstruction import round_trip
from .retrieval import NearestCaptionRetrieval, retrieval_index
from .text_features import TextFeatures


def resolve(path: str | Path) -> Path:
    """Config paths are relative to export/."""
    path = Path(path)
    return path if path.is_absolute() else EXPORT_DIR / path


class MissingInput(Exception):
    pass


@dataclass
class Row:
    key: str
    spec: dict
    generate: Callable | None = None          # protocol.Generator; None for the real motions
    info: dict = field(default_factory=dict)
    transform: Callable | None = None         # reconstruction rows: real motion -> tokenizer round trip

    @property
    def timer(self) -> Timer | None:
        return getattr(self.generate, "timer", None)


# --- building rows ----------------------------------------------------------------------------------------

def row_specs(config: dict) -> dict[str, dict]:
    """The config's rows, a row {"like": key, ...} being that row's entry with its own keys on top (the
    int8 rows: the shipped generator's entry, its weights rounded as the bundle stores them)."""
    rows = config["rows"]
    specs = {}
    for key, spec in rows.items():
        if "like" in spec:
            base = rows.get(spec["like"])
            if base is None or "like" in base:
                raise SystemExit(f"{key}: like {spec['like']!r} names no plain row of the config")
            spec = {**base, **{k: v for k, v in spec.items() if k != "like"}}
        specs[key] = spec
    return specs


def _existing(spec: dict, keys: tuple[str, ...]) -> dict[str, Path]:
    paths = {k: resolve(spec[k]) for k in keys if spec.get(k)}
    missing = [relative(p) for p in paths.values() if not p.exists()]
    if missing:
        raise MissingInput(", ".join(missing))
    return paths


def resolve_tokenizer(ref: str, trained_sha: str | None) -> Path:
    """A tokenizer checkpoint (.pt), or a run folder whose final.pt / latest.pt are the candidates. Where the
    generator recorded the sha256 of the tokenizer its tokens came from, the candidate with that sha256 wins
    (build_row's check_pair refuses any other: a retrained tokenizer's codes mean something else)."""
    places = candidates(resolve(ref))
    existing = [c for c in places if c.exists()]
    if not existing:
        raise MissingInput(" or ".join(relative(c) for c in places))
    return next((c for c in existing if trained_sha and sha256_file(c) == trained_sha), existing[0])


def _random_tokenizer(ref: str):
    from ..models.vq import build_tokenizer

    name = Path(ref).parent.name if Path(ref).suffix == ".pt" else Path(ref).name
    return build_tokenizer(json.loads(config_path(name).read_text())).eval(), {"step": 0}


def _generator_info(spec: dict, paths: dict, state: dict, model, tok_state: dict, settings: SamplerSettings) -> dict:
    info = {"kind": spec["kind"], "checkpoint": relative(paths.get("checkpoint", Path("random-init"))),
            "step": int(state.get("step", 0)), "parameters": int(model.parameter_count()),
            "tokenizer": relative(paths.get("tokenizer", Path("random-init"))),
            "tokenizer_step": int(tok_state.get("step", 0)), "duration": spec.get("duration", "fixed"),
            "sampling": asdict(settings)}
    info["sampling"].pop("steps" if spec["kind"] == "autoregressive" else "min_length_quantile")
    if spec["kind"] == "autoregressive":
        info["step_module"] = spec.get("step", "text_cached")
    return info


def _random_generator(kind: str, name: str):
    if kind == "autoregressive":
        from ..models.ar.transformer import ARConfig, ARTransformer

        model = ARTransformer(ARConfig.load(config_path(name)))
    else:
        from ..models.mask_transformer.transformer import MaskedConfig, MaskedTransformer

        model = MaskedTransformer(MaskedConfig.load(config_path(name)))
    from ..models.length_estimator import LengthConfig, LengthEstimator

    return model.eval(), LengthEstimator(LengthConfig.load(config_path("length_estimator"))).eval()


def build_row(key: str, spec: dict, *, text: TextFeatures, data: Path, batch_size: int,
              check_sha: bool = True, random_init: bool = False) -> Row:
    """A row from its config entry. random_init builds the networks from their configs (for --estimate
    before the checkpoints exist)."""
    kind = spec["kind"]
    if kind == "real":
        return Row(key, spec)
    if kind == "retrieval":
        from ..data.dataset import MotionDataset

        split = spec.get("split", "train")
        index = retrieval_index(MotionDataset(data, split), text)
        return Row(key, spec, NearestCaptionRetrieval(index, text),
                   {"kind": kind, "split": split, "captions": len(index.captions),
                    "items": sum(len(i) for i in index.items)})
    if kind == "reconstruction":                  # never timed, so never built with random_init (estimate)
        path = resolve_tokenizer(spec["tokenizer"], None)
        tokenizer, tok_state = load_tokenizer(path)
        return Row(key, spec, info={"kind": kind, "tokenizer": relative(path), "tokenizer_step": tok_state.get("step")},
                   transform=lambda motion: round_trip(tokenizer, motion))
    if kind not in ("autoregressive", "masked"):
        raise SystemExit(f"{key}: unknown row kind {kind!r}")
    settings = SamplerSettings.from_defaults(spec.get("sampling", {}))
    if random_init:
        paths, state = {}, {}
        model, lengths = _random_generator(kind, Path(spec["checkpoint"]).parent.name)
        tokenizer, tok_state = _random_tokenizer(spec["tokenizer"])
    else:
        with_lengths = kind == "masked" or "length_estimator" in spec     # AR: its auto-duration floor
        paths = _existing(spec, ("checkpoint",) + (("length_estimator",) if with_lengths else ()))
        model, state = (load_ar if kind == "autoregressive" else load_masked)(paths["checkpoint"])
        lengths = load_length_estimator(paths["length_estimator"])[0] if with_lengths else None
        paths["tokenizer"] = resolve_tokenizer(spec["tokenizer"], trained_on(state))
        tokenizer, tok_state = load_tokenizer(paths["tokenizer"])
    weights = spec.get("weights", "fp32")
    try:                                          # int8: what a bundle built with "weights": "int8" ships
        round_as_stored(weights, model, tokenizer, lengths)
    except ValueError as err:
        raise SystemExit(f"{key}: {err}") from None
    tokenizer_path = paths.get("tokenizer", Path(spec["tokenizer"]))
    sha = sha256_file(tokenizer_path) if check_sha and state else None
    check_pair(tokenizer, state or model, kind=kind, tokenizer_sha256=sha, generator_name=key,
               tokenizer_name=f"tokenizer {relative(tokenizer_path)}", sha_hint="; pass --allow-tokenizer-mismatch to run anyway")
    if kind == "autoregressive":
        sampler = ARSampler(model, settings, spec.get("step", "text_cached"), lengths)
    else:
        sampler = MaskedSampler(model, settings, lengths)
    info = {**_generator_info(spec, paths, state, model, tok_state, settings), "weights": weights}
    if lengths is not None:
        info["length_estimator"] = relative(paths.get("length_estimator", Path("random-init")))
    generate = TokenGenerator(sampler, tokenizer, text, model.config.max_tokens, batch_size,
                              spec.get("duration", "fixed"))
    return Row(key, spec, generate, info)


def describe(row: Row) -> str:
    info = row.info
    if row.spec["kind"] == "real":
        return "the real test motions, each with one of its own captions (the ceiling)"
    if row.spec["kind"] == "reconstruction":
        return (f"the real test motions through `{info['tokenizer']}` (step {info['tokenizer_step']}): encoded, "
                f"quantised and decoded: what these tokens keep of the real motions (a generator over them "
                f"writes its motions in them)")
    if row.spec["kind"] == "retrieval":
        return (f"non-learned baseline: the {info['split']} motion whose caption is nearest (MiniLM sentence "
                f"cosine) to the prompt, cut to the requested length ({info['captions']} distinct captions)")
    s = info["sampling"]
    parts = [f"temperature {s['temperature']}", f"top-k {s['top_k'] or 'off'}",
             f"top-p {s['top_p'] if s['top_p'] < 1 else 'off'}", f"guidance {s['guidance_scale']}"]
    if "steps" in s:
        parts.append(f"{s['steps']} steps")
    duration = ("the real motion's length in tokens" if info["duration"] == "fixed"
                else "automatic duration")
    return (f"`{info['checkpoint']}` (step {info['step']}, {info['parameters'] / 1e6:.2f} M parameters) over "
            f"`{info['tokenizer']}` tokens (step {info['tokenizer_step']}); {duration}; {', '.join(parts)}"
            + ("; weights rounded to int8 as the bundle stores them" if info.get("weights") == "int8" else ""))


# --- measuring --------------------------------------------------------------------------------------------
