"""Checkpoints: read one, and build the model it records."""
from __future__ import annotations

from pathlib import Path

import torch

from .models.ar.transformer import ARConfig, ARTransformer
from .models.length_estimator import LengthConfig, LengthEstimator
from .models.mask_transformer.transformer import MaskedConfig, MaskedTransformer


def _state(path: str | Path) -> dict:
    return torch.load(path, map_location="cpu", weights_only=False)


def _weights(model: torch.nn.Module, state: dict) -> torch.nn.Module:
    model.load_state_dict(state["model"])
    return model.eval()


def _ar_from(state: dict) -> ARTransformer:
    return _weights(ARTransformer(ARConfig.from_dict(state["config"])), state)


def _masked_from(state: dict) -> MaskedTransformer:
    return _weights(MaskedTransformer(MaskedConfig.from_dict(state["config"])), state)


GENERATOR_KINDS = {"masked": _masked_from, "autoregressive": _ar_from}


def load_ar(path: str | Path) -> tuple[ARTransformer, dict]:
    state = _state(path)
    return _ar_from(state), state


def load_masked(path: str | Path) -> tuple[MaskedTransformer, dict]:
    state = _state(path)
    return _masked_from(state), state


def load_generator(path: str | Path) -> tuple[ARTransformer | MaskedTransformer, dict]:
    """Either generator, by the kind its checkpoint records (one read of the file)."""
    state = _state(path)
    build = GENERATOR_KINDS.get(state.get("kind"))
    if build is None:
        raise SystemExit(f"{path}: kind {state.get('kind')!r} is not a generator ({', '.join(GENERATOR_KINDS)})")
    return build(state), state


def load_length_estimator(path: str | Path) -> tuple[LengthEstimator, dict]:
    state = _state(path)
    return _weights(LengthEstimator(LengthConfig.from_dict(state["config"])), state), state
