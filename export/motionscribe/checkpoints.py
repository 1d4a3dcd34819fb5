"""Training checkpoints, one way: read a file, find a run's, build the model it records, and check that a
tokenizer is the one a generator was trained over.

A checkpoint is what train/runtime.py's Checkpointer saves: {"model": state_dict, "step", "config"}, the
config being the model's with its "train" block (a generator's records train.inputs.tokenizer_sha256, the
sha256 of the tokenizer checkpoint file its tokens came from). A finished run's final.pt adds "kind" (and a
few notes); a tokenizer's kind (conv1d, conv2d, joint2d) is in its config; a run's latest.pt, written while
it trains, records no generator kind, so its reader names the kind it expects.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from .checksum import sha256_file
from .models.ar.transformer import ARConfig, ARTransformer
from .models.length_estimator import LengthConfig, LengthEstimator
from .models.mask_transformer.transformer import MaskedConfig, MaskedTransformer
from .models.vq import KINDS as _TOKENIZER_CLASSES
from .models.vq import MotionVQ, build_tokenizer
from .paths import CHECKPOINTS_DIR

TOKENIZER = tuple(_TOKENIZER_CLASSES)          # conv1d, conv2d, joint2d
GENERATOR = ("masked", "autoregressive")
LENGTH = "length_estimator"
_GENERATOR_CONFIGS = {"masked": MaskedConfig, "autoregressive": ARConfig}
_BUILD = {**{kind: build_tokenizer for kind in TOKENIZER},
          "autoregressive": lambda config: ARTransformer(ARConfig.from_dict(config)),
          "masked": lambda config: MaskedTransformer(MaskedConfig.from_dict(config)),
          LENGTH: lambda config: LengthEstimator(LengthConfig.from_dict(config))}
_FAMILY = {TOKENIZER: "a tokenizer", GENERATOR: "a generator"}

# A full.pt (train/runtime.py) also holds numpy's RNG state, a uint32 array: the only non-torch objects any
# checkpoint holds, so every file loads with weights_only=True (no arbitrary code) once these are allowed.
_RECONSTRUCT = np.empty(0).__reduce__()[0]
_NUMPY_RNG = [_RECONSTRUCT, (_RECONSTRUCT, "numpy.core.multiarray._reconstruct"),  # numpy 2 and numpy 1 names
              np.ndarray, np.dtype, type(np.dtype(np.uint32))]


class CheckpointError(SystemExit):
    """A checkpoint missing, unreadable, or not the one its reader needs; the message names the file."""


def read(path: str | Path) -> dict:
    """The checkpoint's dict, tensors on the CPU."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file")
    try:
        with torch.serialization.safe_globals(_NUMPY_RNG):
            state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # a torch.load of another kind of file fails in many ways
        reason = str(err).strip().split("\n")[0]
        raise CheckpointError(f"{path}: not a torch checkpoint ({type(err).__name__}: {reason})") from None
    if not isinstance(state, dict) or "model" not in state:
        raise CheckpointError(f"{path}: not a training checkpoint (a dict with 'model', 'config' and 'step')")
    return state


# --- finding a run's checkpoint ---------------------------------------------------------------------------

def candidates(ref: str | Path, checkpoints_dir: str | Path = CHECKPOINTS_DIR,
               allow_latest: bool | None = None) -> list[Path]:
    """Where checkpoint `ref` may be, best first. A .pt path is that file; anything else is a run, by name
    under `checkpoints_dir` or by folder: its final.pt. latest.pt (the run still training) stands in for a
    missing final.pt: always with allow_latest=True, never with False; by default (None) for a run, not for a
    file named outright."""
    path = Path(ref)
    named = path.suffix == ".pt"
    first = path if named else Path(checkpoints_dir) / path / "final.pt"
    latest = first.with_name("latest.pt")
    if allow_latest is None:
        allow_latest = not named
    return [first, latest] if allow_latest and latest != first else [first]


def find(ref: str | Path, checkpoints_dir: str | Path = CHECKPOINTS_DIR,
         allow_latest: bool | None = None) -> Path | None:
    """The first of `candidates` that exists, or None."""
    return next((c for c in candidates(ref, checkpoints_dir, allow_latest) if c.is_file()), None)


def resolve(ref: str | Path, checkpoints_dir: str | Path = CHECKPOINTS_DIR,
            allow_latest: bool | None = None) -> Path:
    """As `find`, but a missing checkpoint is an error naming where it looked."""
    found = find(ref, checkpoints_dir, allow_latest)
    if found is None:
        looked = " or ".join(str(c) for c in candidates(ref, checkpoints_dir, allow_latest))
        raise CheckpointError(f"no checkpoint {str(ref)!r}: looked for {looked}")
    return found


# --- building the model a checkpoint records ----------------------------------------------------------------

def kind_of(state: dict) -> str | None:
    """The kind a checkpoint records: a finished run's "kind", else its config's (every tokenizer's)."""
    for kind in (state.get("kind"), state.get("config", {}).get("kind")):
        if kind in _BUILD:
            return kind
    return state.get("kind")


def _expected(expect: str | tuple[str, ...]) -> str:
    kinds = (expect,) if isinstance(expect, str) else expect
    return f"{_FAMILY.get(kinds, 'the one expected')} ({', '.join(kinds)})"


def build(state: dict, expect: str | tuple[str, ...] | None = None, source: str | Path = "checkpoint"):
    """The model `state` records, weights loaded, in eval mode, built by its kind. `expect` (a kind, or a
    tuple such as TOKENIZER or GENERATOR) refuses any other kind, and gives its kind to a checkpoint that
    records none (latest.pt of a generator)."""
    kinds = (expect,) if isinstance(expect, str) else expect
    kind = kind_of(state)
    if kind is None and kinds is not None and len(kinds) == 1:
        kind = kinds[0]
    if kinds is not None and kind not in kinds:
        raise CheckpointError(f"{source}: kind {kind!r} is not {_expected(kinds)}")
    if kind not in _BUILD:
        raise CheckpointError(f"{source}: unknown checkpoint kind {kind!r} (this code builds {', '.join(_BUILD)})")
    if "config" not in state:
        raise CheckpointError(f"{source}: the checkpoint records no config to build its model from")
    model = _BUILD[kind](state["config"])
    model.load_state_dict(state["model"])
    if isinstance(model, MotionVQ):
        model.same_tokens_as = trained_on(state)
    return model.eval()


def load_model(path: str | Path, expect: str | tuple[str, ...] | None = None) -> tuple[torch.nn.Module, dict]:
    """(model, checkpoint dict) from one read of the file."""
    state = read(path)
    return build(state, expect, path), state


def load_tokenizer(path: str | Path) -> tuple[MotionVQ, dict]:
    return load_model(path, TOKENIZER)


def load_ar(path: str | Path) -> tuple[ARTransformer, dict]:
    return load_model(path, "autoregressive")


def load_masked(path: str | Path) -> tuple[MaskedTransformer, dict]:
    return load_model(path, "masked")


def load_generator(path: str | Path) -> tuple[ARTransformer | MaskedTransformer, dict]:
    """Either generator, by the kind its checkpoint records."""
    return load_model(path, GENERATOR)


def load_length_estimator(path: str | Path) -> tuple[LengthEstimator, dict]:
    return load_model(path, LENGTH)


# --- does this tokenizer go with this generator? -------------------------------------------------------------

def trained_on(state: dict) -> str | None:
    """The sha256 of the tokenizer checkpoint whose tokens the checkpoint's model was trained on (recorded
    by the training loop since tokenizer retraining; None in older or hand-made checkpoints)."""
    return state.get("config", {}).get("train", {}).get("inputs", {}).get("tokenizer_sha256")


def _tokenizer_facts(tokenizer, sha256: str | None) -> dict:
    if isinstance(tokenizer, (str, Path)):
        sha256 = sha256 or sha256_file(tokenizer)
        tokenizer = build(read(tokenizer), TOKENIZER, tokenizer)
    elif isinstance(tokenizer, dict) and "model" in tokenizer:
        tokenizer = build(tokenizer, TOKENIZER)
    if isinstance(tokenizer, MotionVQ):
        return {"sha256": sha256, "same_tokens_as": tokenizer.same_tokens_as,
                "codebook_size": tokenizer.config.codebook_size, "columns": tokenizer.columns}
    # a token cache's meta (train/tokens.py): sha256, codebook_size, columns, max_tokens
    return {"sha256": sha256 or tokenizer.get("sha256"),
            **{key: tokenizer[key] for key in ("codebook_size", "columns", "max_tokens") if key in tokenizer}}


def _generator_facts(generator, kind: str | None) -> dict:
    if isinstance(generator, torch.nn.Module):
        config, sha256 = generator.config, None
    else:
        kind = kind or kind_of(generator)
        if kind not in _GENERATOR_CONFIGS:
            raise CheckpointError(f"kind {kind!r} is not {_expected(GENERATOR)}")
        config, sha256 = _GENERATOR_CONFIGS[kind].from_dict(generator["config"]), trained_on(generator)
    return {"sha256": sha256, "codebook_size": config.codebook_size, "columns": getattr(config, "columns", 1),
            "max_tokens": config.max_tokens}


def check_pair(tokenizer, generator, *, kind: str | None = None, tokenizer_sha256: str | None = None,
               generator_name: str = "the generator", tokenizer_name: str = "the tokenizer", sha_hint: str = "",
               error: type[Exception] = CheckpointError) -> None:
    """Refuses (raises `error`) a tokenizer other than the one the generator was trained over.

    tokenizer: a tokenizer checkpoint path (its sha256 is the file's), a checkpoint dict or a MotionVQ (with
    tokenizer_sha256, where known), or a token cache's meta. generator: a generator checkpoint dict (its
    kind recorded, or `kind`) or a built generator (which records no sha256). Checked: the tokenizer
    checkpoint's sha256 against the one the generator recorded (same shapes, other codes: its tokens would
    decode into the wrong motions; a decoder retrained over that checkpoint's frozen encoder passes), then
    codebook size, columns and, where the tokenizer side knows it (a token cache), max_tokens."""
    have, want = _tokenizer_facts(tokenizer, tokenizer_sha256), _generator_facts(generator, kind)
    if want["sha256"] and have["sha256"] and want["sha256"] not in (have["sha256"], have.get("same_tokens_as")):
        raise error(f"{generator_name}: trained on the tokens of another tokenizer checkpoint (sha256 "
                    f"{want['sha256'][:12]}...) than {tokenizer_name}'s ({have['sha256'][:12]}...){sha_hint}")
    for key, label in (("codebook_size", "codebook {}"), ("columns", "{} columns"), ("max_tokens", "max_tokens {}")):
        if key in have and have[key] != want[key]:
            raise error(f"{generator_name}: {label.format(want[key])} != {tokenizer_name}'s {have[key]}")
